"""Codimension-two points on the curves of :mod:`.curves`.

* ``degenerate-pitchfork``: on a pitchfork curve of the twisted state (sigma = 0), where
  the cubic coefficient of the branch's amplitude equation changes sign (the boundary
  between super- and subcritical bifurcation).  The coefficient is computed by the
  centre-manifold reduction of the discretised field in the reflection-odd subspace (the
  symmetry's fixed subspace, where the kernel is the single mode ``s = sin(2 pi l x)``):
  with ``J = dF(0)``, ``B``, ``C`` the second and third derivatives of ``F`` at the twisted
  state,

  .. math::

      J h_2 = -\\tfrac12 B(s, s), \\qquad
      g_3 = \\frac{\\langle s, B(s, h_2) + \\tfrac16 C(s, s, s)\\rangle}{\\langle s, s\\rangle},

  so that ``a' = (b1_l - b1) a + g_3 a^3`` (``g_3 < 0``: supercritical).  ``B`` and ``C``
  are central differences of the analytic Jacobian along ``s``; ``J`` is regularised on
  its kernel ``{sin, cos}`` of the mode pair.  The zero of ``g_3`` along the curve is found
  by Brent's method (:func:`cubic_coefficient`, :func:`degenerate_points`).
* ``bautin``: on a Hopf curve of the twisted state (sigma != 0), where the real part of the
  first Lyapunov coefficient's numerator ``c_1`` changes sign (the boundary between super-
  and subcritical Hopf bifurcation).  With the critical mode ``q_l = exp(2 pi i l x)``
  (``J q_l = i omega q_l``: the linearisation is circulant, so ``q_l`` is exact and the
  adjoint vector is ``p = q_l / N``),

  .. math::

      c_1 = \\tfrac12 \\bar p^T C(q, q, \\bar q) - \\bar p^T B(q, J^{-1} B(q, \\bar q))
            + \\tfrac12 \\bar p^T B(\\bar q, (2 i \\omega - J)^{-1} B(q, q))

  (Kuznetsov, *Elements of Applied Bifurcation Theory*, eq. (3.20)), so that the complex
  amplitude obeys ``z' = (mu + i omega) z + c_1 |z|^2 z`` (``Re c_1 < 0``: supercritical,
  the first Lyapunov coefficient is ``Re c_1 / omega``).  At sigma = 0 it is the
  pitchfork's: ``g_3 = Re c_1 / 4`` (``v = a sin = 2 Re(z q)`` with ``z = -i a / 2``).  ``B``
  and ``C`` are central differences of the analytic Jacobian (Richardson-extrapolated over
  two steps), complex arguments by polarisation (:func:`hopf_coefficient`,
  :func:`bautin_points`).
* the Hopf frequency ``omega = Im lambda_l`` along a Hopf curve: where it vanishes the
  critical pair becomes a double zero (a Bogdanov-Takens point if it is a Jordan block);
  located by Brent's method and checked for a Jordan block (:func:`frequency_zeros`).
* on a fold curve of the bifurcating branch: ``cusp`` points, where the fold's quadratic
  coefficient changes sign (:func:`fold_quadratic`, located where the curve's tangent has
  no second-parameter component, :func:`locate_cusp`), and ``bogdanov-takens`` /
  ``zero-hopf`` points, where a second real eigenvalue or a pair of the co-moving
  Jacobian reaches zero (:func:`fold_other_eigenvalue`, :func:`fold_curve_points`).
* ``mode-interaction`` (two modes critical at once), ``hopf-hopf`` and ``zero-hopf`` points
  of the twisted state's curves are found while the curves are followed (:mod:`.curves`).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla
import scipy.optimize as sopt

from twistkit.continuation.base import NewtonOptions
from twistkit.continuation.crossing import TwistedCrossing, problem_at
from twistkit.continuation.curve_results import Codim2Point, Curves
from twistkit.continuation.locate import FoldSystem
from twistkit.continuation.problem import RelativeEquilibriumProblem, rightmost_symmetric
from twistkit.models.base import Problem

__all__ = ["cubic_coefficient", "degenerate_points", "hopf_coefficient", "bautin_points",
           "frequency_zeros", "locate_cusp", "fold_quadratic", "fold_other_eigenvalue",
           "fold_curve_points", "FD_STEPS"]

#: The two steps of the Richardson-extrapolated differences of :func:`hopf_coefficient`.
FD_STEPS = (2e-3, 1e-3)
#: Rightmost eigenpairs of a symmetric Jacobian computed on a fold curve: the translation's,
#: the fold's and six more (:func:`fold_other_eigenvalue`).
SYMMETRIC_RIGHTMOST = 8


def cubic_coefficient(problem: Problem, mode: int, b1: float) -> float:
    """The cubic coefficient ``g_3`` of the mode-``mode`` pitchfork of the twisted state
    ``v = 0`` of ``problem`` at the gain ``b1`` (module docstring; meaningful where ``b1``
    is that mode's critical gain and sigma = 0).

    Examples
    --------
    Supercritical with a cubic gain b3 = 1, subcritical without it (CL, q = 1,
    kappa = 0.4):

    >>> import twistkit as tk
    >>> cl = lambda b3: tk.ContinuumProblem(tk.Params(q=1, kappa=0.4, b3=b3), modes=32)
    >>> b1c = tk.theory.spectrum.critical_b1(1, 0.4, 0.0)[0]
    >>> cubic_coefficient(cl(1.0), 1, b1c) < 0 < cubic_coefficient(cl(0.0), 1, b1c)
    True
    """
    rep = RelativeEquilibriumProblem(problem, "b1", mode)
    n = rep.n
    x = rep.x_nodes - rep.center
    s = np.sin(2 * np.pi * mode * x)
    c = np.cos(2 * np.pi * mode * x)
    zero = np.zeros(n)

    def jac(v: np.ndarray) -> np.ndarray:
        return np.array(rep.field_jacobian(v, b1))

    j0 = jac(zero)
    e2 = 1e-4
    jp, jm = jac(e2 * s), jac(-e2 * s)
    bss = (jp @ s - jm @ s) / (2 * e2)
    css = (jp @ s + jm @ s - 2 * j0 @ s) / e2**2
    proj = np.outer(s, s) / (s @ s) + np.outer(c, c) / (c @ c)
    h2 = np.linalg.solve(j0 + proj, -0.5 * bss)
    h2 -= (s @ h2) / (s @ s) * s + (c @ h2) / (c @ c) * c
    bsh = (jp @ h2 - jm @ h2) / (2 * e2)
    return float(s @ (bsh + css / 6.0) / (s @ s))


def degenerate_points(problem: Problem, res: Curves) -> list[Codim2Point]:
    """The degenerate pitchforks on the pitchfork curves of ``res`` (module docstring):
    where ``g_3`` changes sign between two points of a curve, located by Brent's method on
    ``g_3`` along the curve (its first parameter the exact critical gain there)."""
    out: list[Codim2Point] = []
    for idx, cv in enumerate(res.curves):
        if cv.kind != "pitchfork" or cv.mode is None or cv.param2 == "delay":
            continue
        eq = TwistedCrossing(problem, cv.param2, cv.mode)

        def g3(p2: float, cv=cv, eq=eq) -> float:
            prob = problem_at(problem, cv.param2, p2)
            return cubic_coefficient(prob, int(cv.mode or 1), eq.critical(p2))

        vals2 = np.asarray(cv.values2, float)
        # a handful of samples along the curve, then Brent on a sign change
        grid = np.linspace(vals2[0], vals2[-1], min(len(vals2), 9)) if vals2.size > 1 \
            else vals2
        g = [g3(float(p)) for p in grid]
        for a, b, ga, gb in zip(grid[:-1], grid[1:], g[:-1], g[1:], strict=True):
            if ga * gb < 0:
                root = float(sopt.brentq(g3, float(a), float(b), xtol=1e-12))
                out.append(Codim2Point("degenerate-pitchfork", idx, eq.critical(root), root,
                                       [int(cv.mode)]))
    return out


def _forms(rep: RelativeEquilibriumProblem, b1: float, h: float):
    """``B(u, w)`` and ``C(u, u, w)`` of the field at ``v = 0`` by central differences of the
    Jacobian with step ``h`` (real arguments)."""
    j0 = np.array(rep.field_jacobian(np.zeros(rep.n), b1))
    memo: dict[tuple[bytes, float], np.ndarray] = {}

    def jac(u: np.ndarray, s: float) -> np.ndarray:
        key = (u.tobytes(), s)
        if key not in memo:
            memo[key] = np.array(rep.field_jacobian(s * h * u, b1))
        return memo[key]

    def bil(u: np.ndarray, w: np.ndarray) -> np.ndarray:
        return (jac(u, 1.0) @ w - jac(u, -1.0) @ w) / (2 * h)

    def tri(u: np.ndarray, w: np.ndarray) -> np.ndarray:
        return (jac(u, 1.0) @ w + jac(u, -1.0) @ w - 2 * j0 @ w) / h**2

    return j0, bil, tri


def _c1_at(rep: RelativeEquilibriumProblem, mode: int, b1: float, h: float) -> complex:
    n = rep.n
    ang = 2 * np.pi * mode * rep.x_nodes
    a, b = np.cos(ang), np.sin(ang)
    q = a + 1j * b
    j0, bil, tri = _forms(rep, b1, h)
    omega = float((np.conj(q) @ (j0 @ q)).imag / n)

    def bc(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        xr, xi, yr, yi = x.real, x.imag, y.real, y.imag
        if not xi.any() and not yi.any():
            return bil(xr, yr).astype(complex)
        return bil(xr, yr) - bil(xi, yi) + 1j * (bil(xr, yi) + bil(xi, yr))

    # C(q, q, conj q) = C(a,a,a) + C(b,b,a) + i (C(a,a,b) + C(b,b,b))
    cqqq = tri(a, a) + tri(b, a) + 1j * (tri(a, b) + tri(b, b))
    p = q / n
    h1 = np.linalg.solve(j0, bc(q, np.conj(q)).real)
    h2 = np.linalg.solve(2j * omega * np.eye(n) - j0, bc(q, q))
    c1 = (0.5 * np.conj(p) @ cqqq - np.conj(p) @ bc(q, h1.astype(complex))
          + 0.5 * np.conj(p) @ bc(np.conj(q), h2))
    return complex(c1)


def hopf_coefficient(problem: Problem, mode: int, b1: float) -> complex:
    """``c_1`` of the twisted state's mode-``mode`` crossing at the gain ``b1`` (module
    docstring): ``Re c_1 < 0`` supercritical, ``> 0`` subcritical; meaningful where ``b1`` is
    that mode's critical gain.  At sigma = 0 ``Re c_1 / 4`` is :func:`cubic_coefficient`.

    Examples
    --------
    The closed-form cubic coefficient of section 4, ``-Re c_1 / 4 = beta`` (CL, q = 1,
    kappa = 0.4, sigma = 0.3, b3 = 0.5):

    >>> import twistkit as tk
    >>> from twistkit.theory import normal_form as nf
    >>> prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4, sigma=0.3, b3=0.5), modes=32)
    >>> b1c = nf.coefficients(1, 0.4, 0.3, 0.5).b1q
    >>> c1 = hopf_coefficient(prob, 1, b1c)
    >>> bool(abs(-c1.real / 4 - nf.coefficients(1, 0.4, 0.3, 0.5).beta) < 1e-8)
    True
    """
    rep = RelativeEquilibriumProblem(problem, "b1", mode)
    (h2, h1) = FD_STEPS
    c_coarse, c_fine = _c1_at(rep, mode, b1, h2), _c1_at(rep, mode, b1, h1)
    r = (h2 / h1) ** 2
    return (r * c_fine - c_coarse) / (r - 1)


def _sign_changes(f, vals2: np.ndarray) -> list[float]:
    """Zeros of ``f`` along ``vals2`` (a handful of samples, then Brent on a sign change)."""
    grid = np.linspace(vals2[0], vals2[-1], min(len(vals2), 9)) if vals2.size > 1 else vals2
    g = [f(float(p)) for p in grid]
    out = []
    for a, b, ga, gb in zip(grid[:-1], grid[1:], g[:-1], g[1:], strict=True):
        if ga == 0.0:
            out.append(float(a))
        elif ga * gb < 0:
            out.append(float(sopt.brentq(f, float(a), float(b), xtol=1e-12, rtol=1e-14)))
    return out


def bautin_points(problem: Problem, res: Curves) -> list[Codim2Point]:
    """The Bautin points on the Hopf curves of ``res`` (module docstring): where ``Re c_1``
    changes sign between two points of a curve with ``omega != 0`` there, located by
    Brent's method (the first parameter the exact critical gain)."""
    out: list[Codim2Point] = []
    for idx, cv in enumerate(res.curves):
        if cv.kind != "hopf" or cv.mode is None or cv.param2 == "delay":
            continue
        eq = TwistedCrossing(problem, cv.param2, cv.mode)
        mode = int(cv.mode)

        def re_c1(p2: float, eq=eq, cv=cv, mode=mode) -> float:
            prob = problem_at(problem, cv.param2, p2)
            return hopf_coefficient(prob, mode, eq.critical(p2)).real

        for root in _sign_changes(re_c1, np.asarray(cv.values2, float)):
            if abs(eq.eigenvalue(0.0, root).imag) > 1e-9:
                out.append(Codim2Point("bautin", idx, eq.critical(root), root, [mode]))
    return out


