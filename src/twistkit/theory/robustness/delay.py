"""Delayed feedback: the roots of ``lam = a_m - b1 exp(-lam tau)`` on the Lambert W
branches, the critical delay and the stability chart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from twistkit.errors import ParameterError
from twistkit.theory.robustness.spectra import nonneg

__all__ = [
    "delay_roots",
    "delay_abscissa",
    "check_delay_range",
    "MAX_LOG_ARGUMENT",
    "DelayThreshold",
    "critical_delay",
    "DelayChart",
    "delay_stability_chart",
    "dde_generator_eigenvalues",
]


# ============================================================================ delay
def delay_roots(a, b1: float, tau: float, branches: int = 3) -> np.ndarray:
    """Roots of ``lam = a - b1 exp(-lam tau)`` on the Lambert W branches ``|k| <= branches``.

    ``lam_k = a + W_k(-b1 tau exp(-a tau)) / tau``; returns shape ``(2 branches + 1, len(a))``
    (``tau = 0``: one row ``a - b1``).  The principal branch ``k = 0`` carries the rightmost
    root (Shinozaki & Mori, Automatica 42 (2006) 1791; checked in the tests).
    """
    from scipy.special import lambertw  # loaded with the first use

    a = np.atleast_1d(np.asarray(a, dtype=complex))
    b = nonneg(b1, "b1")
    t = nonneg(tau, "delay")
    if t == 0 or b == 0:
        return (a - b)[None, :]
    check_delay_range(a, b, t)
    z = -b * t * np.exp(-a * t)
    ks = np.arange(-int(branches), int(branches) + 1)
    return np.array([a + lambertw(z, k) / t for k in ks])


#: Largest ``log |b1 tau exp(-a tau)|`` of the Lambert W argument (``exp(709)`` is the
#: largest double): beyond it the roots of :func:`delay_roots` overflow.
MAX_LOG_ARGUMENT = 700.0


def check_delay_range(a, b1: float, tau: float) -> None:
    """Refuse a delay ``tau`` for which the Lambert W argument ``-b1 tau exp(-a tau)`` of
    :func:`delay_roots` overflows (``log`` of its size above :data:`MAX_LOG_ARGUMENT`): one
    ``ParameterError`` naming ``delay`` and the largest delay allowed.

    Examples
    --------
    >>> import numpy as np
    >>> check_delay_range(np.array([-1.0 + 0j]), 0.5, 10.0)
    >>> check_delay_range(np.array([-1.0 + 0j]), 0.5, 1e300)  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: delay = 1e+300 is too large for the roots; allowed: delay <= 694.15 ...
    """
    a = np.atleast_1d(np.asarray(a, dtype=complex))
    m = max(0.0, float(np.max(-a.real))) if a.size else 0.0

    def size(t: float) -> float:
        return math.log(b1 * t) + m * t

    if size(tau) <= MAX_LOG_ARGUMENT:
        return
    if m > 0:
        t_max = MAX_LOG_ARGUMENT / m
        for _ in range(8):  # the fixed point of size(t) = MAX_LOG_ARGUMENT
            t_max = (MAX_LOG_ARGUMENT - math.log(b1 * t_max)) / m
    else:
        t_max = math.exp(MAX_LOG_ARGUMENT) / b1
    raise ParameterError(
        "delay", tau, f"delay <= {t_max:.6g} (beyond it exp(|Re a| tau) of the characteristic "
        "roots overflows)", "too large for the roots")


def delay_abscissa(a, b1: float, tau: float, branches: int = 3) -> float:
    """Spectral abscissa (largest real part of all roots, all modes) of the delayed loop."""
    return float(np.max(delay_roots(a, b1, tau, branches).real))


@dataclass(frozen=True)
class DelayThreshold:
    r"""First crossing of the imaginary axis as the delay grows (see :func:`critical_delay`).

    Attributes
    ----------
    tau_c : float or None
        Critical delay $\tau_c$; ``None`` if stable for all delays; ``0.0`` if unstable at
        $\tau = 0$.
    omega_c : float or None
        $|\operatorname{Im}\lambda|$ of the crossing root (``None`` with ``tau_c``).
    mode : int or None
        Index ``m`` of the crossing mode in ``a``.
    stable_without_delay : bool
        Whether the state is stable at $\tau = 0$.

    Examples
    --------
    >>> import numpy as np
    >>> th = critical_delay(np.array([0.0, -0.5 + 0.2j]), 0.4)
    >>> th.stable_without_delay, th.mode, round(th.tau_c, 6)
    (True, 0, 3.926991)
    """

    tau_c: float | None
    omega_c: float | None
    mode: int | None
    stable_without_delay: bool


def critical_delay(a, b1: float) -> DelayThreshold:
    r"""Critical delay $\tau_c(b_1)$ of $\lambda = a_m - b_1 e^{-\lambda\tau}$ over all modes.

    With delayed feedback $-b_1 v(t - \tau)$ every mode $m$ of the spectrum $a_m$ without
    feedback obeys $\lambda = a_m - b_1 e^{-\lambda\tau}$. A root $\lambda = i\omega$ needs
    $|i\omega - a| = b_1$: $\omega = \operatorname{Im} a \pm s$,
    $s = \sqrt{b_1^2 - (\operatorname{Re} a)^2}$ (no crossing for $b_1 < |\operatorname{Re} a|$),
    and $e^{-i\omega\tau} = (a - i\omega)/b_1$, whence the smallest $\tau > 0$. At the
    crossing $\operatorname{sign}\operatorname{Re}(d\lambda/d\tau) =
    \operatorname{sign}(\omega(\omega - \operatorname{Im} a))$, so only those crossings
    destabilise; the first over all modes is $\tau_c$. With every node controlled the rotation
    mode $a_0 = 0$ alone gives $\tau = \pi/(2 b_1)$, so $\tau_c \le \pi/(2 b_1)$.

    Parameters
    ----------
    a : array of complex
        Spectrum without feedback (:func:`twisted_spectrum` with ``b1=0``).
    b1 : float
        Linear gain.

    Returns
    -------
    DelayThreshold
        The critical delay, the frequency of the crossing root and its mode.

    Examples
    --------
    >>> import numpy as np
    >>> th = critical_delay(np.zeros(1, complex), 1.0)
    >>> round(th.tau_c / np.pi, 12), round(th.omega_c, 12)
    (0.5, 1.0)
    """
    a = np.atleast_1d(np.asarray(a, dtype=complex))
    b = nonneg(b1, "b1")
    stable0 = bool(b > 0 and np.all(a.real - b < 0))
    if not stable0:
        return DelayThreshold(0.0, None, None, False)
    best: tuple[float, float | None, int | None] = (math.inf, None, None)
    for m, am in enumerate(a):
        re, im = float(am.real), float(am.imag)
        if b < abs(re):
            continue
        s = math.sqrt(max(b * b - re * re, 0.0))
        if s == 0.0:
            continue  # tangency: no transversal crossing
        for w, sgn in ((im + s, 1.0), (im - s, -1.0)):
            if w == 0.0 or sgn * w <= 0:  # not destabilising
                continue
            z = (am - 1j * w) / b
            phase = (-math.atan2(z.imag, z.real) * math.copysign(1.0, w)) % (2 * math.pi)
            if phase == 0.0:
                phase = 2 * math.pi
            tau = phase / abs(w)
            if tau < best[0]:
                best = (tau, abs(w), m)
    if best[1] is None or best[2] is None:
        return DelayThreshold(None, None, None, True)
    return DelayThreshold(float(best[0]), float(best[1]), int(best[2]), True)


@dataclass(frozen=True)
class DelayChart:
    r"""Stability chart in the $(b_1, \tau)$ plane (:func:`delay_stability_chart`).

    Attributes
    ----------
    b1_values, tau_values : ndarray
        The axes of the chart.
    abscissa : ndarray, shape (len(b1_values), len(tau_values))
        ``abscissa[i, j]`` is the largest real part at ``b1_values[i]``, ``tau_values[j]``
        (Lambert W): negative where the delayed feedback stabilises.
    tau_c : ndarray
        ``tau_c[i]`` is the critical delay at ``b1_values[i]`` (``nan``: stable for all delays,
        ``0``: unstable at $\tau = 0$).

    Examples
    --------
    >>> import numpy as np
    >>> chart = delay_stability_chart(np.zeros(1, complex), np.array([1.0]),
    ...                               np.array([1.0, 2.0]))
    >>> round(float(chart.tau_c[0]) / np.pi, 12)
    0.5
    """

    b1_values: np.ndarray
    tau_values: np.ndarray
    abscissa: np.ndarray
    tau_c: np.ndarray

    @property
    def stable(self) -> np.ndarray:
        return self.abscissa < 0

    def to_xarray(self):
        import xarray as xr

        return xr.Dataset(
            {"abscissa": (("b1", "delay"), self.abscissa), "critical_delay": (("b1",), self.tau_c)},
            coords={"b1": self.b1_values, "delay": self.tau_values},
        )


def delay_stability_chart(a, b1_values, tau_values, branches: int = 3) -> DelayChart:
    r"""The $(b_1, \tau)$ stability chart of the delayed feedback for the spectrum ``a``.

    On a grid of gains and delays, the largest real part of the roots of
    $\lambda = a_m - b_1 e^{-\lambda\tau}$ over all modes, from the branches of the Lambert W
    function, $\lambda = a_m + W_k(-b_1\tau e^{-a_m\tau})/\tau$, and the critical delay at each
    gain (:func:`critical_delay`).

    Parameters
    ----------
    a : array of complex
        Spectrum without feedback (:func:`twisted_spectrum` with ``b1=0``).
    b1_values, tau_values : array
        The gains and delays of the chart.
    branches : int
        Number of Lambert W branches on each side of the principal one.

    Returns
    -------
    DelayChart

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> a = tk.twisted_spectrum(tk.Params(n=50, q=1, kappa=0.3, sigma=0.3), b1=0.0)
    >>> chart = delay_stability_chart(a, np.array([0.3, 0.6]), np.array([0.0, 1.0, 4.0]))
    >>> chart.abscissa.shape, bool(chart.abscissa[0, 1] < 0 < chart.abscissa[1, 2])
    ((2, 3), True)
    """
    b1v = np.asarray(b1_values, dtype=float).ravel()
    tv = np.asarray(tau_values, dtype=float).ravel()
    ab = np.array([[delay_abscissa(a, b, t, branches) for t in tv] for b in b1v])
    tc = []
    for b in b1v:
        th = critical_delay(a, b)
        tc.append(np.nan if th.tau_c is None else th.tau_c)
    return DelayChart(b1v, tv, ab, np.array(tc))


def dde_generator_eigenvalues(A: np.ndarray, B: np.ndarray, tau: float, N: int = 24
                              ) -> np.ndarray:
    """Eigenvalues of the pseudospectral discretisation of ``x' = A x(t) + B x(t - tau)``.

    Breda, Maset & Vermiglio, SIAM J. Sci. Comput. 27 (2005) 482: the infinitesimal
    generator of the solution semigroup on ``C([-tau, 0])`` is collocated on the Chebyshev
    points ``theta_j = tau (cos(j pi/N) - 1)/2``, ``j = 0..N`` (Trefethen's differentiation
    matrix scaled by ``2/tau``), with the boundary row ``A x(0) + B x(-tau)``.  The rightmost
    eigenvalues converge spectrally in ``N``.  Dense, O(((N+1) n)^3): for small ``n``.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.atleast_2d(np.asarray(B, dtype=float))
    n = A.shape[0]
    t = nonneg(tau, "delay", positive=True)
    x = np.cos(np.pi * np.arange(N + 1) / N)
    c = np.ones(N + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(N + 1)
    dx = x[:, None] - x[None, :]
    Dm = np.outer(c, 1.0 / c) / (dx + np.eye(N + 1))
    Dm -= np.diag(Dm.sum(axis=1))
    Dm *= 2.0 / t
    M = np.kron(Dm, np.eye(n))
    M[:n, :] = 0.0
    M[:n, :n] = A
    M[:n, N * n:] = B
    return np.linalg.eigvals(M)
