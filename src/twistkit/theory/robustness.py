"""Linear theory of the controlled twisted state when the paper's assumptions fail.

Four perturbations of eq. (eqn:dsys) are treated, all about the q-twisted state ``v = 0``
in the frame of the target (the variables of eq. (eqn:dsys1)), whose Jacobian ``J`` on a
circulant graph (ring, complete) is circulant with the exact finite-n spectrum
``lam_m = a_m - b1`` of :func:`twistkit.theory.spectrum.finite_n_eigenvalues`
(``a_m`` the spectrum without feedback, ``a_0 = 0`` the rotation mode):

Heterogeneous frequencies
    ``omega_k = omega + delta_omega_k`` while the target keeps ``Omega_D^n`` of the base
    ``omega``: ``dv/dt = f(v) + delta_omega``.  The equilibrium of the linearisation is
    ``v* = -J^{-1} delta_omega`` (:func:`linear_response`), diagonal in Fourier space;
    the mean of ``delta_omega`` drives the ``m = 0`` mode, ``mean(v*) = mean(delta_omega)/b1``.
Additive noise
    ``dv = J v dt + sqrt(2 D) dW`` is an Ornstein-Uhlenbeck process.  ``J`` is circulant,
    hence normal (``J = U Lambda U^*`` with the unitary DFT ``U``) although not symmetric
    when ``sigma != 0``; the Lyapunov equation ``J C + C J^T + 2 D I = 0`` is then solved by
    ``C = U diag(D / (-Re lam_m)) U^*``, so the stationary mean-square deviation is
    ``msd = tr(C)/n = (D/n) sum_m 1/(-Re lam_m)`` (:func:`noise_msd`; Gardiner, *Stochastic
    Methods*, sec. 4.5.6, for the OU covariance).
Delayed feedback
    ``b1 e(t - tau) + b3 e(t - tau)^3``: per mode ``lam = a_m - b1 exp(-lam tau)``, solved by
    ``lam = a_m + W_k(-b1 tau exp(-a_m tau)) / tau`` over the branches ``W_k`` of the
    Lambert W function (Asl & Ulsoy, J. Dyn. Sys. Meas. Control 125 (2003) 215); the critical
    delay is the first crossing of the imaginary axis (:func:`critical_delay`).
Partial (pinning) control
    feedback on a subset ``P`` of the nodes: ``J_P = A - b1 diag(mask)``; block-circulant
    when the mask is periodic (``every:m``), which is solved by one ``m x m`` eigenproblem
    per wavenumber (Davis, *Circulant Matrices*, sec. 5.8), dense otherwise.

Every formula is checked by an independent route in ``tests/test_theory_robustness.py``
(dense matrices, Lyapunov solver, Chebyshev pseudospectral DDE generator, simulations).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import brentq
from scipy.special import lambertw

from twistkit.errors import ParameterError
from twistkit.models.perturbations import OMEGA_DISTRIBUTIONS, control_mask, frequency_offsets
from twistkit.theory.spectrum import circulant_eigenvalues

__all__ = [
    "OMEGA_DISTRIBUTIONS",
    "frequency_offsets",
    "offset_variance",
    "twisted_spectrum",
    "cl_twisted_spectrum",
    "jacobian_row",
    "linear_response",
    "response_rms",
    "expected_response_msd",
    "HeterogeneityMargin",
    "heterogeneity_margin",
    "noise_msd",
    "noise_msd_cl",
    "lyapunov_msd",
    "delay_roots",
    "delay_abscissa",
    "DelayThreshold",
    "critical_delay",
    "DelayChart",
    "delay_stability_chart",
    "dde_generator_eigenvalues",
    "control_mask",
    "mask_period",
    "partial_control_jacobian",
    "partial_control_eigenvalues",
    "pinned_eigenvalues",
    "PartialControl",
    "partial_control",
    "robustness_predictions",
    "rms_deviation",
]

# ============================================================================ helpers
def _nonneg(value: Any, name: str, *, positive: bool = False) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "a finite number", "not a number") from None
    ok = math.isfinite(x) and (x > 0 if positive else x >= 0)
    if not ok:
        raise ParameterError(name, value, f"a finite number {name} {'>' if positive else '>='} 0")
    return x


def _graph(params, graph):
    from twistkit.graphs import Coupling, make_graph

    if isinstance(graph, Coupling):
        if graph.n != params.n:
            raise ParameterError("graph", graph.n, f"a graph with n = {params.n} nodes")
        return graph
    return make_graph(graph, params.n, params.kappa)


def _circulant_weights(params, graph) -> np.ndarray:
    g = _graph(params, graph)
    if not g.circulant:
        raise ParameterError("graph", g.kind, "a circulant graph (ring, complete)",
                             "not circulant")
    return np.asarray(g.offset_weights(), dtype=float)


def twisted_spectrum(params, graph="ring", *, b1: float | None = None) -> np.ndarray:
    """Exact spectrum ``lam_m`` of the KM Jacobian at the twisted state, ``m = 0..n-1``.

    :func:`twistkit.theory.spectrum.circulant_eigenvalues` on the graph of ``params``;
    ``b1`` defaults to ``params.b1`` (``b1 = 0`` gives ``a_m``, with ``a_0 = 0``).

    Examples
    --------
    >>> import twistkit as tk
    >>> lam = twisted_spectrum(tk.Params(n=8, kappa=0.25, b1=0.1))
    >>> complex(lam[0])
    (-0.1+0j)
    """
    b = params.b1 if b1 is None else _nonneg(b1, "b1")
    return circulant_eigenvalues(_circulant_weights(params, graph), params.q, params.sigma, b)


def cl_twisted_spectrum(q: int, kappa: float, sigma: float, b1: float = 0.0,
                        l_max: int = 4096) -> np.ndarray:
    """CL spectrum of section 3 as one array: modes ``l = 0, +-1, ..., +-l_max`` and the limit.

    :func:`twistkit.theory.spectrum.cl_eigenvalues` for ``exp(+2 pi i l x)``, their complex
    conjugates for ``exp(-2 pi i l x)``, and the accumulation point
    ``chi_1(inf) cos(sigma) - b1`` (real: ``chi_2 -> 0``) that the modes ``l -> inf``
    approach, so that infima over modes (:func:`critical_delay`, :func:`noise_msd_cl`) are
    attained on the array.
    """
    from twistkit.theory.spectrum import chi1_limit, cl_eigenvalues

    b = _nonneg(b1, "b1")
    l = np.arange(0, int(l_max) + 1)
    lam = np.asarray(cl_eigenvalues(l, q, kappa, sigma, b), dtype=complex)
    lim = chi1_limit(q, kappa) * math.cos(sigma) - b
    return np.concatenate([lam, np.conj(lam[1:]), [lim + 0j]])


def jacobian_row(params, graph="ring") -> np.ndarray:
    """First row ``c(d)`` of the circulant Jacobian at the twisted state, without feedback.

    ``(J x)_k = sum_d c(d) x_{k+d}`` with ``c(d) = w(d) cos(2 pi q d/n + sigma)/n`` for
    ``d != 0`` and ``c(0) = -sum_{d != 0} c(d)`` (eq. (eqn:dsys1) linearised; the same row as
    :meth:`twistkit.model.KuramotoProblem.jacobian`).  Its DFT ``sum_d c(d) e^{2 pi i m d/n}``
    is :func:`twisted_spectrum` at ``b1 = 0`` (checked in the tests).
    """
    w = _circulant_weights(params, graph)
    n = w.size
    d = np.arange(n)
    c = w * np.cos(2 * np.pi * params.q * d / n + params.sigma) / n
    c[0] = 0.0
    c[0] = -c.sum()
    return c


# ============================================================================ heterogeneity
def offset_variance(spread: float, dist: str = "gaussian") -> float:
    """Variance of one offset drawn by :func:`frequency_offsets` (``inf`` for lorentzian)."""
    gamma = _nonneg(spread, "omega_spread")
    if dist not in OMEGA_DISTRIBUTIONS:
        raise ParameterError("omega_dist", dist, " or ".join(OMEGA_DISTRIBUTIONS), "unknown")
    if dist == "lorentzian":
        return math.inf if gamma > 0 else 0.0
    return gamma**2 if dist == "gaussian" else gamma**2 / 3.0


def _check_spectrum(lam) -> np.ndarray:
    lam = np.asarray(lam, dtype=complex)
    if lam.ndim != 1 or lam.size < 1:
        raise ParameterError("eigenvalues", lam.shape, "a 1-D array of n eigenvalues")
    return lam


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
    lam = _check_spectrum(lam)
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
    """``sqrt((1/n) sum_k v*_k^2)`` of :func:`linear_response` (no mean removed)."""
    v = linear_response(lam, delta_omega)
    return float(np.sqrt(np.mean(v * v)))


def expected_response_msd(lam, variance: float, mean: float = 0.0) -> float:
    """``E[(1/n) sum_k v*_k^2]`` for i.i.d. offsets of the given mean and variance.

    By Parseval ``(1/n) sum |v*_k|^2 = (1/n^2) sum_m |X_m|^2 / |lam_m|^2`` with
    ``E|X_m|^2 = n variance`` (``+ n^2 mean^2`` for ``m = 0``), hence
    ``(variance/n) sum_m 1/|lam_m|^2 + mean^2/|lam_0|^2``.
    """
    lam = _check_spectrum(lam)
    var = _nonneg(variance, "variance") if not (variance == math.inf) else math.inf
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
    """The b1 margin under which the controlled state stays within ``distance`` of the target.

    Parameters
    ----------
    a : array of complex, shape (n,)
        Spectrum without feedback (:func:`twisted_spectrum` with ``b1=0``).
    delta_omega : array, shape (n,)
    distance : float
        Allowed rms deviation ``> 0``.

    Examples
    --------
    >>> import numpy as np
    >>> m = heterogeneity_margin(np.zeros(4, complex), np.full(4, 0.1), 0.05)
    >>> round(m.b1_required, 9), round(m.b1_bound, 9)
    (2.0, 2.0)
    """
    a = _check_spectrum(a)
    r = _nonneg(distance, "distance", positive=True)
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


# ============================================================================ noise
def noise_msd(lam, D: float) -> float:
    """Stationary mean-square deviation of ``dv = J v dt + sqrt(2D) dW``, J circulant.

    ``msd = E[(1/n) sum_k v_k^2] = (D/n) sum_m 1/(-Re lam_m)`` (module docstring; no mean
    removed, the ``m = 0`` mode contributes ``D/(n b1)``).  ``inf`` if some ``Re lam >= 0``.

    Examples
    --------
    >>> import numpy as np
    >>> noise_msd(np.full(5, -2.0 + 1j), 0.1)
    0.05
    """
    lam = _check_spectrum(lam)
    d = _nonneg(D, "noise")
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

    d = _nonneg(D, "noise")
    b = _nonneg(b1, "b1")
    rate = b - chi1_limit(q, kappa) * math.cos(sigma)
    return d / rate if rate > 0 else math.inf


def lyapunov_msd(jac: np.ndarray, D: float) -> float:
    """``tr(C)/n`` of the stationary covariance for any (dense) stable ``J``.

    Solves ``J C + C J^T = -2 D I`` with SciPy's Bartels-Stewart solver; the route for
    non-circulant Jacobians (partial control) and the check of :func:`noise_msd`.
    """
    from scipy.linalg import solve_continuous_lyapunov

    jac = np.asarray(jac, dtype=float)
    d = _nonneg(D, "noise")
    n = jac.shape[0]
    c = solve_continuous_lyapunov(jac, -2.0 * d * np.eye(n))
    return float(np.trace(c) / n)


# ============================================================================ delay
def delay_roots(a, b1: float, tau: float, branches: int = 3) -> np.ndarray:
    """Roots of ``lam = a - b1 exp(-lam tau)`` on the Lambert W branches ``|k| <= branches``.

    ``lam_k = a + W_k(-b1 tau exp(-a tau)) / tau``; returns shape ``(2 branches + 1, len(a))``
    (``tau = 0``: one row ``a - b1``).  The principal branch ``k = 0`` carries the rightmost
    root (Shinozaki & Mori, Automatica 42 (2006) 1791; checked in the tests).
    """
    a = np.atleast_1d(np.asarray(a, dtype=complex))
    b = _nonneg(b1, "b1")
    t = _nonneg(tau, "delay")
    if t == 0 or b == 0:
        return (a - b)[None, :]
    z = -b * t * np.exp(-a * t)
    ks = np.arange(-int(branches), int(branches) + 1)
    return np.array([a + lambertw(z, k) / t for k in ks])


def delay_abscissa(a, b1: float, tau: float, branches: int = 3) -> float:
    """Spectral abscissa (largest real part of all roots, all modes) of the delayed loop."""
    return float(np.max(delay_roots(a, b1, tau, branches).real))


@dataclass(frozen=True)
class DelayThreshold:
    """First crossing of the imaginary axis as the delay grows (see :func:`critical_delay`).

    Attributes
    ----------
    tau_c : float or None
        Critical delay; ``None`` if stable for all delays; ``0.0`` if unstable at ``tau = 0``.
    omega_c : float or None
        ``|Im lam|`` of the crossing root (``None`` with ``tau_c``).
    mode : int or None
        Index ``m`` of the crossing mode in ``a``.
    stable_without_delay : bool
    """

    tau_c: float | None
    omega_c: float | None
    mode: int | None
    stable_without_delay: bool


def critical_delay(a, b1: float) -> DelayThreshold:
    """Critical delay ``tau_c(b1)`` of ``lam = a_m - b1 exp(-lam tau)`` over all modes.

    A root ``lam = i w`` needs ``|i w - a| = b1``: ``w = Im a +- s``,
    ``s = sqrt(b1^2 - Re a^2)`` (no crossing for ``b1 < |Re a|``), and
    ``exp(-i w tau) = (a - i w)/b1``, whence the smallest ``tau > 0``.  At the crossing
    ``sign Re(d lam/d tau) = sign(w (w - Im a))`` (implicit differentiation), so only those
    crossings destabilise; the first one over all modes is ``tau_c`` (all roots are in the
    left half plane for ``tau < tau_c`` when stable at ``tau = 0``, and new roots enter from
    ``Re lam = -inf``).  With every node controlled the rotation mode ``a_0 = 0`` alone gives
    ``tau = pi/(2 b1)``, so ``tau_c <= pi/(2 b1)``.

    Examples
    --------
    >>> import numpy as np
    >>> th = critical_delay(np.zeros(1, complex), 1.0)
    >>> round(th.tau_c / np.pi, 12), round(th.omega_c, 12)
    (0.5, 1.0)
    """
    a = np.atleast_1d(np.asarray(a, dtype=complex))
    b = _nonneg(b1, "b1")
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
    """Stability chart in the ``(b1, tau)`` plane.

    ``abscissa[i, j]`` is the largest real part at ``b1_values[i]``, ``tau_values[j]``
    (Lambert W); ``tau_c[i]`` the critical delay (``nan``: stable for all delays, ``0``:
    unstable at ``tau = 0``).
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
    """The ``(b1, tau)`` stability chart of the delayed feedback for the spectrum ``a``."""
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
    t = _nonneg(tau, "delay", positive=True)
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


