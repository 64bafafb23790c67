"""Additive noise: the stationary mean-square deviation of the Ornstein-Uhlenbeck process
``dv = J v dt + sqrt(2 D) dW`` about the twisted state.
"""

from __future__ import annotations

import math

import numpy as np

from twistkit.theory.robustness.spectra import check_spectrum, nonneg

__all__ = [
    "noise_msd",
    "noise_msd_cl",
    "lyapunov_msd",
]


def noise_msd(lam, D: float) -> float:
    r"""Stationary mean-square deviation of $dv = Jv\,dt + \sqrt{2D}\,dW$, $J$ circulant.

    The linearisation about the target is an Ornstein-Uhlenbeck process; with the spectrum
    $\lambda_m$ of $J$,

    $$\mathrm{msd} = \mathbb E\Big[\frac1n \sum_k v_k^2\Big]
      = \frac Dn \sum_m \frac{1}{-\operatorname{Re}\lambda_m}$$

    (no mean removed: the mode $m = 0$ contributes $D/(n b_1)$).

    Parameters
    ----------
    lam : array of complex
        Spectrum with feedback (:func:`twisted_spectrum`).
    D : float
        Noise intensity.

    Returns
    -------
    float
        The mean-square deviation; ``inf`` if some $\operatorname{Re}\lambda_m \ge 0$.

    Examples
    --------
    >>> import numpy as np
    >>> noise_msd(np.full(5, -2.0 + 1j), 0.1)
    0.05
    """
    lam = check_spectrum(lam)
    d = nonneg(D, "noise")
    if np.any(lam.real >= 0):
        return math.inf
    return float(d * np.mean(1.0 / -lam.real))


def noise_msd_cl(q: int, kappa: float, sigma: float, b1: float, D: float) -> float:
    """Continuum limit ``n -> inf`` of :func:`noise_msd` on the ring.

    For ``m = xi n`` with fixed ``0 < xi < 1`` the coupling part of ``lam_m`` tends to 0
    (Riemann-Lebesgue), so all but a vanishing fraction of the modes have
    ``lam -> chi_1(inf) cos(sigma) - b1 = -S(q) cos(sigma) - b1`` (``S(q) = sin(2 pi q kappa)
    /(pi q)``, :func:`twistkit.theory.spectrum.chi1_limit`), and
    ``msd -> D / (b1 + S(q) cos(sigma))``.
    """
    from twistkit.theory.spectrum import chi1_limit

    d = nonneg(D, "noise")
    b = nonneg(b1, "b1")
    rate = b - chi1_limit(q, kappa) * math.cos(sigma)
    return d / rate if rate > 0 else math.inf


def lyapunov_msd(jac: np.ndarray, D: float) -> float:
    """``tr(C)/n`` of the stationary covariance for any (dense) stable ``J``.

    Solves ``J C + C J^T = -2 D I`` with SciPy's Bartels-Stewart solver; the route for
    non-circulant Jacobians (partial control) and the check of :func:`noise_msd`.
    """
    from scipy.linalg import solve_continuous_lyapunov

    jac = np.asarray(jac, dtype=float)
    d = nonneg(D, "noise")
    n = jac.shape[0]
    c = solve_continuous_lyapunov(jac, -2.0 * d * np.eye(n))
    return float(np.trace(c) / n)