def frequency_zeros(problem: Problem, res: Curves) -> tuple[list[Codim2Point], list[str]]:
    """Where the Hopf frequency ``omega`` of a Hopf curve of ``res`` vanishes (module
    docstring): a ``bogdanov-takens`` point if the double zero there is a Jordan block of
    the Jacobian, otherwise a note (a semisimple double zero: the modes ``+-l`` of the
    ring's circulant linearisation have independent eigenvectors, a pitchfork of the
    symmetric system, no Bogdanov-Takens point)."""
    points: list[Codim2Point] = []
    notes: list[str] = []
    for idx, cv in enumerate(res.curves):
        if cv.kind != "hopf" or cv.mode is None or cv.param2 == "delay":
            continue
        eq = TwistedCrossing(problem, cv.param2, cv.mode)
        vals2 = np.asarray(cv.values2, float)
        for root in _sign_changes(lambda p2, eq=eq: eq.eigenvalue(0.0, p2).imag, vals2):
            b1 = eq.critical(root)
            rep = RelativeEquilibriumProblem(problem_at(problem, cv.param2, root), "b1",
                                             int(cv.mode))
            j0 = np.array(rep.field_jacobian(np.zeros(rep.n), b1))
            sv = np.linalg.svd(j0, compute_uv=False)
            kernel = int(np.sum(sv <= 1e-8 * sv[0]))
            if kernel >= 2:
                notes.append(f"curve {idx}: the Hopf frequency vanishes at {cv.param2} = "
                             f"{root:.10g} ({res.param} = {b1:.10g}), where the critical "
                             f"eigenvalues of the modes +-{cv.mode} are a semisimple double "
                             f"zero ({kernel} null vectors): no Bogdanov-Takens point")
            else:
                points.append(Codim2Point("bogdanov-takens", idx, b1, root, [int(cv.mode)]))
    return points, notes


