"""The exact linear theory of the twisted state as functions of the linear gain ``b1``.

At the twisted state ``v = 0`` the cubic gain ``b3`` drops out of the linearisation, so the
decay rate, the critical delay and the stationary noise variance depend on ``b1`` (and the
control set) alone.  :class:`TwistedLinear` evaluates them exactly and counts every
evaluation:

spectral abscissa
    ``alpha(b1) = max Re lam(J(b1))``: the finite-n circulant spectrum
    (:func:`twistkit.theory.robustness.twisted_spectrum`), the CL spectrum
    (:func:`twistkit.theory.robustness.cl_twisted_spectrum`), or with partial control the
    spectrum of ``J_P = A - b1 diag(mask)``
    (:func:`twistkit.theory.robustness.partial_control_eigenvalues`).
critical delay
    Every node controlled: :func:`twistkit.theory.robustness.critical_delay` on the modes.
    A periodic control set with one controlled node per period ``m`` (``every:m``, ``m``
    dividing ``n``): ``J_P`` is block-circulant; in block ``s`` the characteristic equation
    ``det(lam - M_s + b1 e^{-lam tau} P) = 0`` with ``P = e_0 e_0^T`` is affine in
    ``z = e^{-lam tau}``, ``z(lam) = (a_eff(lam) - lam) / b1`` with the Schur complement
    ``a_eff(lam) = M_00 + M_0U (lam - M_UU)^{-1} M_U0`` (``U`` the uncontrolled nodes of the
    block).  A root crosses the imaginary axis at ``lam = i w`` where ``|z(i w)| = 1`` and
    at the delays ``tau`` with ``e^{-i w tau} = z(i w)``; the smallest over all blocks is the
    critical delay (for a state stable without delay the first crossing is destabilising).
    With ``m = 1`` this is the per-mode formula of ``critical_delay`` again.
noise
    ``msd(b1) = tr(C)/n`` of ``J C + C J^T + 2 D I = 0``: ``(D/n) sum 1/(-Re lam)`` for a
    circulant ``J`` (:func:`twistkit.theory.robustness.noise_msd`), the CL limit
    (:func:`twistkit.theory.robustness.noise_msd_cl`), one complex Lyapunov equation per
    block of a periodic control set (the block Fourier transform is unitary), or the dense
    Lyapunov equation otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solve_continuous_lyapunov
from scipy.optimize import brentq

from twistkit.errors import ParameterError
from twistkit.params import Params
from twistkit.theory.robustness import (
    cl_twisted_spectrum,
    control_mask,
    critical_delay,
    jacobian_row,
    lyapunov_msd,
    mask_period,
    noise_msd,
    noise_msd_cl,
    partial_control_eigenvalues,
    partial_control_jacobian,
    twisted_spectrum,
)

__all__ = ["TwistedLinear", "block_matrices", "Counter"]

#: Points of the frequency scan on which the crossings ``|z(i w)| = 1`` are bracketed.
OMEGA_SCAN = 801


@dataclass
class Counter:
    """Model evaluations by kind (spectra, continuation points, simulations, samples)."""

    counts: dict[str, int] = field(default_factory=dict)

    def add(self, kind: str, k: int = 1) -> None:
        self.counts[kind] = self.counts.get(kind, 0) + int(k)

    @property
    def total(self) -> int:
        return int(sum(self.counts.values()))


def block_matrices(row: np.ndarray, m: int) -> np.ndarray:
    """The ``n/m`` blocks ``M_s`` of the block-circulant ``A`` (``A_ij = row[(j - i) mod n]``).

    ``M_s[r, r'] = sum_beta row[(beta m + r' - r) mod n] exp(2 pi i s beta / N)``, ``N = n/m``;
    the spectrum of ``A`` is the union of those of the ``M_s``.

    Examples
    --------
    >>> import numpy as np
    >>> row = np.array([-2.0, 1.0, 0.0, 1.0])
    >>> np.allclose(np.sort(np.linalg.eigvals(block_matrices(row, 1)).ravel().real),
    ...             [-4.0, -2.0, -2.0, 0.0])
    True
    """
    row = np.asarray(row, dtype=float)
    n = row.size
    big_n = n // m
    r = np.arange(m)
    beta = np.arange(big_n)
    idx = (beta[:, None, None] * m + r[None, None, :] - r[None, :, None]) % n
    return big_n * np.fft.ifft(row[idx], axis=0)


class TwistedLinear:
    """Decay rate, critical delay and noise variance of the twisted state, exactly, in ``b1``.

    Parameters
    ----------
    params : Params
        ``q``, ``kappa``, ``sigma`` (and ``n`` unless ``cl``); its gains are ignored.
    graph : str
        ``"ring"`` or ``"complete"`` (finite n).
    cl : bool
        The continuum limit (every node controlled).
    controlled : str or bool array
        ``all``, ``every:m``, ``fraction:p`` or ``file:PATH``
        (:func:`twistkit.theory.robustness.control_mask`).
    control_seed : int
        Seed of ``fraction:p``.
    counter : Counter, optional
        Where the evaluations are counted.

    Examples
    --------
    >>> import twistkit as tk
    >>> lin = TwistedLinear(tk.Params(n=20, q=1, kappa=0.3))
    >>> round(lin.abscissa(0.5) + 0.5, 12)
    0.0
    """

    def __init__(self, params: Params, graph: str = "ring", cl: bool = False,
                 controlled: str | np.ndarray = "all", control_seed: int = 0,
                 counter: Counter | None = None):
        self.params = params
        self.cl = bool(cl)
        self.counter = counter or Counter()
        self.spec = controlled if isinstance(controlled, str) else "mask"
        if self.cl:
            if not (isinstance(controlled, str) and controlled.strip() == "all"):
                raise ParameterError("controlled", controlled,
                                     "all (partial control needs a finite n)")
            self.mask = None
            self.a = cl_twisted_spectrum(params.q, params.kappa, params.sigma, 0.0)
            self.period: int | None = 1
            return
        self.mask = control_mask(controlled, params.n, control_seed)
        if not self.mask.any():
            raise ParameterError("controlled", controlled, "a control set of at least one node")
        self.row = jacobian_row(params, graph)
        self.a = twisted_spectrum(params, graph, b1=0.0)
        m = mask_period(self.mask)
        full = bool(self.mask.all())
        self.period = 1 if full else (m if (m < params.n and m <= 64) else None)
        self.blocks = None if self.period in (None, 1) else block_matrices(self.row, m)
        self.n_controlled = int(self.mask.sum()) if self.mask is not None else 0

    # ------------------------------------------------------------------ evaluations
    @property
    def full(self) -> bool:
        return self.period == 1

    def eigenvalues(self, b1: float) -> np.ndarray:
        """The spectrum at the twisted state with gain ``b1`` (one evaluation)."""
        self.counter.add("spectrum")
        if self.full:
            lam = self.a - b1
            return lam
        assert self.mask is not None
        return partial_control_eigenvalues(self.row, self.mask, b1)

    def abscissa(self, b1: float) -> float:
        """``max Re lam``: minus the slowest linear decay rate."""
        return float(np.max(self.eigenvalues(b1).real))

    def msd(self, b1: float, noise: float) -> float:
        """Stationary mean-square deviation under noise of intensity ``noise`` (``inf`` if
        the state is not stable)."""
        self.counter.add("spectrum")
        p = self.params
        if self.cl:
            return noise_msd_cl(p.q, p.kappa, p.sigma, b1, noise)
        if self.full:
            return noise_msd(self.a - b1, noise)
        assert self.mask is not None
        if float(np.max(partial_control_eigenvalues(self.row, self.mask, b1).real)) >= 0:
            return math.inf
        if self.blocks is None:
            return lyapunov_msd(partial_control_jacobian(self.row, self.mask, b1), noise)
        m = self.blocks.shape[1]
        ctrl = np.diag(self.mask[:m].astype(float))
        total = 0.0
        for ms in self.blocks:
            c = solve_continuous_lyapunov(ms - b1 * ctrl, -2.0 * noise * np.eye(m))
            total += float(np.trace(c).real)
        return total / p.n

    def critical_delay(self, b1: float) -> float:
        """Smallest feedback delay at which the twisted state loses stability (``inf``:
        none; ``0``: unstable without delay)."""
        if self.full:
            self.counter.add("spectrum")
            th = critical_delay(self.a, b1)
            return math.inf if th.tau_c is None else float(th.tau_c)
        if self.blocks is None or self.mask is None or \
                int(self.mask[: self.blocks.shape[1]].sum()) != 1:
            raise ParameterError(
                "controlled", self.spec, "all, or every:m with m dividing n, with a delay "
                "(the critical delay of other control sets is not implemented)")
        if self.abscissa(b1) >= 0:
            return 0.0
        self.counter.add("spectrum")
        return _block_critical_delay(self.blocks, b1)


def _block_critical_delay(blocks: np.ndarray, b1: float) -> float:
    """The first crossing over all blocks of ``z(i w) = e^{-i w tau}`` (module docstring)."""
    m = blocks.shape[1]
    best = math.inf
    bound = b1 + 2.0 * float(np.max(np.abs(blocks).sum(axis=(1, 2)))) + 1.0
    w = np.linspace(-bound, bound, OMEGA_SCAN)
    for ms in blocks:
        a00, a0u, au0, auu = ms[0, 0], ms[0, 1:], ms[1:, 0], ms[1:, 1:]

        def z(om: float | np.ndarray, a00=a00, a0u=a0u, au0=au0, auu=auu) -> np.ndarray:
            om = np.atleast_1d(np.asarray(om, dtype=float))
            lam = 1j * om
            eye = np.eye(m - 1)
            sys = lam[:, None, None] * eye[None] - auu[None]
            sol = np.linalg.solve(sys, np.broadcast_to(au0, (om.size, m - 1))[..., None])[..., 0]
            return (a00 + sol @ a0u - lam) / b1

        f = np.abs(z(w)) - 1.0
        for i in np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0):
            root = float(brentq(lambda x, z=z: float(abs(z(x)[0]) - 1.0), w[i], w[i + 1],
                                xtol=1e-14, rtol=1e-15))
            if root == 0.0:
                continue
            zz = complex(z(root)[0])
            phase = (-math.atan2(zz.imag, zz.real) * math.copysign(1.0, root)) % (2 * math.pi)
            if phase == 0.0:
                phase = 2 * math.pi
            best = min(best, phase / abs(root))
    return best
