"""Linear and weakly nonlinear theory of the q-twisted state for any translation-invariant
coupling kernel ``W``, through its Fourier coefficients ``W_hat(m)``.

CL spectrum
-----------
Linearising ``int W(x - y) sin(u(y) - u(x) + sigma) dy`` at ``u = 2 pi q x`` on
``phi = exp(2 pi i l x)`` gives, with ``W`` even (section 3 with the box multiplier ``S``
replaced by ``W_hat``, :mod:`twistkit.theory.spectrum`)::

    lambda_l = chi_1^W(l, q) cos(sigma) - b1 - i chi_2^W(l, q) sin(sigma),
    chi_1^W(l, q) = (W_hat(l - q) + W_hat(l + q)) / 2 - W_hat(q),
    chi_2^W(l, q) = (W_hat(l - q) - W_hat(l + q)) / 2,

which is ``chi_1, chi_2`` of section 3 for the box.  By Riemann-Lebesgue
``chi_1^W(l, q) -> -W_hat(q)`` and ``|chi_1^W(l, q) + W_hat(q)| <= T(l - q)`` with ``T`` the
kernel's tail bound
(:meth:`~twistkit.graphs.coupling_kernels.CouplingKernel.tail_bound`, ``V/(pi m)`` for a
kernel of total variation ``V``); that bound truncates the supremum of the critical gain
exactly as for the box.

Finite n
--------
The weighted circulant graph ``w(d) = W(d/n)`` (:func:`twistkit.graphs.coupling_kernels.
kernel_graph`) has the exact Jacobian spectrum of
:func:`twistkit.theory.spectrum.circulant_eigenvalues` (an FFT).  Each ``lambda_m(n)`` is a
Riemann sum of the CL integral, so it converges to ``lambda_m`` at the rate of that rule
(``O(1/n)`` for a jump such as the box's, ``O(1/n^2)`` for a kink at ``x = 0`` such as
``exp(-|x|/ell)``'s, to rounding for a trigonometric polynomial such as the cos kernel).

Normal form
-----------
The closed forms of ``a_1, a_2`` of section 4 are, for the box,
``a_1(q, j) = (S(q + j) - S(q - j))/2`` and ``a_2(q, j) = -(S(q + j) + S(q - j))/2`` (the
printed case distinction ``j = q`` is the ``S(0) = 2 kappa`` case); they are the only way the
kernel enters eq. (16), so ``a_1^W, a_2^W`` with ``W_hat`` in place of ``S`` give
``beta_1, ..., rho_2``, Proposition prop:4a and eqs. (19), (23) for any
kernel (:func:`kernel_coefficients`: the one assembly
:func:`twistkit.theory.normal_form.assemble_coefficients`, also behind
:func:`~twistkit.theory.normal_form.coefficients`, with which it agrees to rounding for the
box).  The independent route is the Galerkin normal form of
:mod:`twistkit.theory.numerical` run with the kernel's multipliers
(:func:`kernel_numerical_normal_form`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.graphs.coupling_kernels import CouplingKernel, parse_kernel
from twistkit.theory.normal_form import (
    NormalFormCoefficients,
    assemble_coefficients,
    rth_amplitude,
)
from twistkit.theory.spectrum import (
    check_b1,
    check_b3,
    check_q,
    check_sigma,
    circulant_eigenvalues,
)

__all__ = [
    "kernel_chi1",
    "kernel_chi2",
    "kernel_cl_eigenvalues",
    "kernel_sup_mode",
    "kernel_critical_b1",
    "kernel_finite_n_eigenvalues",
    "kernel_finite_n_critical_b1",
    "kernel_a1",
    "kernel_a2",
    "kernel_coefficients",
    "kernel_numerical_normal_form",
    "kernel_hopf_period",
    "analyse_kernel",
]


def _k(kernel: Any) -> CouplingKernel:
    return parse_kernel(kernel)


# ----------------------------------------------------------------------------- CL spectrum
def kernel_chi1(l, q: int, kernel):
    """``chi_1^W(l, q) = (W_hat(l - q) + W_hat(l + q))/2 - W_hat(q)`` (module docstring).

    Vectorised over ``l``.

    Examples
    --------
    >>> from twistkit.theory.spectrum import chi1
    >>> abs(kernel_chi1(3, 1, "box:0.4") - chi1(3, 1, 0.4)) < 1e-15
    True
    """
    q, k = check_q(q), _k(kernel)
    l = np.asarray(l)
    out = 0.5 * (k.fourier(l - q) + k.fourier(l + q)) - k.fourier(q)
    return out if np.ndim(out) else float(out)


def kernel_chi2(l, q: int, kernel):
    """``chi_2^W(l, q) = (W_hat(l - q) - W_hat(l + q))/2`` (module docstring), vectorised."""
    q, k = check_q(q), _k(kernel)
    l = np.asarray(l)
    out = 0.5 * (k.fourier(l - q) - k.fourier(l + q))
    return out if np.ndim(out) else float(out)


def kernel_cl_eigenvalues(l, q: int, kernel, sigma: float, b1: float):
    """CL eigenvalue of ``exp(+2 pi i l x)``; ``l = 0`` gives ``-b1`` (module docstring)."""
    l = np.asarray(l)
    lam = (kernel_chi1(l, q, kernel) * math.cos(sigma) - b1
           - 1j * kernel_chi2(l, q, kernel) * math.sin(sigma))
    lam = np.where(l == 0, -b1 + 0j, lam)
    return lam if lam.ndim else complex(lam)


def kernel_sup_mode(
    q: int,
    kernel,
    sigma: float,
    *,
    exclude: int | None = None,
    l_max: int | None = None,
    stop_below: float | None = None,
) -> tuple[float, int, float, int]:
    """``sup_{l >= 1, l != exclude} chi_1^W(l, q) cos(sigma)`` with a justified truncation.

    As :func:`twistkit.theory.spectrum.sup_mode_eigen_real`: the search over ``l <= L``
    (``L`` growing by 4) stops once the best value exceeds
    ``-W_hat(q) cos(sigma) + |cos sigma| T(L + 1 - q)``, a bound on every ``l > L``.
    ``l_max`` defaults to ``2^20`` for analytic kernels and ``4096`` for quadrature tables.

    Returns
    -------
    (value, mode, upper_bound, L)
    """
    q, k = check_q(q), _k(kernel)
    cs = math.cos(float(sigma))
    lim = -float(k.fourier(q)) * cs
    if l_max is None:
        l_max = 1 << 20 if k.kind in ("box", "exp", "cos") else 4096
    big_l = max(64, 8 * q)
    while True:
        l = np.arange(1, big_l + 1)
        vals = np.asarray(kernel_chi1(l, q, k), dtype=float) * cs
        if exclude is not None and 1 <= exclude <= big_l:
            vals[exclude - 1] = -np.inf
        i = int(np.argmax(vals))
        best, mode = float(vals[i]), int(l[i])
        tail = lim + abs(cs) * k.tail_bound(big_l + 1 - q)
        if best > tail:
            return best, mode, best, big_l
        if big_l >= l_max or (stop_below is not None and max(best, tail) < stop_below):
            return max(best, lim), mode, max(best, tail), big_l
        big_l = min(4 * big_l, l_max)


def kernel_critical_b1(q: int, kernel, sigma: float) -> tuple[float, int]:
    """Critical gain ``sup_{l >= 1} chi_1^W(l, q) cos(sigma)`` and the mode attaining it.

    Above it every mode of the CL twisted state is stable (eq. (12) with ``W_hat``).

    Examples
    --------
    >>> b, mode = kernel_critical_b1(1, "exp:0.2", 0.0)
    >>> mode
    1
    """
    value, mode, _, _ = kernel_sup_mode(q, kernel, sigma)
    return value, mode


# ----------------------------------------------------------------------------- finite n
def kernel_finite_n_eigenvalues(n: int, q: int, kernel, sigma: float, b1: float) -> np.ndarray:
    """Exact Jacobian spectrum at the twisted state of the ``n``-node kernel graph (FFT).

    ``lam[m]`` belongs to ``exp(2 pi i m k/n)``; see
    :func:`twistkit.theory.spectrum.circulant_eigenvalues`.
    """
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 3:
        raise ParameterError("n", n, "an integer n >= 3")
    q = check_q(q)
    if 2 * q >= n:
        raise ParameterError("q", q, f"an integer 1 <= q < n/2 (n = {n})")
    return circulant_eigenvalues(_k(kernel).weights(int(n)), q, sigma, b1)


def kernel_finite_n_critical_b1(n: int, q: int, kernel, sigma: float) -> tuple[float, int]:
    """``max_{m != 0} Re lambda_m(b1 = 0)`` of the ``n``-node kernel graph and its mode."""
    lam = kernel_finite_n_eigenvalues(n, q, kernel, sigma, 0.0)
    half = np.arange(1, n // 2 + 1)
    re = lam.real[half]
    i = int(np.argmax(re))
    return float(re[i]), int(half[i])


# ----------------------------------------------------------------------------- normal form
def kernel_a1(q: int, j: int, kernel) -> float:
    """``a_1^W(q, j) = (W_hat(q + j) - W_hat(q - j))/2`` (``a_1`` of section 4 for the box)."""
    k = _k(kernel)
    return 0.5 * (float(k.fourier(q + j)) - float(k.fourier(q - j)))


def kernel_a2(q: int, j: int, kernel) -> float:
    """``a_2^W(q, j) = -(W_hat(q + j) + W_hat(q - j))/2`` (``a_2`` of section 4 for the box)."""
    k = _k(kernel)
    return -0.5 * (float(k.fourier(q + j)) + float(k.fourier(q - j)))


def kernel_coefficients(q: int, kernel, sigma: float, b3: float) -> NormalFormCoefficients:
    """The centre-manifold coefficients of section 4 for any kernel (module docstring).

    Eq. (16) with ``a_1^W, a_2^W``; Proposition prop:4a with the corrected ``c_2``
    (``docs/errata.md``); ``beta`` is ``beta_0`` (eq. (19)) for ``sigma = 0`` and
    ``beta_sigma`` (eq. (23)) otherwise.  The ``kappa`` field holds the box's
    half-width (``nan`` for other kernels).
    """
    q, k = check_q(q), _k(kernel)
    return assemble_coefficients(KernelCoefficients(q, k, float(sigma)), float(b3))


@dataclass(frozen=True)
class KernelCoefficients:
    """The section-4 ingredients of any kernel through its Fourier coefficients
    (:class:`twistkit.theory.normal_form.CouplingCoefficients`).

    Examples
    --------
    >>> from twistkit.graphs.coupling_kernels import parse_kernel
    >>> src = KernelCoefficients(1, parse_kernel("box:0.5"), 0.0)
    >>> src.kappa
    0.5
    """

    q: int
    kernel: CouplingKernel
    sigma: float

    @property
    def kappa(self) -> float:
        """The box's half-width (``nan`` for other kernels)."""
        return float(self.kernel.value) if self.kernel.is_box else math.nan

    def a1(self, j: int) -> float:
        return kernel_a1(self.q, j, self.kernel)

    def a2(self, j: int) -> float:
        return kernel_a2(self.q, j, self.kernel)

    def chi1(self, j: int) -> float:
        return float(kernel_chi1(j, self.q, self.kernel))

    def chi2(self, j: int) -> float:
        return float(kernel_chi2(j, self.q, self.kernel))

    def mu_max(self) -> tuple[float, int]:
        b1q = float(kernel_chi1(self.q, self.q, self.kernel)) * math.cos(self.sigma)
        _, mode, upper, _ = kernel_sup_mode(self.q, self.kernel, self.sigma, exclude=self.q,
                                            stop_below=b1q)
        return upper - b1q, mode