def _on_curve(system: FoldSystem, za: np.ndarray, zb: np.ndarray, row: np.ndarray, s: float,
              newton: NewtonOptions) -> tuple[np.ndarray, float] | None:
    """The fold curve's point ``z = (x, p1, p2)`` at arclength ``s`` along ``row`` from
    ``za`` (Newton from the chord to ``zb``) and the ``p2`` component of its tangent."""
    span = float(row @ (zb - za))
    z = za + (s / span) * (zb - za)
    e = np.zeros(za.size)
    e[-1] = 1.0
    for _ in range(3 * newton.maxiter):
        a, dp = system.jacobian(z[:-1], float(z[-1]))
        big = np.vstack([np.column_stack([a, dp]), row])
        r = np.append(system.residual(z[:-1], float(z[-1])), float(row @ (z - za)) - s)
        try:
            dz = np.linalg.solve(big, -r)
        except np.linalg.LinAlgError:
            return None
        z = z + dz
        if float(np.max(np.abs(r))) <= newton.tol and float(np.max(np.abs(dz))) <= 1e-13:
            break
    else:
        return None
    a, dp = system.jacobian(z[:-1], float(z[-1]))
    tau = np.linalg.solve(np.vstack([np.column_stack([a, dp]), row]), e)
    return z, float(tau[-1] / np.linalg.norm(tau))