# ============================================================================ partial control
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
    jac[np.diag_indices(n)] -= _nonneg(b1, "b1") * np.asarray(mask, dtype=float)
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
    b = _nonneg(b1, "b1")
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


# ============================================================================ summary
def robustness_predictions(
    params,
    graph="ring",
    *,
    noise: float | None = None,
    delay: float | None = None,
    delta_omega: np.ndarray | None = None,
    controlled: np.ndarray | None = None,
    model: str = "km",
) -> dict[str, Any]:
    """The theory keys for each option given (``None``: option absent, key omitted).

    ``delay``: ``critical_delay`` and ``delay_crossing_frequency`` (``None`` if stable for
    all delays; ``critical_delay = 0`` if unstable already without delay) and
    ``delay_stable`` (the abscissa at the given delay is negative); ``noise``:
    ``msd_predicted`` (:func:`noise_msd`) and ``msd_predicted_cl``; ``delta_omega``:
    ``rms_deviation_predicted`` (:func:`response_rms`); ``controlled`` (a mask):
    ``critical_b1``, ``stabilisable``, ``pinned_abscissa``, ``partial_method``.  Circulant
    graphs only; the options are not combined (each is predicted about the plain state).
    ``model = "cl"``: the delay from :func:`cl_twisted_spectrum` and the noise from
    :func:`noise_msd_cl` (``msd_predicted``); heterogeneity and partial control are KM-only.

    Examples
    --------
    >>> import twistkit as tk
    >>> d = robustness_predictions(tk.Params(n=50, kappa=0.3, b1=0.5), noise=0.01)
    >>> sorted(d)
    ['msd_predicted', 'msd_predicted_cl']
    """
    from twistkit.models.spec import ModelSpec

    continuum = not ModelSpec(model).is_network  # validates the name
    out: dict[str, Any] = {}
    if delay is not None:
        tau = _nonneg(delay, "delay")
        if continuum:
            a = cl_twisted_spectrum(params.q, params.kappa, params.sigma)
        else:
            a = twisted_spectrum(params, graph, b1=0.0)
        th = critical_delay(a, params.b1)
        out["critical_delay"] = th.tau_c
        out["delay_crossing_frequency"] = th.omega_c
        out["delay_stable"] = bool(delay_abscissa(a, params.b1, tau) < 0)
    if noise is not None:
        cl = noise_msd_cl(params.q, params.kappa, params.sigma, params.b1, noise)
        if continuum:
            out["msd_predicted"] = cl
        else:
            out["msd_predicted"] = noise_msd(twisted_spectrum(params, graph), noise)
            out["msd_predicted_cl"] = cl
    if continuum and (delta_omega is not None or controlled is not None):
        raise ParameterError("model", model, "km for heterogeneity and partial control")
    if delta_omega is not None:
        out["rms_deviation_predicted"] = response_rms(twisted_spectrum(params, graph),
                                                      delta_omega)
    if controlled is not None:
        res = partial_control(jacobian_row(params, graph), controlled)
        out["critical_b1"] = res.critical_b1
        out["stabilisable"] = res.stabilisable
        out["pinned_abscissa"] = res.pinned_abscissa
        out["partial_method"] = res.method
    return out


