"""Centre-manifold coefficients of the bifurcation at ``b1 = b_{1q}`` (section 4).

Every formula of eq. (16), Proposition prop:4a, eqs. (19), (22) and
(23) is implemented here once, as printed.  The tests check each against the
independent Galerkin computation of :mod:`twistkit.theory.numerical` (which reads the
coefficients off the CL vector field and computes the cubic normal-form coefficient with
Kuznetsov's formula); they agree to rounding for q = 1..8 (``docs/theory.md``).

Three printed statements of section 4 do *not* follow from these formulas and are corrected
(``docs/errata.md``):

- the kappa = 1/2 closed form of ``bar beta_{1 sigma}`` is
  ``cos(sigma) sin^2(sigma) / (2 (4 - 3 cos^2 sigma))`` (:func:`beta1sigma_half`), not
  ``3 cos(sigma) sin^2(sigma) / (2 (4 - 3 cos^2 sigma))`` (:func:`beta1sigma_half_published`);
- ``c_2`` of Proposition prop:4a: the sign of its ``rho_2 sin(sigma)`` term is reversed in
  print; solving the homological equation for ``w = xi_2q + i eta_2q = (c_1 - i c_2) z^2``
  (``z = xi_q + i eta_q``) gives ``c_2 = (mu_2q rho_1 cos s + (2 nu_q - nu_2q) rho_2 sin s)/D``,
  confirmed by the Galerkin centre manifold.  ``c2`` is the corrected value and
  ``c2_published`` the printed one (they agree at sigma = 0);
- ``mu_{2q} = -b_{1q} + chi_1(2q, q)`` (the definition in eq. (16)) is not
  ``-kappa + sin(2 pi q kappa)/(2 pi q)`` except at kappa = 1/2.

The definition of ``mu_j`` is used for every ``j != q`` (the printed ``j in N \\ {1}`` is a
typo for ``N \\ {q}``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass
from typing import Protocol

import numpy as np

from twistkit.errors import ParameterError
from twistkit.theory.spectrum import b1q as _b1q
from twistkit.theory.spectrum import check_kappa, check_q, chi1, chi2, sup_mode_eigen_real

__all__ = [
    "rth_amplitude",
    "a1",
    "a2",
    "mu",
    "nu",
    "NormalFormCoefficients",
    "coefficients",
    "assemble_coefficients",
    "CouplingCoefficients",
    "BoxCoefficients",
    "beta1sigma_half",
    "beta1sigma_half_published",
    "predicted_r",
    "hopf_period",
]

PI = math.pi


def a1(q: int, j: int, kappa: float) -> float:
    """``a_1(q, j)`` of section 4 (integers ``q >= 1``, ``j >= 0``)."""
    q, kappa = check_q(q), check_kappa(kappa)
    j = int(j)
    if j == q:
        return math.sin(4 * PI * q * kappa) / (4 * PI * q) - kappa
    return (
        q * math.sin(2 * PI * j * kappa) * math.cos(2 * PI * q * kappa)
        - j * math.cos(2 * PI * j * kappa) * math.sin(2 * PI * q * kappa)
    ) / (PI * (q * q - j * j))


def a2(q: int, j: int, kappa: float) -> float:
    """``a_2(q, j)`` of section 4 (integers ``q >= 1``, ``j >= 0``)."""
    q, kappa = check_q(q), check_kappa(kappa)
    j = int(j)
    if j == q:
        return -math.sin(4 * PI * q * kappa) / (4 * PI * q) - kappa
    return (
        j * math.sin(2 * PI * j * kappa) * math.cos(2 * PI * q * kappa)
        - q * math.cos(2 * PI * j * kappa) * math.sin(2 * PI * q * kappa)
    ) / (PI * (q * q - j * j))


def mu(j, q: int, kappa: float, sigma: float):
    """``mu_j = -b_{1q} + chi_1(j, q) cos(sigma)`` (eq. (16)), vectorised over ``j``.

    The real part of the eigenvalue of mode ``j`` at ``b1 = b_{1q}``; defined for every
    ``j != q`` (``mu_q = 0``).
    """
    return -_b1q(q, kappa, sigma) + chi1(j, q, kappa) * math.cos(sigma)


def nu(j, q: int, kappa: float, sigma: float):
    """``nu_j = chi_2(j, q) sin(sigma)`` (eq. (16)), vectorised over ``j``."""
    return chi2(j, q, kappa) * math.sin(sigma)


def beta1sigma_half(sigma: float) -> float:
    r"""The coefficient $\bar\beta_{1\sigma}$ at $\kappa = 1/2$ (any $q$), in closed form.

    $$\bar\beta_{1\sigma} = \frac{\cos\sigma\,\sin^2\sigma}{2\,(4 - 3\cos^2\sigma)} ,$$

    derived from eq. (23) of the paper with the $\kappa = 1/2$ values $\beta_1 = 1/4$,
    $\delta_1 = -1/2$, $\delta_2 = 0$, $\rho_1 = -1/4$, $\rho_2 = 1/4$,
    $\mu_{2q} = -\cos\sigma/2$, $\nu_q = \sin\sigma/2$, $\nu_{2q} = 0$, and confirmed by the
    Galerkin normal form and by continuum-limit simulations. The closed form printed in the
    paper is three times larger (errata page, entry E5).

    Parameters
    ----------
    sigma : float
        Phase lag.

    Returns
    -------
    float
        $\bar\beta_{1\sigma}$.

    Examples
    --------
    >>> import math
    >>> round(beta1sigma_half(math.pi / 3), 12) == round(3 / 52, 12)
    True
    >>> beta1sigma_half(0.0)
    0.0
    """
    c, s = math.cos(sigma), math.sin(sigma)
    return c * s * s / (2 * (4 - 3 * c * c))


def beta1sigma_half_published(sigma: float) -> float:
    """The closed form printed in section 4.3 (three times too large, ``docs/errata.md``)."""
    c, s = math.cos(sigma), math.sin(sigma)
    return 3 * c * s * s / (2 * (4 - 3 * c * c))


@dataclass(frozen=True)
class NormalFormCoefficients:
    r"""The centre-manifold coefficients of section 4 of the paper for one parameter set.

    Near $b_1 = b_{1q}$ the amplitude $r$ of mode $q$ obeys, with $\mu = b_1 - b_{1q}$,

    $$\dot r = -\mu r - \beta r^3 + \dots, \qquad \beta = \tfrac34 b_3 + \bar\beta_{1\sigma}$$

    (eqs. (18) and (21) of the paper). ``beta`` is $\beta_0$ for $\sigma = 0$ and
    $\beta_\sigma$ otherwise. Returned by :func:`coefficients`.

    Attributes
    ----------
    q, kappa, sigma, b3 : float
        The parameters.
    b1q : float
        The bifurcation gain $b_{1q} = \chi_1(q, q)\cos\sigma$.
    beta1, beta2, delta1, delta2, rho1, rho2 : float
        The coefficients of the quadratic and cubic terms of the reduced system (eq. (16)).
    mu2q, nuq, nu2q : float
        Real part of mode $2q$ and imaginary parts of modes $q$, $2q$ at $b_1 = b_{1q}$.
    c1, c2, c2_published : float
        The quadratic centre-manifold coefficients (Proposition 4a; ``c2_published`` the sign
        as printed, errata entry E7).
    beta1bar, beta1sigma, beta : float
        $\bar\beta_1$, $\bar\beta_{1\sigma}$ and the cubic coefficient $\beta$.
    bifurcation : str
        ``"pitchfork"`` ($\sigma = 0$: a circle of modulated twisted equilibria) or ``"hopf"``.
    supercritical : bool
        $\beta > 0$: the bifurcating family exists for $b_1 < b_{1q}$.
    hypotheses_hold : bool
        ``supercritical`` and $\mu_j < 0$ for every $j \ne q$ (Theorems 4a and 4b): the
        family is stable.
    mu_max, mu_max_mode : float, int
        The largest $\mu_j$, $j \ne q$, and its mode.

    Examples
    --------
    >>> import math
    >>> c = coefficients(1, 0.5, math.pi / 3, 0.5)
    >>> c.bifurcation, c.b1q, round(c.beta, 6), c.supercritical
    ('hopf', 0.25, 0.432692, True)
    >>> round(c.beta - 0.75 * c.b3, 12) == round(c.beta1sigma, 12)
    True
    """

    q: int
    kappa: float
    sigma: float
    b3: float
    b1q: float
    beta1: float
    beta2: float
    delta1: float
    delta2: float
    rho1: float
    rho2: float
    mu2q: float
    nuq: float
    nu2q: float
    c1: float
    c2: float
    c2_published: float
    beta1bar: float
    beta1sigma: float
    beta: float
    bifurcation: str
    supercritical: bool
    hypotheses_hold: bool
    mu_max: float
    mu_max_mode: int

    def to_dict(self) -> dict:
        """Plain ``dict`` of the fields."""
        return asdict(self)


def _mu_max_other(q: int, kappa: float, sigma: float) -> tuple[float, int]:
    """Upper bound of ``sup_{j != q} mu_j`` (exact when attained) and the mode attaining it."""
    b1 = _b1q(q, kappa, sigma)
    _, mode, upper, _ = sup_mode_eigen_real(q, kappa, sigma, exclude=q, stop_below=b1)
    return upper - b1, mode


def coefficients(q: int, kappa: float, sigma: float, b3: float) -> NormalFormCoefficients:
    r"""All centre-manifold coefficients of section 4 of the paper (cached).

    Parameters
    ----------
    q : int
        Winding number, ``q >= 1``.
    kappa : float
        Coupling range, ``0 < kappa <= 1/2``.
    sigma : float
        Phase lag, ``|sigma| < pi/2``.
    b3 : float
        Cubic gain $b_3$.

    Returns
    -------
    NormalFormCoefficients
        $b_{1q}$, the cubic coefficient $\beta = \tfrac34 b_3 + \bar\beta_{1\sigma}$, the kind
        of bifurcation and the coefficients they are made of.

    Examples
    --------
    >>> c = coefficients(1, 0.4, 0.0, 0.5)
    >>> c.bifurcation, round(c.b1q, 6), round(c.beta, 6)
    ('pitchfork', 0.137219, -0.122895)
    """
    return _coefficients(check_q(q), check_kappa(kappa), float(sigma), float(b3))


#: ``q kappa`` below which the box's closed forms lose their digits to cancellation: at
#: ``q kappa = 1e-4`` beta agrees with the independent Galerkin value to ~1e-3, at 1e-5 not
#: at all (tests/test_reliability.py checks both sides).
_KAPPA_RESOLVED = 1e-4


@functools.lru_cache(maxsize=4096)
def _coefficients(q: int, kappa: float, sigma: float, b3: float) -> NormalFormCoefficients:
    """All centre-manifold coefficients of section 4 at ``(q, kappa, sigma, b3)``.

    Parameters
    ----------
    q : int
        Twist, ``q >= 1`` (the formulas are those printed "for q in [4]"; the Galerkin check
        confirms them for every ``q`` tested, see ``docs/theory.md``).
    kappa : float
        ``0 < kappa <= 1/2``.
    sigma : float
        Phase lag, ``|sigma| < pi/2``.
    b3 : float
        Cubic gain, ``>= 0``.
    """
    q, kappa = check_q(q), check_kappa(kappa)
    sigma, b3 = float(sigma), float(b3)
    # chi_1 = (b(l-q) + b(l+q))/2 - b(q) cancels O(kappa) terms to O((q kappa)^3), and the
    # coefficients cancel further: refuse where the digits are lost instead of returning
    # noise or dividing by zero.
    if q * kappa < _KAPPA_RESOLVED:
        raise ParameterError("kappa", kappa, f"kappa >= {_KAPPA_RESOLVED / q:.2g} at q = {q} "
                             "(the box's closed forms are resolved in double precision)",
                             "too small")
    return assemble_coefficients(BoxCoefficients(q, kappa, sigma), b3)


class CouplingCoefficients(Protocol):
    """The coupling's ingredients of the section-4 assembly at one ``(q, sigma)``.

    ``a1(j)``, ``a2(j)`` are ``a_1(q, j)``, ``a_2(q, j)``; ``chi1(j)``, ``chi2(j)`` are
    ``chi_1(j, q)``, ``chi_2(j, q)``; ``mu_max()`` returns ``(sup_{j != q} mu_j, mode)``.
    ``kappa`` is the box's half-width (only stored; ``nan`` for other kernels).
    """

    @property
    def q(self) -> int: ...
    @property
    def kappa(self) -> float: ...
    @property
    def sigma(self) -> float: ...

    def a1(self, j: int) -> float: ...
    def a2(self, j: int) -> float: ...
    def chi1(self, j: int) -> float: ...
    def chi2(self, j: int) -> float: ...
    def mu_max(self) -> tuple[float, int]: ...


@dataclass(frozen=True)
class BoxCoefficients:
    """:class:`CouplingCoefficients` of the box kernel (the paper's printed closed forms).

    Examples
    --------
    >>> round(BoxCoefficients(1, 0.5, 0.0).a2(0), 12)
    -0.0
    """

    q: int
    kappa: float
    sigma: float

    def a1(self, j: int) -> float:
        return a1(self.q, j, self.kappa)

    def a2(self, j: int) -> float:
        return a2(self.q, j, self.kappa)

    def chi1(self, j: int) -> float:
        return float(chi1(j, self.q, self.kappa))

    def chi2(self, j: int) -> float:
        return float(chi2(j, self.q, self.kappa))

    def mu_max(self) -> tuple[float, int]:
        return _mu_max_other(self.q, self.kappa, self.sigma)


def assemble_coefficients(source: CouplingCoefficients, b3: float) -> NormalFormCoefficients:
    """Eqs. (16), prop:4a, (19), (23) from ``a_1(q, .)``, ``a_2(q, .)``.

    The one implementation of the section-4 assembly, shared by :func:`coefficients` (the
    printed closed forms of the box, :class:`BoxCoefficients`) and
    :func:`twistkit.theory.kernel_theory.kernel_coefficients` (any kernel, through its
    Fourier coefficients).  ``source`` gives the coupling's ingredients
    (:class:`CouplingCoefficients`).

    Examples
    --------
    >>> nf = assemble_coefficients(BoxCoefficients(1, 0.5, 0.0), 0.0)
    >>> round(nf.beta1, 12)
    0.25
    """
    q, kappa, sigma = source.q, source.kappa, source.sigma
    A1, A2, chi1, chi2 = source.a1, source.a2, source.chi1, source.chi2  # noqa: N806
    mu_max = source.mu_max
    cs, sn = math.cos(sigma), math.sin(sigma)
    beta1 = 3 / 8 * A2(0) - 1 / 2 * A2(q) + 1 / 8 * A2(2 * q)
    beta2 = 1 / 4 * A1(q) - 1 / 8 * A1(2 * q)
    delta1 = A1(q) - 1 / 2 * A1(2 * q)
    delta2 = 1 / 2 * A2(0) - 1 / 2 * A2(2 * q)
    rho1 = 1 / 2 * A1(q) - 1 / 4 * A1(2 * q)
    rho2 = 1 / 4 * A2(0) - 1 / 2 * A2(q) + 1 / 4 * A2(2 * q)
    b1q = chi1(q) * cs  # eq. (14)
    mu2q = -b1q + chi1(2 * q) * cs  # mu_j of eq. (16)
    nuq = chi2(q) * sn  # nu_j of eq. (16)
    nu2q = chi2(2 * q) * sn
    w = 2 * nuq - nu2q
    den = mu2q**2 + w**2
    if not (math.isfinite(den) and den > 0):
        raise ParameterError("kappa", kappa, "parameters where mu_2q^2 + (2 nu_q - nu_2q)^2 "
                             "> 0 (the normal form of Proposition prop:4a exists)",
                             "degenerate")
    # Proposition prop:4a
    c1 = (w * rho1 * cs - mu2q * rho2 * sn) / den
    # Printed: (mu2q rho1 cos - w rho2 sin)/den; the homological equation (and the Galerkin
    # centre manifold) give + w rho2 sin (docs/errata.md).  Both are kept.
    c2 = (mu2q * rho1 * cs + w * rho2 * sn) / den
    c2_published = (mu2q * rho1 * cs - w * rho2 * sn) / den
    # eq. (19): bar beta_1 (the sigma = 0 coefficient; b_{1q}(sigma = 0) = chi_1(q, q))
    beta1bar = beta1 + delta1 * rho1 / (-chi1(q) + chi1(2 * q))
    # eq. (23)
    beta1sigma = beta1 * cs + (
        mu2q * (delta1 * rho1 + delta2 * rho2)
        + mu2q * (delta1 * rho1 - delta2 * rho2) * math.cos(2 * sigma)
        + w * (delta1 * rho2 - delta2 * rho1) * math.sin(2 * sigma)
    ) / (2 * den)
    if sigma == 0.0:
        bifurcation = "pitchfork"
        beta = 0.75 * b3 + beta1bar  # beta_0
    else:
        bifurcation = "hopf"
        beta = 0.75 * b3 + beta1sigma  # beta_sigma
    mu_max_value, mu_mode = mu_max()
    supercritical = bool(beta > 0)
    hypotheses = bool(supercritical and mu_max_value < 0 and (sigma == 0.0 or nuq != 0.0))
    return NormalFormCoefficients(
        q=q,
        kappa=kappa,
        sigma=sigma,
        b3=b3,
        b1q=b1q,
        beta1=beta1,
        beta2=beta2,
        delta1=delta1,
        delta2=delta2,
        rho1=rho1,
        rho2=rho2,
        mu2q=mu2q,
        nuq=nuq,
        nu2q=nu2q,
        c1=c1,
        c2=c2,
        c2_published=c2_published,
        beta1bar=beta1bar,
        beta1sigma=beta1sigma,
        beta=beta,
        bifurcation=bifurcation,
        supercritical=supercritical,
        hypotheses_hold=hypotheses,
        mu_max=float(mu_max_value),
        mu_max_mode=mu_mode,
    )


def predicted_r(
    b1: float | np.ndarray,
    q: int,
    kappa: float,
    sigma: float,
    b3: float,
    b1c: float | None = None,
) -> float | np.ndarray:
    r"""Amplitude $r = \sqrt{-(b_1 - b_{1c})/\beta}$ of the bifurcating family (eq. (29)).

    ``b1c`` defaults to the continuum-limit $b_{1q}$; pass the finite-n critical gain
    (:func:`finite_n_critical_b1`) to predict a network run.

    Parameters
    ----------
    b1 : float or ndarray
        Linear gain(s).
    q, kappa, sigma, b3
        As in :class:`twistkit.Params`.
    b1c : float, optional
        The critical gain to expand about.

    Returns
    -------
    float or ndarray
        ``0.0`` for $b_1 \ge b_{1c}$ (the twisted state itself), ``nan`` when $\beta \le 0$
        (subcritical: no small-amplitude family below $b_{1c}$); an array for an array ``b1``.

    Examples
    --------
    >>> import math, numpy as np
    >>> round(float(predicted_r(0.2, 1, 0.5, math.pi / 3, 0.5)), 6)
    0.339935
    >>> np.round(predicted_r(np.array([0.1, 0.3]), 1, 0.5, math.pi / 3, 0.5), 6).tolist()
    [0.588784, 0.0]
    """
    nf = coefficients(q, kappa, sigma, b3)
    return rth_amplitude(b1, nf.b1q if b1c is None else float(b1c), nf.beta)


def rth_amplitude(b1: float | np.ndarray, b1c: float, beta: float) -> float | np.ndarray:
    """Eq. (29) given the coefficients: ``sqrt(-(b1 - b1c) / beta)`` for ``b1 < b1c``,
    ``0`` for ``b1 >= b1c``, ``nan`` below ``b1c`` when ``beta <= 0`` (subcritical).

    The one implementation behind :func:`predicted_r`, :func:`twistkit.theory.analyse` and
    the kernel theory.

    Examples
    --------
    >>> rth_amplitude(0.4, 0.5, 0.25), rth_amplitude(0.6, 0.5, 0.25)
    (0.6324555320336759, 0.0)
    """
    b1_arr = np.asarray(b1, dtype=float)
    with np.errstate(invalid="ignore"):
        r = np.where(
            b1_arr < b1c,
            np.sqrt(np.abs(b1_arr - b1c) / beta) if beta > 0 else np.nan,
            0.0,
        )
    return float(r) if r.ndim == 0 else r


def hopf_period(q: int, kappa: float, sigma: float) -> float:
    r"""Period $T = 2\pi/|\nu_q|$ of the oscillating twisted states born at the Hopf point.

    Theorem 4b of the paper, at leading order; ``inf`` for $\sigma = 0$ (a pitchfork: the
    bifurcating states are equilibria). ``twistkit theory --json`` writes it as ``null`` then.

    Parameters
    ----------
    q, kappa, sigma
        As in :class:`twistkit.Params`.

    Returns
    -------
    float
        The period, or ``inf``.

    Examples
    --------
    >>> import math
    >>> round(hopf_period(1, 0.5, math.pi / 3), 6)
    14.510395
    >>> hopf_period(1, 0.5, 0.0)
    inf
    """
    n = float(nu(q, q, kappa, sigma))
    return math.inf if n == 0 else 2 * math.pi / abs(n)