def locate_cusp(system: FoldSystem, za: np.ndarray, zb: np.ndarray, tangent: np.ndarray,
                newton: NewtonOptions) -> np.ndarray | None:
    """The cusp between two traced points ``za``, ``zb`` (``(x, p1, p2)``) of a fold curve
    whose tangents' ``p2`` components have opposite signs: where the fold curve's tangent
    has no ``p2`` component (at a cusp the fold's quadratic coefficient vanishes and the
    curve in ``(p1, p2)`` turns back on itself), by the Illinois method on that component
    in the arclength ``s`` along ``tangent`` (the unit tangent at ``za``), each point solved
    by Newton on the fold system with the arclength condition.  ``None`` if the fold's
    quadratic coefficient (:func:`fold_quadratic`) has the same sign at both points (the
    curve turns in ``p2`` without a cusp) or a solve fails.

    Examples
    --------
    The folds of ``x^3 - p2 x + p1 = 0`` form the cusp ``27 p1^2 = 4 p2^3``, with the point
    at ``p1 = p2 = 0`` (:class:`~.locate.FoldSystem`):

    >>> from twistkit.continuation.locate import FoldSystem
    >>> class Cubic:
    ...     n, weights = 1, np.ones(2)
    ...     def __init__(self, p2): self.p2 = p2
    ...     def residual(self, x, p): return np.array([x[0] ** 3 - self.p2 * x[0] + p])
    ...     def jacobian(self, x, p, rows=None):
    ...         return np.array([[3 * x[0] ** 2 - self.p2]]), np.ones(1)
    ...     def fold_period(self, y): return None
    >>> sys = FoldSystem(Cubic, np.ones(1), np.ones(1))
    >>> point = lambda x: np.array([x, 2 * x ** 3, 3 * x ** 2])  # (x, p1, p2) on the curve
    >>> tangent = np.array([1.0, 0.06, -0.6]) / np.linalg.norm([1.0, 0.06, -0.6])  # x = -0.1
    >>> z = locate_cusp(sys, point(-0.1), point(0.15), tangent, NewtonOptions(tol=1e-14))
    >>> bool(np.max(np.abs(z)) < 1e-9)
    True
    """
    za, zb = np.asarray(za, float), np.asarray(zb, float)
    row = system.weights * np.asarray(tangent, float)
    system.refresh(za[:-2], float(za[-2]), float(za[-1]))
    if fold_quadratic(system, za) * fold_quadratic(system, zb) > 0:
        return None  # a turn of the curve in p2, not a cusp
    lo, hi = 0.0, float(row @ (zb - za))
    a = _on_curve(system, za, zb, row, lo, newton)
    b = _on_curve(system, za, zb, row, hi, newton)
    if a is None or b is None or a[1] * b[1] > 0:
        return None
    (za_, fa), (zb_, fb) = a, b
    side = 0
    for _ in range(60):
        s = (lo * fb - hi * fa) / (fb - fa)
        got = _on_curve(system, za, zb, row, s, newton)
        if got is None:
            return None
        z, f = got
        if f * fb > 0:
            hi, zb_, fb = s, z, f
            if side == -1:
                fa /= 2
            side = -1
        else:
            lo, za_, fa = s, z, f
            if side == 1:
                fb /= 2
            side = 1
        if f == 0 or abs(float(zb_[-1] - za_[-1])) <= 1e-13 and abs(hi - lo) <= 1e-9:
            break
    return za_ if abs(fa) < abs(fb) else zb_