def rms_deviation(t: np.ndarray, v: np.ndarray, t_end: float | None = None) -> float:
    """Simulated counterpart of the predictions: the issue's ``rms_deviation``.

    ``sqrt`` of the time average, over the saved times in ``[t_end/2, t_end]``, of
    ``(1/n) sum_k v_k(t)^2`` (``v`` the deviation from the target orbit, no mean removed);
    ``t_end`` defaults to ``t[-1]``.  Its square estimates :func:`noise_msd` (noise) and
    :func:`response_rms` squared (heterogeneity).

    Examples
    --------
    >>> import numpy as np
    >>> rms_deviation(np.array([0.0, 1.0, 2.0]), np.array([[9.0, 9.0], [1.0, 1.0], [1.0, -1.0]]))
    1.0
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(v, dtype=float)
    if v.ndim != 2 or v.shape[0] != t.size or t.size == 0:
        raise ParameterError("v", v.shape, "states of shape (len(t), n)")
    te = float(t[-1]) if t_end is None else float(t_end)
    sel = (t >= te / 2) & (t <= te)
    if not np.any(sel):
        raise ParameterError("t", te, "saved times in [t_end/2, t_end]", "none saved")
    return float(np.sqrt(np.mean(np.mean(v[sel] ** 2, axis=1))))
