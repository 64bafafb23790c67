"""Partial (pinning) control: feedback on a subset of the nodes, block-circulant when the
mask is periodic, and the smallest gain that stabilises the twisted state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from twistkit.errors import ParameterError
from twistkit.theory.robustness.spectra import nonneg

__all__ = [
    "mask_period",
    "partial_control_jacobian",
    "partial_control_eigenvalues",
    "pinned_eigenvalues",
    "PartialControl",
    "partial_control",
]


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


def _use_blocks(mask, max_block):
    m = mask_period(mask)
    return m if (m <= max_block and (m < mask.size or m == 1)) else None


def partial_control_eigenvalues(row: np.ndarray, mask: np.ndarray, b1: float, *,
                                max_block: int = 64) -> np.ndarray:
    """Spectrum of ``J_P = A - b1 diag(mask)`` at the twisted state.

    If the mask has period ``m <= max_block`` (``every:m`` with ``m | n``, ``all``: ``m = 1``)
    ``J_P`` is block-circulant with ``N = n/m`` blocks of size ``m``: with
    ``x_{beta m + r} = exp(2 pi i s beta/N) y_r`` it reduces to ``(M_s - b1 diag(mask[:m]))
    y = lam y`` for ``s = 0..N-1`` (:func:`_blocks`, one FFT per offset), O(n m^2) for the
    eigenproblems.  Otherwise dense ``numpy.linalg.eigvals``.  ``m = 1`` reproduces
    :func:`twisted_spectrum` exactly (same order: ``s = m``).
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
    """Stability of the twisted state under feedback on a node subset.

    Attributes
    ----------
    critical_b1 : float or None
        ``inf{b1: max Re lam(J_P(b1)) < 0}`` (``None``: no stabilising ``b1`` found).
    stabilisable : bool
    pinned_abscissa : float
        Largest real part of :func:`pinned_eigenvalues` (``-inf`` if every node is
        controlled): ``< 0`` guarantees that large ``b1`` stabilises.
    method : str
        ``"block-circulant m=..."`` or ``"dense"``.
    n_controlled : int
    """

    critical_b1: float | None
    stabilisable: bool
    pinned_abscissa: float
    method: str
    n_controlled: int
    extra: dict = field(default_factory=dict, compare=False)


def partial_control(row: np.ndarray, mask: np.ndarray, *, b1_max: float = 1e4,
                    xtol: float = 1e-13, max_block: int = 64) -> PartialControl:
    """Critical gain and stabilisability of partial (pinning) control.

    With at least one node controlled there is no neutral mode: ``J_P 1 = -b1 mask != 0``
    and the target, fixed in phase, breaks the rotation symmetry (for ``sigma = 0`` and a
    stable-or-marginal ``A``, ``x^T J_P x < 0`` for ``x != 0``).  So the largest real part
    ``alpha(b1)`` of the whole spectrum is used, with ``alpha(0) >= 0`` (``A 1 = 0``).  ``b1``
    doubles from ``max(|b1c|, 1e-3)`` until ``alpha < 0`` (or ``b1_max``), then Brent's
    method on the continuous ``alpha`` in the last bracket, to ``xtol`` (relative).
    ``alpha`` is monotone for ``sigma = 0`` (``J_P`` decreases in the Loewner order); for
    ``sigma != 0`` the first sign change found is returned.

    Parameters
    ----------
    row : array, shape (n,)
        :func:`jacobian_row`.
    mask : bool array, shape (n,)
        :func:`control_mask`.

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.theory.robustness import control_mask, jacobian_row
    >>> p = tk.Params(n=12, q=1, kappa=0.25)
    >>> res = partial_control(jacobian_row(p), control_mask("all", 12))
    >>> res.method, res.stabilisable
    ('block-circulant m=1', True)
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
    hi = float(brentq(alpha, lo, hi, xtol=tol, rtol=4 * np.finfo(float).eps, maxiter=200))
    return PartialControl(float(hi), True, pin_ab, method, nc)