def fold_quadratic(system: FoldSystem, z: np.ndarray) -> float:
    """The fold's quadratic coefficient ``a = w^T G_xx(v, v)`` at the point ``z = (x, p1,
    p2)`` of a fold curve, with the null vectors ``v``, ``w`` of the system's bordered
    matrix at its current borders (their orientation follows the borders, so the signs
    at nearby points compare; unit ``v``): it vanishes at a cusp.

    Examples
    --------
    ``x^3 - p2 x + p1``: ``a = 6 x`` changes sign at the cusp ``x = 0``
    (:func:`locate_cusp`'s example):

    >>> from twistkit.continuation.locate import FoldSystem
    >>> class Cubic:
    ...     n, weights = 1, np.ones(2)
    ...     def __init__(self, p2): self.p2 = p2
    ...     def residual(self, x, p): return np.array([x[0] ** 3 - self.p2 * x[0] + p])
    ...     def jacobian(self, x, p, rows=None):
    ...         return np.array([[3 * x[0] ** 2 - self.p2]]), np.ones(1)
    ...     def fold_period(self, y): return None
    >>> sys = FoldSystem(Cubic, np.ones(1), np.ones(1))
    >>> [round(fold_quadratic(sys, np.array([x, 2 * x**3, 3 * x**2])), 6) for x in (-0.1, 0.2)]
    [-0.6, 1.2]
    """
    from twistkit.continuation.locate import FD_STEP, fold_test

    m = system.m
    x, p1, p2 = np.asarray(z[:m], float), float(z[m]), float(z[m + 1])
    eq = system.at(p2)
    gx = np.asarray(eq.jacobian(x, p1)[0])
    _, v, w = fold_test(gx, system.b, system.c)
    scale = float(np.linalg.norm(v))
    v, w = v / scale, w / max(float(np.linalg.norm(w)), 1e-300)
    h = FD_STEP * max(1.0, float(np.max(np.abs(x))))
    jp = np.asarray(eq.jacobian(x + h * v, p1)[0])
    jm = np.asarray(eq.jacobian(x - h * v, p1)[0])
    return float(w @ ((jp - jm) @ v) / (2 * h))