def kernel_numerical_normal_form(q: int, kernel, sigma: float, b3: float = 0.0, **kw):
    """The independent Galerkin normal form (:func:`twistkit.theory.numerical.
    numerical_normal_form`) with the kernel's multipliers."""
    from twistkit.theory.numerical import numerical_normal_form

    return numerical_normal_form(q, 0.5, sigma, b3, kernel=_k(kernel), **kw)


def kernel_hopf_period(q: int, kernel, sigma: float) -> float:
    """``2 pi / |nu_q|`` with ``nu_q = chi_2^W(q, q) sin(sigma)`` (Theorem thm:4b)."""
    n = float(kernel_chi2(q, q, kernel)) * math.sin(sigma)
    return math.inf if n == 0 else 2 * math.pi / abs(n)


def analyse_kernel(
    q: int,
    kernel,
    sigma: float,
    b3: float,
    b1: float | None = None,
    n: int | None = None,
) -> dict[str, Any]:
    """:func:`twistkit.theory.analyse` for any kernel (the ``twistkit theory --kernel`` dict).

    Keys ``q, kernel, sigma, b3, b1q, critical_b1, critical_mode, critical_b1_upper, beta1,
    ..., beta, beta_numerical, beta_rel_diff, bifurcation, supercritical, hypotheses_hold,
    mu_max, mu_max_mode, hopf_period, fourier_error`` (and ``kernel_sha256``, the SHA-256 of a
    kernel file's contents); with ``n`` also
    ``finite_n_critical_b1, finite_n_critical_mode``; with ``b1`` ``stable, predicted_r``
    (and ``stable_finite_n, predicted_r_finite_n`` with both).
    """
    from twistkit.theory.numerical import check_galerkin_q

    q = check_galerkin_q(q)  # before any work of size q
    k = _k(kernel)
    sigma = check_sigma(sigma)
    b3 = check_b3(b3)
    nf = kernel_coefficients(q, k, sigma, b3)
    num = kernel_numerical_normal_form(q, k, sigma, b3)
    b1c, mode, upper, _ = kernel_sup_mode(q, k, sigma)
    out: dict[str, Any] = {
        "q": q, "kernel": k.text, "sigma": sigma, "b3": b3, "b1q": nf.b1q,
        "critical_b1": b1c, "critical_mode": mode, "critical_b1_upper": upper,
    }
    for key in ("beta1", "beta2", "delta1", "delta2", "rho1", "rho2", "mu2q", "nuq", "nu2q",
                "c1", "c2", "beta1bar", "beta1sigma", "beta"):
        out[key] = getattr(nf, key)
    out["beta_numerical"] = num.beta
    out["beta_rel_diff"] = (
        abs(num.beta - nf.beta) / abs(num.beta) if num.beta != 0 else abs(nf.beta)
    )
    out.update(
        bifurcation=nf.bifurcation, supercritical=nf.supercritical,
        hypotheses_hold=nf.hypotheses_hold, mu_max=nf.mu_max, mu_max_mode=nf.mu_max_mode,
        hopf_period=kernel_hopf_period(q, k, sigma), fourier_error=k.fourier_error,
    )
    if k.sha256 is not None:  # a kernel read from a file: the contents the values come from
        out["kernel_sha256"] = k.sha256
    if mode != q:
        out["note"] = (f"the first mode to lose stability is l = {mode}, not q: the twisted "
                       f"state is already unstable at b1 = b1q")
    if b1 is not None:
        b1 = check_b1(b1)
        out["b1"] = b1
        out["stable"] = bool(b1 > 0 and b1 > b1c)
        out["predicted_r"] = rth_amplitude(b1, nf.b1q, nf.beta)
    if n is not None:
        if isinstance(n, bool) or not isinstance(n, int) or n < 3 or 2 * q >= n:
            raise ParameterError("n", n, f"an integer n >= 3 with n > 2 q (q = {q})")
        fb1, fmode = kernel_finite_n_critical_b1(n, q, k, sigma)
        out["n"] = n
        out["finite_n_critical_b1"] = fb1
        out["finite_n_critical_mode"] = fmode
        if b1 is not None:
            out["stable_finite_n"] = bool(b1 > 0 and b1 > fb1)
            out["predicted_r_finite_n"] = rth_amplitude(b1, fb1, nf.beta)
    return out
