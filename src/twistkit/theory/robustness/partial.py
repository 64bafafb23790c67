"""Partial (pinning) control: feedback on a subset of the nodes, block-circulant when the
mask is periodic, and the smallest gain that stabilises the twisted state.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.guards import (
    MEMORY_FRACTION,
    RUNAWAY_S,
    available_memory,
    require_memory,
    require_time,
)
from twistkit.theory.robustness.spectra import nonneg

__all__ = [
    "mask_period",
    "partial_control_jacobian",
    "partial_control_eigenvalues",
    "pinned_eigenvalues",
    "PartialControl",
    "partial_control",
    "check_partial_size",
    "block_period",
    "check_control_request",
    "DENSE_BYTES_PER_N2",
    "DENSE_EIG_S_PER_N3",
    "DENSE_SOLVES",
    "BLOCK_BYTES_PER_NM",
]

#: Bytes per ``n^2`` of the dense route: ``J_P``, the index array it is gathered with, and
#: LAPACK's copy and work space.
DENSE_BYTES_PER_N2 = 32.0
#: A lower bound of the seconds per ``n^3`` of one dense eigenvalue solve (about ``10 n^3``
#: operations at 10^12 per second).
DENSE_EIG_S_PER_N3 = 1e-11
#: Eigenvalue solves of :func:`partial_control` at least: the pinned limit, the doubling of
#: ``b1`` and Brent's bisection to ``xtol = 1e-13`` (about 40 in practice).
DENSE_SOLVES = 10
#: Bytes per ``n m`` of the block-circulant route (the gathered blocks, their FFT and the
#: stacked eigenvalue problems).
BLOCK_BYTES_PER_NM = 64.0


def check_partial_size(n: int, period: int | None, max_block: int = 64) -> None:
    """Refuse a partial-control spectrum of ``n`` nodes whose memory or time is out of all
    proportion, before any of it is computed: one ``ParameterError`` naming ``n`` and the
    largest ``n`` allowed (:func:`twistkit.guards.require_memory`,
    :func:`twistkit.guards.require_time`).

    ``period``: the block size ``m`` of the block-circulant route, ``None`` for the dense
    one (a control set without period ``m <= max_block``: ``fraction:p``, ``file:``,
    ``every:m`` with ``m`` not dividing ``n``).  The dense route needs
    :data:`DENSE_BYTES_PER_N2` ``n^2`` bytes and at least :data:`DENSE_SOLVES` eigenvalue
    solves of :data:`DENSE_EIG_S_PER_N3` ``n^3`` seconds; the block route
    :data:`BLOCK_BYTES_PER_NM` ``n m`` bytes.

    Examples
    --------
    >>> check_partial_size(100, None)
    >>> check_partial_size(10**7, None)  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: n = 10000000 is too large: the dense spectrum of partial control ...
    """
    avail = available_memory()
    budget = math.inf if avail is None else MEMORY_FRACTION * avail
    if period is None:
        n_time = int((RUNAWAY_S / (DENSE_SOLVES * DENSE_EIG_S_PER_N3)) ** (1 / 3))
        n_mem = int(math.sqrt(budget / DENSE_BYTES_PER_N2)) if avail is not None else n_time
        allowed = (f"n <= {min(n_mem, n_time)} with this control set (its spectrum is dense; "
                   f"every:m with m dividing n, m <= {max_block}, is block-circulant)")
        require_memory("n", n, DENSE_BYTES_PER_N2 * float(n) ** 2,
                       "the dense spectrum of partial control", allowed)
        require_time("n", n, DENSE_SOLVES * DENSE_EIG_S_PER_N3 * float(n) ** 3,
                     "the dense eigenvalue solves of partial control", allowed)
        return
    if avail is not None:
        n_mem = int(budget / (BLOCK_BYTES_PER_NM * period))
        require_memory("n", n, BLOCK_BYTES_PER_NM * float(n) * period,
                       f"the block-circulant spectrum of partial control (blocks of {period})",
                       f"n <= {n_mem} with this control set")


def mask_period(mask: np.ndarray) -> int:
    """Smallest ``m`` dividing ``n`` with ``mask[i] = mask[i mod m]`` (``n`` if none)."""
    mask = np.asarray(mask, dtype=bool)
    n = mask.size
    for m in range(1, n + 1):
        if n % m == 0 and np.array_equal(mask, np.tile(mask[:m], n // m)):
            return m
    return n  # pragma: no cover - m = n always matches


def partial_control_jacobian(row: np.ndarray, mask: np.ndarray, b1: float) -> np.ndarray:
    """Dense ``J_P = A - b1 diag(mask)``, ``A_ij = row[(j - i) mod n]`` (:func:`jacobian_row`)."""
    row = np.asarray(row, dtype=float)
    n = row.size
    i = np.arange(n)
    jac = row[(i[None, :] - i[:, None]) % n]
    jac[np.diag_indices(n)] -= nonneg(b1, "b1") * np.asarray(mask, dtype=float)
    return jac


def _blocks(row: np.ndarray, m: int) -> np.ndarray:
    """``M_s[r, r'] = sum_beta row[(beta m + r' - r) mod n] exp(2 pi i s beta / N)``."""
    n = row.size
    N = n // m
    r = np.arange(m)
    beta = np.arange(N)
    idx = (beta[:, None, None] * m + r[None, None, :] - r[None, :, None]) % n
    return N * np.fft.ifft(row[idx], axis=0)


def check_control_request(controlled: Any, n: int,
                          mask: Callable[[], np.ndarray] | None = None,
                          max_block: int = 64) -> None:
    """Refuse partial control of ``n`` nodes out of proportion before its mask is drawn.

    The route follows from the control set itself: ``all`` is block-circulant with blocks
    of one, ``every:m`` with blocks of ``m`` when ``m`` divides ``n`` (``m <= max_block``),
    ``fraction:p`` is dense (unless it takes every node); for a file or a given mask, whose
    period only the mask tells, ``mask()`` is drawn (after checking that the mask itself
    fits) when the dense route would be refused (:func:`check_partial_size`).

    Examples
    --------
    >>> check_control_request("every:2", 10**7)
    >>> check_control_request("fraction:0.5", 10**7)  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: n = 10000000 is too large: the dense spectrum of partial control ...
    """
    spec = controlled.strip() if isinstance(controlled, str) else controlled
    if isinstance(spec, str) and (spec == "all" or spec.startswith(("every:", "fraction:"))):
        period: int | None = None
        if spec == "all":
            period = 1
        elif spec.startswith("every:"):
            m = int(spec[6:])
            period = m if (n % m == 0 and m <= max_block and (m < n or m == 1)) else None
        elif max(1, round(float(spec[9:]) * n)) >= n:  # fraction:p taking every node
            period = 1
        check_partial_size(n, period, max_block)
        return
    try:
        check_partial_size(n, None, max_block)
    except ParameterError:
        if mask is None:
            raise
        require_memory("n", n, 16.0 * n, "the control mask")
        block_period(mask(), max_block)


def block_period(mask: np.ndarray, max_block: int = 64) -> int | None:
    """The block size ``m`` of the block-circulant route for ``mask``, or ``None`` for the
    dense one, after refusing sizes out of proportion (:func:`check_partial_size`).

    Examples
    --------
    >>> from twistkit.theory.robustness import control_mask
    >>> block_period(control_mask("every:2", 12)), block_period(control_mask("every:5", 12))
    (2, None)
    """
    mask = np.asarray(mask, dtype=bool)
    m = mask_period(mask)
    period = m if (m <= max_block and (m < mask.size or m == 1)) else None
    check_partial_size(mask.size, period, max_block)
    return period


_use_blocks = block_period


def partial_control_eigenvalues(row: np.ndarray, mask: np.ndarray, b1: float, *,
                                max_block: int = 64) -> np.ndarray:
    r"""Spectrum of $J_P = A - b_1 \operatorname{diag}(\mathrm{mask})$ at the twisted state.

    If the mask has period $m \le$ ``max_block`` (``every:m`` with $m \mid n$; ``all``:
    $m = 1$), $J_P$ is block-circulant with $N = n/m$ blocks of size $m$: with
    $x_{\beta m + r} = e^{2\pi i s\beta/N} y_r$ it reduces to
    $(M_s - b_1 \operatorname{diag}(\mathrm{mask}_{0..m-1}))\,y = \lambda y$ for
    $s = 0..N-1$, $O(n m^2)$ for the eigenproblems. Otherwise dense
    ``numpy.linalg.eigvals``. $m = 1$ reproduces :func:`twisted_spectrum` exactly.

    Parameters
    ----------
    row : array, shape (n,)
        First row of the Jacobian without feedback (:func:`jacobian_row`).
    mask : bool array, shape (n,)
        The controlled nodes (:func:`control_mask`).
    b1 : float
        Linear gain on the controlled nodes.
    max_block : int
        Largest period of the mask handled as block-circulant.

    Returns
    -------
    ndarray of complex, shape (n,)

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> from twistkit.theory.robustness import control_mask, jacobian_row
    >>> p = tk.Params(n=12, q=1, kappa=0.25)
    >>> lam = partial_control_eigenvalues(jacobian_row(p), control_mask("every:2", 12), 0.5)
    >>> lam.shape, bool(lam.real.max() < 0)
    ((12,), True)
    """
    row = np.asarray(row, dtype=float)
    mask = np.asarray(mask, dtype=bool)
    b = nonneg(b1, "b1")
    m = _use_blocks(mask, max_block)
    if m is None:
        return np.linalg.eigvals(partial_control_jacobian(row, mask, b))
    M = _blocks(row, m)
    M[:, np.arange(m), np.arange(m)] -= b * mask[:m]
    return np.linalg.eigvals(M).ravel()


def pinned_eigenvalues(row: np.ndarray, mask: np.ndarray, *, max_block: int = 64) -> np.ndarray:
    """The ``b1 -> inf`` limit: spectrum of ``A`` restricted to the uncontrolled nodes.

    As ``b1 -> inf`` the controlled nodes are pinned (their eigenvalues ``-b1 + O(1)`` leave
    to ``-inf``) and the rest of the spectrum of ``J_P`` tends to that of ``A_UU``, the
    sub-Jacobian of the uncontrolled nodes.  Block-circulant (the uncontrolled rows and
    columns of each ``M_s``) when the mask is periodic.  Empty if every node is controlled.
    """
    row = np.asarray(row, dtype=float)
    mask = np.asarray(mask, dtype=bool)
    m = _use_blocks(mask, max_block)
    if m is None:
        free = ~mask
        jac = partial_control_jacobian(row, mask, 0.0)[np.ix_(free, free)]
        return np.linalg.eigvals(jac) if jac.size else np.zeros(0, complex)
    free = np.flatnonzero(~mask[:m])
    if free.size == 0:
        return np.zeros(0, complex)
    M = _blocks(row, m)[:, free[:, None], free[None, :]]
    return np.linalg.eigvals(M).ravel()


@dataclass(frozen=True)
class PartialControl:
    r"""Stability of the twisted state under feedback on a node subset (:func:`partial_control`).

    Attributes
    ----------
    critical_b1 : float or None
        $\inf\{b_1 : \max\operatorname{Re}\lambda(J_P(b_1)) < 0\}$ (``None``: no stabilising
        gain found).
    stabilisable : bool
        Whether some gain stabilises the state.
    pinned_abscissa : float
        Largest real part of the spectrum of the uncontrolled nodes' block (``-inf`` if every
        node is controlled): ``< 0`` guarantees that a large $b_1$ stabilises.
    method : str
        ``"block-circulant m=..."`` or ``"dense"``.
    n_controlled : int
        Number of controlled nodes.
    extra : dict
        Further diagnostics of the method.

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.theory.robustness import control_mask, jacobian_row
    >>> p = tk.Params(n=12, q=1, kappa=0.25)
    >>> res = partial_control(jacobian_row(p), control_mask("every:2", 12))
    >>> res.method, res.stabilisable, res.pinned_abscissa < 0
    ('block-circulant m=2', True, True)
    """

    critical_b1: float | None
    stabilisable: bool
    pinned_abscissa: float
    method: str
    n_controlled: int
    extra: dict = field(default_factory=dict, compare=False)


def partial_control(row: np.ndarray, mask: np.ndarray, *, b1_max: float = 1e4,
                    xtol: float = 1e-13, max_block: int = 64) -> PartialControl:
    r"""Critical gain and stabilisability of partial (pinning) control.

    Only the nodes of ``mask`` receive the feedback: the Jacobian is
    $J_P = A - b_1 \operatorname{diag}(\mathrm{mask})$, with $A$ the circulant Jacobian
    without feedback. With at least one node controlled there is no neutral mode
    ($J_P\mathbf 1 = -b_1\,\mathrm{mask} \ne 0$: the target, fixed in phase, breaks the
    rotation symmetry), so the largest real part $\alpha(b_1)$ of the whole spectrum decides,
    with $\alpha(0) \ge 0$. $b_1$ doubles from $\max(|b_{1c}|, 10^{-3})$ until $\alpha < 0$
    (or ``b1_max``), then Brent's method finds the sign change in the last bracket, to
    ``xtol`` (relative). $\alpha$ is monotone for $\sigma = 0$ ($J_P$ decreases in the Loewner
    order); for $\sigma \ne 0$ the first sign change found is returned.

    Parameters
    ----------
    row : array, shape (n,)
        First row of the Jacobian without feedback (:func:`jacobian_row`).
    mask : bool array, shape (n,)
        The controlled nodes (:func:`control_mask`).
    b1_max : float
        Largest gain tried.
    xtol : float
        Relative tolerance of the critical gain.
    max_block : int
        Largest period of the mask handled as block-circulant (else dense).

    Returns
    -------
    PartialControl
        The critical gain under partial control and whether some gain stabilises.

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.theory.robustness import control_mask, jacobian_row
    >>> p = tk.Params(n=12, q=1, kappa=0.25)
    >>> res = partial_control(jacobian_row(p), control_mask("all", 12))
    >>> res.method, res.stabilisable
    ('block-circulant m=1', True)
    >>> partial_control(jacobian_row(p), control_mask("every:2", 12)).n_controlled
    6
    """
    row = np.asarray(row, dtype=float)
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != row.shape:
        raise ParameterError("controlled", mask.shape, f"a mask of {row.size} nodes")
    m = _use_blocks(mask, max_block)
    method = "dense" if m is None else f"block-circulant m={m}"
    pinned = pinned_eigenvalues(row, mask, max_block=max_block)
    pin_ab = float(np.max(pinned.real)) if pinned.size else -math.inf

    def alpha(b):
        return float(np.max(partial_control_eigenvalues(row, mask, b, max_block=max_block).real))

    nc = int(mask.sum())
    if nc == 0:
        return PartialControl(None, False, pin_ab, method, 0)
    b1c_full = float(np.max(np.fft.ifft(row).real * row.size)) if row.size else 0.0
    hi = max(abs(b1c_full), 1e-3)
    lo = 0.0
    found = False
    while hi <= b1_max:
        if alpha(hi) < 0:
            found = True
            break
        lo = hi
        hi *= 2.0
    if not found:
        return PartialControl(None, False, pin_ab, method, nc)
    tol = xtol * max(1.0, hi)
    if lo == 0.0:
        if alpha(tol) < 0:  # stable for every b1 > 0 (stable without feedback)
            return PartialControl(0.0, True, pin_ab, method, nc)
        lo = tol
    # alpha is continuous (the largest real part of a continuous spectrum): Brent's method
    from scipy.optimize import brentq  # loaded with the first use

    hi = float(brentq(alpha, lo, hi, xtol=tol, rtol=4 * np.finfo(float).eps, maxiter=200))
    return PartialControl(float(hi), True, pin_ab, method, nc)