def _symmetric(a: np.ndarray) -> bool:
    """Whether ``a = a^T`` to ``1e-12`` of its largest entry, tested on a probe vector:
    ``|(a - a^T) u| <= 1e-12 max|a| sum|u|`` (rounding adds ``~1e-16`` of that; an
    asymmetry that a generic ``u`` does not see has measure zero).

    Examples
    --------
    >>> a = np.arange(9.0).reshape(3, 3)
    >>> _symmetric(a + a.T), _symmetric(a)
    (True, False)
    """
    u = np.sin(np.arange(1.0, a.shape[0] + 1.0))
    d = a @ u - u @ a
    return float(np.max(np.abs(d))) <= 1e-12 * max(float(np.max(np.abs(a))), 1e-300) * float(
        np.sum(np.abs(u)))


def fold_other_eigenvalue(system: FoldSystem, z: np.ndarray) -> complex:
    """The rightmost eigenvalue of the co-moving Jacobian ``dF/dv + c D`` at the point
    ``z = (v, c, b1, p2)`` of a fold curve, the translation's (its eigenvector along
    ``D v``; on a grid or ring it is pinned away from zero) and the fold's (the nearest
    zero of the others) left out: the test function of Bogdanov-Takens and zero-Hopf
    points on a fold curve, where a second real eigenvalue or a pair reaches zero.

    Examples
    --------
    >>> class Diag:
    ...     n, weights = 3, np.ones(5)
    ...     def __init__(self, p2): self.p2 = p2
    ...     def jacobian(self, x, p, rows=None):
    ...         return np.diag([0.0, 1e-9, self.p2 - 1.0, 0.0]), np.zeros(4)
    >>> sys = FoldSystem(Diag, np.ones(4), np.ones(4))
    >>> fold_other_eigenvalue(sys, np.zeros(6)).real  # v = 0: the two nearest zero go
    -1.0
    """
    from twistkit.continuation.jacobian import spectral_derivative

    m = system.m
    eq = system.at(float(z[m + 1]))
    x = np.asarray(z[:m], float)
    gx = np.asarray(eq.jacobian(x, float(z[m]))[0])
    jv = gx[:-1, :-1]
    size = jv.shape[0]
    symmetric = size > SYMMETRIC_RIGHTMOST and _symmetric(jv)
    refl = system.reflection(x[:-1]) if symmetric and system.reflection is not None else None
    if refl is not None:
        # a symmetric Jacobian commuting with the ring's reflection (the state is odd under
        # it): the rightmost eigenvalues of its even and odd parts, two problems of half
        # the size; the vectors are the even part's (where the translation D v lies), and
        # belong to the first eigenvalues
        lam, vec = rightmost_symmetric(jv, period=size, reflection=refl)
    elif symmetric:
        # a symmetric Jacobian (sigma = 0 on a ring): its few rightmost eigenpairs suffice
        lam, vec = sla.eigh(jv, subset_by_index=[size - SYMMETRIC_RIGHTMOST, size - 1],
                            check_finite=False)
    else:
        lam, vec = np.linalg.eig(jv)
    keep = np.ones(lam.size, bool)
    dv = spectral_derivative(x[:-1])
    if float(np.linalg.norm(dv)) > 0 and vec.shape[1]:  # the translation: along D v
        align = np.abs(vec.conj().T @ dv) / np.linalg.norm(vec, axis=0)
        keep[int(np.argmax(align))] = False
    else:
        keep[int(np.argmin(np.abs(lam)))] = False
    idx = np.flatnonzero(keep)
    keep[idx[int(np.argmin(np.abs(lam[idx])))]] = False  # the fold's
    rest = lam[keep]
    return complex(rest[int(np.argmax(rest.real))]) if rest.size else complex(-np.inf)


