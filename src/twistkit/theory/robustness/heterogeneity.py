"""Heterogeneous frequencies: the linear response ``v* = -J^{-1} delta_omega`` and the
largest spread a distance from the twisted state allows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from twistkit.errors import ParameterError
from twistkit.models.perturbations import OMEGA_DISTRIBUTIONS
from twistkit.theory.robustness.spectra import check_spectrum, nonneg

__all__ = [
    "offset_variance",
    "linear_response",
    "response_rms",
    "expected_response_msd",
    "HeterogeneityMargin",
    "heterogeneity_margin",
]


# ============================================================================ heterogeneity
def offset_variance(spread: float, dist: str = "gaussian") -> float:
    """Variance of one offset drawn by :func:`frequency_offsets` (``inf`` for lorentzian)."""
    gamma = nonneg(spread, "omega_spread")
    if dist not in OMEGA_DISTRIBUTIONS:
        raise ParameterError("omega_dist", dist, " or ".join(OMEGA_DISTRIBUTIONS), "unknown")
    if dist == "lorentzian":
        return math.inf if gamma > 0 else 0.0
    return gamma**2 if dist == "gaussian" else gamma**2 / 3.0


def linear_response(lam, delta_omega) -> np.ndarray:
    """``v* = -J^{-1} delta_omega`` for a circulant ``J`` with spectrum ``lam``, by FFT.

    ``J`` acts on ``e_m = exp(2 pi i m k/n)`` as ``lam[m]``, so with ``x = ifft(X)``,
    ``v* = -ifft(fft(delta_omega) / lam)``: O(n log n).  ``lam[0] = -b1``: the mean of
    ``delta_omega`` (the target keeps ``Omega_D^n`` of the base ``omega``) gives
    ``mean(v*) = mean(delta_omega)/b1``.  With ``b1 = 0`` only a zero-mean ``delta_omega``
    has a response (the neutral rotation mode then gets none).  Meaningful (the attracting
    state of the perturbed system to first order) only when every ``Re lam < 0`` for
    ``m != 0``.

    Parameters
    ----------
    lam : array of complex, shape (n,)
        :func:`twisted_spectrum` (with the feedback).
    delta_omega : array, shape (n,)

    Examples
    --------
    >>> import numpy as np
    >>> lam = np.full(4, -2.0 + 0j)
    >>> linear_response(lam, np.ones(4)).tolist()
    [0.5, 0.5, 0.5, 0.5]
    """
    lam = check_spectrum(lam)
    dw = np.asarray(delta_omega, dtype=float)
    if dw.shape != lam.shape:
        raise ParameterError("omegas", dw.shape, f"an array of {lam.size} offsets", "wrong length")
    if not np.all(np.isfinite(dw)):
        raise ParameterError("omegas", "non-finite", "finite offsets", "not finite")
    X = np.fft.fft(dw)
    small = np.abs(lam) == 0
    if np.any(small & (np.abs(X) > 1e-12 * max(1.0, float(np.abs(X).max())))):
        raise ParameterError("b1", 0.0, "b1 > 0 when the offsets have a nonzero mean",
                             "no equilibrium (the offsets drive the neutral mode)")
    V = np.where(small, 0.0, -X / np.where(small, 1.0, lam))
    return np.real(np.fft.ifft(V))


def response_rms(lam, delta_omega) -> float:
    r"""Root-mean-square size of the linear response $v^* = -J^{-1}\delta\omega$ to offsets.

    $\sqrt{\tfrac1n \sum_k (v^*_k)^2}$ (no mean removed), where $J$ is the circulant Jacobian
    with feedback of spectrum ``lam``: the distance at which heterogeneous natural frequencies
    $\omega_k = \omega + \delta\omega_k$ hold the controlled state from its target.

    Parameters
    ----------
    lam : array of complex, shape (n,)
        Spectrum with feedback (:func:`twisted_spectrum`).
    delta_omega : array, shape (n,)
        The frequency offsets (:func:`frequency_offsets`).

    Returns
    -------
    float

    Examples
    --------
    >>> import numpy as np
    >>> float(response_rms(np.full(4, -2.0 + 0j), np.full(4, 0.1)))
    0.05
    """
    v = linear_response(lam, delta_omega)
    return float(np.sqrt(np.mean(v * v)))


def expected_response_msd(lam, variance: float, mean: float = 0.0) -> float:
    """``E[(1/n) sum_k v*_k^2]`` for i.i.d. offsets of the given mean and variance.

    By Parseval ``(1/n) sum |v*_k|^2 = (1/n^2) sum_m |X_m|^2 / |lam_m|^2`` with
    ``E|X_m|^2 = n variance`` (``+ n^2 mean^2`` for ``m = 0``), hence
    ``(variance/n) sum_m 1/|lam_m|^2 + mean^2/|lam_0|^2``.
    """
    lam = check_spectrum(lam)
    var = nonneg(variance, "variance") if not (variance == math.inf) else math.inf
    if np.any(lam == 0):
        return math.inf
    inv = 1.0 / np.abs(lam) ** 2
    return float(var * inv.mean() + mean**2 * inv[0])


@dataclass(frozen=True)
class HeterogeneityMargin:
    """The gain needed to keep the linear response within ``distance`` (rms).

    Attributes
    ----------
    b1_required : float
        Smallest ``b1`` with a stable state and ``rms(v*) <= distance`` (bisection; the rms
        decreases monotonically in ``b1`` above the stability threshold).
    b1_bound : float
        The sufficient margin ``max(b1c, 0) + rms(delta_omega)/distance``
        (``|lam_m| >= b1 - Re a_m >= b1 - max(b1c, 0)``), ``>= b1_required``.
    b1_stable : float
        ``max(b1c, 0)``, the stability threshold (the state must also be stable).
    """

    b1_required: float
    b1_bound: float
    b1_stable: float


def heterogeneity_margin(a, delta_omega, distance: float) -> HeterogeneityMargin:
    r"""The gain $b_1$ under which the controlled state stays within ``distance`` of the target.

    Parameters
    ----------
    a : array of complex, shape (n,)
        Spectrum without feedback (:func:`twisted_spectrum` with ``b1=0``).
    delta_omega : array, shape (n,)
        The frequency offsets $\delta\omega_k$ (:func:`frequency_offsets`).
    distance : float
        Allowed root-mean-square deviation, ``> 0``.

    Returns
    -------
    HeterogeneityMargin
        ``b1_required`` (the smallest gain whose linear response :func:`response_rms` stays
        within ``distance``) and ``b1_bound`` (a closed-form upper bound of it).

    Examples
    --------
    >>> import numpy as np
    >>> m = heterogeneity_margin(np.zeros(4, complex), np.full(4, 0.1), 0.05)
    >>> round(m.b1_required, 9), round(m.b1_bound, 9)
    (2.0, 2.0)
    """
    a = check_spectrum(a)
    r = nonneg(distance, "distance", positive=True)
    dw = np.asarray(delta_omega, dtype=float)
    b_stable = max(float(np.max(a.real)), 0.0)
    rms_dw = float(np.sqrt(np.mean(dw * dw)))
    bound = b_stable + rms_dw / r

    def rms(b):
        return response_rms(a - b, dw)

    lo = b_stable
    hi = bound
    if rms_dw == 0:
        return HeterogeneityMargin(b_stable, b_stable, b_stable)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if mid > b_stable and rms(mid) <= r:
            hi = mid
        else:
            lo = mid
    return HeterogeneityMargin(hi, bound, b_stable)
