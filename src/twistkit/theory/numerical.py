"""Normal-form coefficients computed numerically from a Fourier-Galerkin truncation of the CL.

This is an independent route to them: nothing here uses the closed forms of section 4
(``a_1``, ``a_2``, ``beta_1``, ...).  It starts from the CL vector field itself,
eq. (5) in the frame rotating with ``Omega``::

    F(v) = omega - Omega + Im( exp(-i (theta + v - sigma)) K * exp(i (theta + v)) )
           - b1 v - b3 v^3,            theta = 2 pi q x,

where ``K *`` is the box-kernel convolution
(:func:`twistkit.models.continuum.box_kernel_multipliers`, the same multipliers
:class:`~twistkit.models.continuum.ContinuumProblem` uses).  Writing ``Im w`` as
``(w - conj w)/(2i)`` makes ``F`` analytic in ``v``; its homogeneous Taylor parts

    P_n(v) = sum_{a + b = n} (-i s)^a (i s)^b / (a! b!) v^a exp(-i s theta) K * (exp(i s theta) v^b)

(summed over ``s = +-1`` with the prefactors ``exp(+-i sigma)/(2i)``) are polynomials in ``v``
and can be evaluated *exactly* (to rounding) on a grid fine enough that no product aliases.
The symmetric multilinear forms follow by polarisation,
``B(x, y) = (P_2(x+y) - P_2(x-y))/2`` and
``C(x, y, z) = (1/8) sum_{eps in {+-1}^3} eps_1 eps_2 eps_3 P_3(eps_1 x + eps_2 y + eps_3 z)``,
and every result is projected on the Galerkin space of Fourier modes ``|k| <= K``.

The linear part is diagonal in ``exp(2 pi i k x)`` (translation symmetry); its eigenvalues are
read off numerically, ``b_{1q}`` is the gain at which mode ``q`` has zero real part, and the
cubic coefficient is Kuznetsov's (Elements of Applied Bifurcation Theory, sec. 3.5/5.4)::

    h20 = (2 i w0 - A)^{-1} B(q, q),   h11 = -A^{-1} B(q, conj q),
    c_1 = (1/2) < p, C(q, q, conj q) + B(conj q, h20) + 2 B(q, h11) >,

with ``q = p = exp(2 pi i q x)`` and ``<p, f>`` the ``exp(2 pi i q x)`` Fourier coefficient.
By the translation symmetry the reduced equation is ``z' = lambda z + c_1 z |z|^2 + ...``
exactly (no ``z^2``, ``z conj z``, ``conj z^2`` terms), so the same formula holds for
``sigma = 0`` (double zero eigenvalue, O(2) pitchfork) and ``sigma != 0`` (Hopf,
``w0 = Im lambda_q``).  Since ``v = z exp(i theta) + c.c. + ...`` and the paper writes
``v = xi_q cos theta + eta_q sin theta``, ``z = (xi_q - i eta_q)/2``, ``r = 2 |z|`` and
``r' = -mu r - beta r^3`` with

    beta = -Re(c_1) / 4.

The mode-0 part of ``h11`` multiplies ``B(q, 1) = 0`` (the coupling sees only differences), so
``b_{1q} = 0`` (``kappa = kappa_q``) is harmless; it is dropped when ``|lambda_0| < 1e-13``.

Only modes ``0, +-q, +-2q`` enter ``c_1``, so any truncation ``K >= 2q`` gives the same value;
tests vary ``K`` and the grid to show it.  :func:`field_coefficients` extracts, in the same
way, the individual coefficients of eq. (16) (``beta_1, beta_2, delta_1, delta_2,
rho_1, rho_2``) so that a disagreement can be traced to a single printed formula.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from itertools import product

import numpy as np

from twistkit.errors import ParameterError
from twistkit.models.continuum import box_kernel_multipliers
from twistkit.theory.spectrum import check_kappa, check_q

#: Largest twist of :func:`numerical_normal_form` (its cost grows faster than ``q^2``).
MAX_GALERKIN_Q = 200

__all__ = [
    "check_galerkin_q",
    "GalerkinCL",
    "NumericalNormalForm",
    "numerical_normal_form",
    "numerical_beta",
    "field_coefficients",
    "cl_simulation_beta",
]


class GalerkinCL:
    """Taylor expansion of the CL field about the q-twisted state on a Fourier grid.

    Parameters
    ----------
    q, kappa, sigma, b1, b3
        Model parameters (``Omega`` is removed by working in the rotating frame).
    truncation : int, optional
        Galerkin truncation ``K``: results are projected on modes ``|k| <= K``
        (default ``3 q``).
    grid : int, optional
        Collocation points ``M``; must exceed ``2 (3 K + 2 q)`` so the cubic terms do not
        alias (default: the smallest power of two that does).
    kernel : CouplingKernel, optional
        A translation-invariant kernel (:mod:`twistkit.graphs.coupling_kernels`) whose multipliers
        replace the box's (``kappa`` is then not used).
    """

    def __init__(
        self,
        q: int,
        kappa: float,
        sigma: float,
        b1: float = 0.0,
        b3: float = 0.0,
        *,
        truncation: int | None = None,
        grid: int | None = None,
        kernel=None,
    ):
        import scipy.fft as sfft  # loaded with the first transform

        self.q = check_q(q)
        self.kappa = check_kappa(kappa)
        self.sigma = float(sigma)
        self.b1 = float(b1)
        self.b3 = float(b3)
        self.K = int(truncation) if truncation is not None else 3 * self.q
        if self.K < 2 * self.q:
            raise ValueError("truncation must be >= 2 q (modes 0, q, 2q enter the cubic term)")
        need = 2 * (3 * self.K + 2 * self.q) + 1
        self.M = int(grid) if grid is not None else int(2 ** math.ceil(math.log2(need)))
        if self.M < need:
            raise ValueError(f"grid must be >= {need} to avoid aliasing")
        self.x = np.arange(self.M) / self.M
        self.theta = 2 * np.pi * self.q * self.x
        if kernel is None:
            self.kernel = box_kernel_multipliers(self.M, self.kappa)
        else:
            self.kernel = np.asarray(kernel.multipliers(self.M), dtype=float)
        self.freq = np.rint(sfft.fftfreq(self.M, d=1.0 / self.M)).astype(int)

    # ------------------------------------------------------------------ helpers
    def mode(self, k: int) -> np.ndarray:
        """``exp(2 pi i k x)`` on the grid."""
        return np.exp(2j * np.pi * k * self.x)

    def coeff(self, f: np.ndarray, k: int) -> complex:
        """Fourier coefficient ``int_0^1 f exp(-2 pi i k x) dx`` (exact for band-limited f)."""
        return complex(np.mean(f * np.exp(-2j * np.pi * k * self.x)))

    def project(self, f: np.ndarray) -> np.ndarray:
        """Galerkin projection on modes ``|k| <= K``."""
        import scipy.fft as sfft  # loaded with the first transform

        spec = sfft.fft(f)
        spec[np.abs(self.freq) > self.K] = 0.0
        return sfft.ifft(spec)

    def _conv(self, z: np.ndarray) -> np.ndarray:
        import scipy.fft as sfft  # loaded with the first transform

        return sfft.ifft(sfft.fft(z) * self.kernel)

    # ------------------------------------------------------------------ Taylor parts
    def homogeneous(self, v: np.ndarray, order: int) -> np.ndarray:
        """``P_order(v)``: the part of ``F`` homogeneous of degree ``order`` in ``v``.

        ``v`` may be complex (``F`` is continued analytically).  Not projected.
        """
        v = np.asarray(v, dtype=complex)
        out = np.zeros(self.M, dtype=complex)
        for s, pref in ((1, np.exp(1j * self.sigma) / 2j), (-1, -np.exp(-1j * self.sigma) / 2j)):
            e = np.exp(1j * s * self.theta)
            for a in range(order + 1):
                b = order - a
                c = (-1j * s) ** a * (1j * s) ** b / (math.factorial(a) * math.factorial(b))
                out += pref * c * v**a * np.conj(e) * self._conv(e * v**b)
        if order == 1:
            out -= self.b1 * v
        elif order == 3:
            out -= self.b3 * v**3
        return out

    def field(self, v: np.ndarray) -> np.ndarray:
        """The full field ``F(v)`` (real ``v``), for checking the expansion."""
        v = np.asarray(v, dtype=float)
        z = np.exp(1j * (self.theta + v))
        drift = -math.sin(self.sigma) * float(self.kernel[self.q % self.M])
        coupling = np.imag(np.conj(z) * self._conv(z) * np.exp(1j * self.sigma))
        return coupling + drift - self.b1 * v - self.b3 * v**3

    def linear(self, v: np.ndarray) -> np.ndarray:
        """``A v`` projected."""
        return self.project(self.homogeneous(v, 1))

    def B(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:  # noqa: N802
        """Symmetric bilinear form, projected."""
        x, y = np.asarray(x, complex), np.asarray(y, complex)
        return self.project((self.homogeneous(x + y, 2) - self.homogeneous(x - y, 2)) / 2)

    def C(self, x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:  # noqa: N802
        """Symmetric trilinear form, projected."""
        acc = np.zeros(self.M, dtype=complex)
        for e1, e2, e3 in product((1, -1), repeat=3):
            acc += e1 * e2 * e3 * self.homogeneous(e1 * x + e2 * y + e3 * z, 3)
        return self.project(acc / 8)

    def eigenvalue(self, k: int) -> complex:
        """Eigenvalue of the linear part on ``exp(2 pi i k x)`` (computed, not quoted)."""
        return self.coeff(self.linear(self.mode(k)), k)

    def apply_resolvent(self, shift: complex, f: np.ndarray, *, tol: float = 1e-13):
        """``(shift - A)^{-1} f`` using the diagonal (Fourier) structure of ``A``.

        Components with ``|shift - lambda_k| < tol`` are required to vanish and are dropped.
        """
        import scipy.fft as sfft  # loaded with the first transform

        spec = sfft.fft(np.asarray(f, complex)) / self.M
        out = np.zeros_like(spec)
        for idx, k in enumerate(self.freq):
            if abs(k) > self.K or spec[idx] == 0:
                continue
            d = shift - self.eigenvalue(int(k))
            if abs(d) < tol:
                if abs(spec[idx]) > 1e-10:
                    raise ZeroDivisionError(f"resonant mode {k} in the normal form")
                continue
            out[idx] = spec[idx] / d
        return sfft.ifft(out * self.M)


@dataclass(frozen=True)
class NumericalNormalForm:
    """Result of :func:`numerical_normal_form`.

    ``b1q``/``omega0``: computed critical gain and imaginary part of ``lambda_q`` there;
    ``c1``: Kuznetsov's cubic coefficient in ``z``; ``beta = -Re(c1)/4``; ``beta1sigma`` is
    ``beta - 3 b3 / 4`` (the b3-free part, comparable with ``bar beta_{1 sigma}``);
    ``lyapunov`` is the first Lyapunov coefficient ``Re(c1)/omega0`` (nan at ``omega0 = 0``);
    ``truncation``/``grid`` the Galerkin size used; ``cm_c1``/``cm_c2`` the centre-manifold
    coefficients of Proposition prop:4a, ``Re``/``Im`` of the ``exp(4 pi i q x)`` coefficient of
    ``h20`` over 4 (since ``v_2q = h20_2q z^2 / 2`` and ``z = (xi_q - i eta_q)/2``).
    """

    q: int
    kappa: float
    sigma: float
    b3: float
    b1q: float
    omega0: float
    c1: complex
    beta: float
    beta1sigma: float
    lyapunov: float
    truncation: int
    grid: int
    cm_c1: float
    cm_c2: float

    def to_dict(self) -> dict:
        d = asdict(self)
        d["c1"] = [self.c1.real, self.c1.imag]
        return d


def check_galerkin_q(q) -> int:
    """``q`` (:func:`~twistkit.theory.spectrum.check_q`) if the Galerkin check of the
    normal form can afford it (``q <= MAX_GALERKIN_Q``), else one
    :class:`~twistkit.errors.ParameterError`; callers that run the check (``analyse``,
    ``analyse_kernel``) call it first, before any work of size ``q``.

    Examples
    --------
    >>> check_galerkin_q(2)
    2
    """
    q = check_q(q)
    if q > MAX_GALERKIN_Q:
        raise ParameterError("q", q, f"q <= {MAX_GALERKIN_Q} for the Galerkin check of the "
                             "normal form (its cost grows faster than q^2)", "too large")
    return q


def numerical_normal_form(
    q: int,
    kappa: float,
    sigma: float,
    b3: float = 0.0,
    *,
    modes: int | None = None,
    grid: int | None = None,
    kernel=None,
) -> NumericalNormalForm:
    """Cubic normal-form coefficient of the bifurcation at ``b1 = b_{1q}``, numerically.

    Parameters
    ----------
    q, kappa, sigma, b3
        Model parameters.
    modes : int, optional
        Galerkin truncation ``K`` (Fourier modes ``|k| <= K``, default ``3 q``).
    grid : int, optional
        Collocation points (default: smallest alias-free power of two).
    kernel : CouplingKernel, optional
        Coupling kernel instead of the box (:class:`GalerkinCL`).

    Raises
    ------
    ParameterError
        For ``q > MAX_GALERKIN_Q``: the truncation grows with ``q`` and the cost faster than
        ``q^2``, so a huge ``q`` is refused instead of running for minutes.
    """
    check_galerkin_q(q)
    base = GalerkinCL(q, kappa, sigma, 0.0, b3, truncation=modes, grid=grid, kernel=kernel)
    lam_q0 = base.eigenvalue(base.q)
    b1q = float(lam_q0.real)
    g = GalerkinCL(q, kappa, sigma, b1q, b3, truncation=base.K, grid=base.M, kernel=kernel)
    w0 = float(g.eigenvalue(g.q).imag)
    qv = g.mode(g.q)
    qb = np.conj(qv)
    h20 = g.apply_resolvent(2j * w0, g.B(qv, qv))
    h11 = -g.apply_resolvent(0.0, g.B(qv, qb))
    total = g.C(qv, qv, qb) + g.B(qb, h20) + 2 * g.B(qv, h11)
    c1 = 0.5 * g.coeff(total, g.q)
    beta = -c1.real / 4
    lyap = c1.real / w0 if abs(w0) > 1e-14 else float("nan")
    h20_2q = g.coeff(h20, 2 * g.q)
    return NumericalNormalForm(
        q=g.q,
        kappa=g.kappa,
        sigma=g.sigma,
        b3=g.b3,
        b1q=b1q,
        omega0=w0,
        c1=complex(c1),
        beta=float(beta),
        beta1sigma=float(beta - 0.75 * g.b3),
        lyapunov=float(lyap),
        truncation=g.K,
        grid=g.M,
        cm_c1=float(h20_2q.real / 4),
        cm_c2=float(h20_2q.imag / 4),
    )


def numerical_beta(
    q: int, kappa: float, sigma: float, b3: float = 0.0, modes: int | None = None
) -> float:
    """``beta`` of ``r' = -mu r - beta r^3`` from the Galerkin CL (see module docstring).

    Directly comparable with ``beta_0`` (eq. (19)) for ``sigma = 0`` and
    ``beta_sigma`` (eq. (22)) otherwise.
    """
    return numerical_normal_form(q, kappa, sigma, b3, modes=modes).beta


def field_coefficients(q: int, kappa: float, *, modes: int | None = None) -> dict[str, float]:
    """The coefficients of eq. (16), read off the Galerkin field numerically.

    In the paper's real coordinates ``v = sum_j xi_j cos(2 pi j x) + eta_j sin(2 pi j x)``,
    ``xi_j' = 2 int F cos``, ``eta_j' = 2 int F sin``.  The coupling is
    ``cos(sigma) X(v) + sin(sigma) Y(v)`` (eq. (30)), so ``X`` is the field at
    ``sigma = 0`` and ``Y`` at ``sigma = pi/2`` (with ``b1 = b3 = 0``).  Then, by eq. (16):

    - ``beta_1 = -[xi_q^3 in X_q^xi]``,     ``beta_2 = -[eta_q^3 in Y_q^xi]``,
    - ``delta_1 = [xi_q eta_2q in X_q^xi]``, ``delta_2 = [xi_q xi_2q in Y_q^xi]``,
    - ``rho_1 = -[xi_q eta_q in X_2q^xi]/2``, ``rho_2 = [xi_q^2 in Y_2q^xi]``,

    plus consistency entries (the same coefficients read from other monomials of
    eq. (16), which must agree if the printed structure is right), returned with the
    suffix ``_alt``.
    """
    out: dict[str, float] = {}
    fields = {
        "X": GalerkinCL(q, kappa, 0.0, truncation=modes),
        "Y": GalerkinCL(q, kappa, math.pi / 2, truncation=modes),
    }
    gx = fields["X"]
    qq = gx.q
    cq, sq = np.cos(gx.theta), np.sin(gx.theta)
    c2q, s2q = np.cos(2 * gx.theta), np.sin(2 * gx.theta)

    def proj(g: GalerkinCL, f: np.ndarray, j: int, kind: str) -> float:
        c = g.coeff(f, j * qq)
        return float(2 * c.real) if kind == "xi" else float(-2 * c.imag)

    def cubic(g, u):  # coefficient of s^3 in F(s u): P3(u)
        return g.homogeneous(u, 3)

    def bil(g, u, w):  # coefficient of s t in F(s u + t w): B(u, w)
        return g.B(u, w)

    def quad(g, u):  # coefficient of s^2 in F(s u): P2(u)
        return g.homogeneous(u, 2)

    X, Y = fields["X"], fields["Y"]
    out["beta1"] = -proj(X, cubic(X, cq), 1, "xi")
    out["beta2"] = -proj(Y, cubic(Y, sq), 1, "xi")
    out["delta1"] = proj(X, bil(X, cq, s2q), 1, "xi")
    out["delta2"] = proj(Y, bil(Y, cq, c2q), 1, "xi")
    out["rho1"] = -proj(X, bil(X, cq, sq), 2, "xi") / 2
    out["rho2"] = proj(Y, quad(Y, cq), 2, "xi")
    # consistency: the same coefficients from other monomials of eq. (16)
    out["beta1_alt"] = -proj(X, cubic(X, sq), 1, "eta")  # eta_q^3 in eta_q'
    out["beta2_alt"] = proj(Y, cubic(Y, cq), 1, "eta")  # +beta2 xi_q^3 in eta_q'
    out["delta1_alt"] = -proj(X, bil(X, cq, c2q), 1, "eta")  # -delta1 xi_q xi_2q in eta_q'
    out["delta2_alt"] = proj(Y, bil(Y, cq, s2q), 1, "eta")  # delta2 xi_q eta_2q in eta_q'
    out["rho1_alt"] = proj(X, quad(X, cq), 2, "eta")  # rho1 xi_q^2 in eta_2q'
    out["rho2_alt"] = proj(Y, bil(Y, cq, sq), 2, "eta") / 2  # 2 rho2 xi_q eta_q in eta_2q'
    return out


def cl_simulation_beta(
    q: int,
    kappa: float,
    sigma: float,
    b3: float,
    mus: tuple[float, float] = (-0.004, -0.002),
    *,
    modes: int = 64,
    t_end: float = 4000.0,
    r0: float | None = None,
) -> dict:
    """``beta`` from CL simulations: ``-mu / r^2`` at two ``mu = b1 - b_{1q} < 0``, extrapolated.

    A third, simulation-based route (it uses only the CL simulator of
    :mod:`twistkit.models.continuum` and the leading-term fit).  Each run starts from
    ``v = r0 cos(2 pi q x)`` and is integrated to ``t_end``; the asymptotic amplitude does not
    depend on ``r0`` (it only shortens the transient, of time scale ``1/(2|mu|)``).
    ``-mu/r^2 = beta + O(mu)``, so the two values are extrapolated linearly to ``mu = 0``.

    Returns
    -------
    dict
        ``beta`` (extrapolated), ``beta_at_mu`` (list), ``mus``, ``r`` (list), ``drift``
        (largest change of ``r`` over the last 10% of each run: a convergence indicator),
        ``b1q``.
    """
    from twistkit.estimators import leading_term
    from twistkit.models.continuum import ContinuumProblem
    from twistkit.params import Params, RunSettings
    from twistkit.solve.integrate import integrate

    b1q_num = float(GalerkinCL(q, kappa, sigma).eigenvalue(int(q)).real)
    if r0 is None:
        r0 = 0.1
    x = np.arange(modes) / modes
    betas, rs, drifts = [], [], []
    for m in mus:
        if not m < 0:
            raise ValueError("mus must be negative (b1 below b1q)")
        p = Params(n=modes, q=q, kappa=kappa, sigma=sigma, b1=b1q_num + m, b3=b3)
        settings = RunSettings(t_end=t_end, save_every=t_end / 200, rtol=1e-9, atol=1e-11)
        prob = ContinuumProblem(p, modes)
        sol = integrate(prob, r0 * np.cos(2 * np.pi * q * x), settings.t_eval(), settings)
        r = leading_term(prob.to_phase(sol.t, sol.y), q, offset=prob.node_offset).r
        rs.append(float(r[-1]))
        drifts.append(float(np.max(np.abs(r[-20:] - r[-1]))))
        betas.append(float(-m / r[-1] ** 2))
    (m1, m2), (g1, g2) = mus, betas
    beta = g2 + (g2 - g1) * (0 - m2) / (m2 - m1)
    return {"beta": float(beta), "beta_at_mu": betas, "mus": list(mus), "r": rs,
            "drift": drifts, "b1q": b1q_num}