def fold_curve_points(system: FoldSystem, pts: list[np.ndarray], index: int,
                      locate) -> list[Codim2Point]:
    """Bogdanov-Takens and zero-Hopf points between the points ``pts`` (each ``(v, c, b1,
    p2)``) of fold curve ``index``: where the real part of :func:`fold_other_eigenvalue`
    changes sign, located by Brent's method in ``p2`` on the folds ``locate(guess, p2)``
    (``None`` if Newton fails) and classified by that eigenvalue's imaginary part there.

    Examples
    --------
    See :func:`fold_other_eigenvalue`; the points of a fold curve are found by
    :func:`~twistkit.continuation.curves.curve_continuation`.
    """
    out: list[Codim2Point] = []
    vals = [fold_other_eigenvalue(system, z) for z in pts]
    for i in range(len(pts) - 1):
        fa, fb = vals[i].real, vals[i + 1].real
        za, zb = pts[i], pts[i + 1]
        pa, pb = float(za[-1]), float(zb[-1])
        if not (np.isfinite(fa) and np.isfinite(fb)) or fa * fb >= 0 or pa == pb:
            continue

        def at(p2: float, za=za, zb=zb, pa=pa, pb=pb) -> np.ndarray | None:
            t = (p2 - pa) / (pb - pa)
            y = locate((1 - t) * za[:-1] + t * zb[:-1], p2)
            return None if y is None else np.append(y, p2)

        def f(p2: float, at=at) -> float:
            z = at(p2)
            return math.nan if z is None else fold_other_eigenvalue(system, z).real

        try:
            root = float(sopt.brentq(f, min(pa, pb), max(pa, pb), xtol=1e-12))
        except ValueError:  # a fold Newton did not reach inside the bracket
            continue
        z = at(root)
        if z is None:
            continue
        lam = fold_other_eigenvalue(system, z)
        kind = "zero-hopf" if abs(lam.imag) > 1e-8 else "bogdanov-takens"
        out.append(Codim2Point(kind, index, float(z[-2]), root, None))
    return out
