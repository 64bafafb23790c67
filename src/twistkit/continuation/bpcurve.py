"""Curves of symmetry-breaking branch points of a bifurcating branch in a second parameter.

A branch point of the mode-``l`` branch ``G(x, b1; p2) = 0`` (:class:`~.problem.
RelativeEquilibriumProblem`, ``x = (v, c)``) found by the one-parameter run is where a real
eigenvalue of the co-moving Jacobian crosses zero with an eigenvector that breaks the
branch's symmetry: the state is invariant under the shift ``S`` by ``m = N / l`` nodes, the
critical vector is antiperiodic under it (``S e = -e``, the Bloch block ``l / 2``).  On the
whole state space such a point is a singular solution of the fold equations (the direction
of the critical vector is a second kernel), but the equations commute with ``S``: with the
orthonormal bases ``Q_s`` of the fixed subspace of ``S`` (periodic ``v`` and the speed
``c``) and ``Q_a`` of the antiperiodic ``v``, the branch is ``R(z, b1; p2) = Q_s^T G(Q_s z,
b1; p2) = 0`` and the branch point the simple zero of the test function ``g`` of the
bordered antiperiodic block,

.. math::

    \\begin{pmatrix} Q_a^T G_x Q_a & b \\\\ c^T & 0 \\end{pmatrix}
    \\begin{pmatrix} v \\\\ g \\end{pmatrix} = \\begin{pmatrix} 0 \\\\ 1 \\end{pmatrix}

(Werner and Spence's symmetry-breaking extended system in its minimally augmented form,
Govaerts 2000).  ``(R, g) = 0`` in ``(z, b1)`` is regular at the branch point and is
followed in ``p2`` by pseudo-arclength (:class:`BranchPointSystem`); its derivatives are
those of :class:`~.locate.FoldSystem` with ``v``, ``w`` mapped by ``Q_a`` and the rows by
``Q_s``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from twistkit.continuation.base import BranchEquations, NewtonOptions, StartPoint
from twistkit.continuation.crossing import ModelFamily, problem_at, step_span
from twistkit.continuation.curve_results import Curve, CurvePoint, Curves
from twistkit.continuation.locate import FD_STEP, LOCATE_MAXITER, fold_test
from twistkit.continuation.newton import solve_at
from twistkit.continuation.options import ContinuationOptions
from twistkit.continuation.palc import PseudoArclength
from twistkit.errors import ParameterError
from twistkit.models.base import Problem

__all__ = ["BranchPointSystem", "shift_bases", "locate_branch_point", "SYMMETRY_TOL",
           "branch_point_curve", "check_symmetry", "start_borders"]

#: Largest relative size of the part of the critical vector that is not antiperiodic (and
#: of the state's part that is not periodic) for the symmetry to be used.
SYMMETRY_TOL = 1e-6


def _unit(a: np.ndarray) -> np.ndarray:
    return a / max(float(np.linalg.norm(a)), 1e-300)


def shift_bases(n: int, mode: int) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal bases ``Q_s`` (``(n + 1) x (n / l + 1)``: periodic ``v`` over ``m = n / l``
    nodes and the speed) and ``Q_a`` (``(n + 1) x m``: ``v_{k + s m} = (-1)^s v_k``, speed 0)
    of the state ``x = (v, c)`` of a mode-``l`` branch (``l`` even, dividing ``n``).

    Examples
    --------
    >>> qs, qa = shift_bases(4, 2)
    >>> qs.shape, qa.shape, bool(np.allclose(qs.T @ qa, 0))
    ((5, 3), (5, 2), True)
    """
    m = n // mode
    qs = np.zeros((n + 1, m + 1))
    qa = np.zeros((n + 1, m))
    r = 1.0 / np.sqrt(mode)
    for s in range(mode):
        idx = np.arange(m) + s * m
        qs[idx, np.arange(m)] = r
        qa[idx, np.arange(m)] = r * (-1.0) ** s
    qs[n, m] = 1.0
    return qs, qa


class BranchPointSystem:
    """``(R(z, b1; p2), g(z, b1; p2)) = 0`` in ``y = (z, b1)`` with the second parameter
    ``p2`` (module docstring), in the :class:`~.base.BranchEquations` shape.

    Parameters
    ----------
    at : callable
        ``at(p2)``: the branch's equations in ``b1`` at the second parameter ``p2``.
    bases : tuple of ndarray
        ``(Q_s, Q_a)`` of :func:`shift_bases`.
    borders : tuple of ndarray
        Initial ``(b, c)`` of the antiperiodic block (refreshed by :meth:`refresh`).
    span : callable
        ``span(p2, h)``: the two values of a difference quotient in ``p2``.

    Examples
    --------
    A toy ``x = (v_0, v_1, c)`` whose antiperiodic eigenvalue is ``b1 - p2``: its branch
    point at ``p2 = 0.7`` is ``b1 = 0.7`` (``n = 2``, ``l = 2``):

    >>> class Toy:
    ...     n, weights = 2, np.ones(4)
    ...     def __init__(self, p2): self.p2 = p2
    ...     def residual(self, x, p):
    ...         s, a, d = (x[0] + x[1]) / 2, (x[0] - x[1]) / 2, p - self.p2
    ...         return np.array([s - 1 + d * a, s - 1 - d * a, x[2]])
    ...     def jacobian(self, x, p, rows=None):
    ...         d, a = (p - self.p2) / 2, (x[0] - x[1]) / 2
    ...         return (np.array([[.5 + d, .5 - d, 0], [.5 - d, .5 + d, 0], [0, 0, 1]]),
    ...                 np.array([a, -a, 0.0]))
    >>> qs, qa = shift_bases(2, 2)
    >>> sys = BranchPointSystem(Toy, (qs, qa), (np.ones(1), np.ones(1)),
    ...                         lambda p, h: (p - h, p + h))
    >>> y = locate_branch_point(sys, np.array([1.0, 0.0, 0.3]), 0.7, NewtonOptions())
    >>> round(float(y[-1]), 12)
    0.7
    """

    def __init__(self, at: Callable[[float], BranchEquations],
                 bases: tuple[np.ndarray, np.ndarray], borders: tuple[np.ndarray, np.ndarray],
                 span: Callable[[float, float], tuple[float, float]]):
        self.at = at
        self.qs, self.qa = bases
        self.b, self.c = _unit(np.asarray(borders[0], float)), _unit(np.asarray(borders[1],
                                                                                float))
        self.span = span
        self.k = self.qs.shape[1]
        self.n = self.k + 1
        full = self.qs.shape[0] - 1
        # arclength weights: rms of the profile, plain speed, b1 and p2
        self.weights = np.concatenate([np.full(self.k - 1, 1.0 / full), [1.0, 1.0, 1.0]])

    def fold_period(self, y: np.ndarray) -> int | None:
        return None

    def state(self, y: np.ndarray) -> np.ndarray:
        """The full state ``x = Q_s z`` of ``y = (z, b1)``."""
        return self.qs @ np.asarray(y[: self.k], float)

    def _test(self, gx: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        return fold_test(self.qa.T @ gx @ self.qa, self.b, self.c)

    def test(self, y: np.ndarray, p2: float) -> float:
        """The test function ``g`` at ``y``, ``p2`` with the current borders."""
        eq = self.at(p2)
        return self._test(np.asarray(eq.jacobian(self.state(y), float(y[-1]))[0]))[0]

    def refresh(self, y: np.ndarray, p2: float) -> None:
        """Borders: the null vectors ``w``, ``v`` of the antiperiodic block at ``y``, ``p2``."""
        eq = self.at(p2)
        _, v, w = self._test(np.asarray(eq.jacobian(self.state(y), float(y[-1]))[0]))
        self.b, self.c = _unit(w), _unit(v)

    def residual(self, y: np.ndarray, p2: float) -> np.ndarray:
        eq = self.at(p2)
        x, p1 = self.state(y), float(y[-1])
        gx = np.asarray(eq.jacobian(x, p1)[0])
        return np.append(self.qs.T @ np.asarray(eq.residual(x, p1)), self._test(gx)[0])

    def jacobian(self, y: np.ndarray, p2: float, rows: int | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        eq = self.at(p2)
        x, p1 = self.state(y), float(y[-1])
        gx, gp = eq.jacobian(x, p1)
        gx, gp = np.array(gx), np.array(gp)
        _, v, w = self._test(gx)
        vf, wf = self.qa @ v, self.qa @ w
        h = FD_STEP * max(1.0, float(np.max(np.abs(x)))) / max(float(np.max(np.abs(vf))),
                                                               1e-300)
        jp, gpp = eq.jacobian(x + h * vf, p1)
        jm, gpm = eq.jacobian(x - h * vf, p1)
        g_z = -self.qs.T @ ((np.asarray(jp).T @ wf) - (np.asarray(jm).T @ wf)) / (2 * h)
        g_p1 = -float(wf @ (np.asarray(gpp) - np.asarray(gpm))) / (2 * h)
        k = self.k
        a = np.zeros((k + 1, k + 1))
        a[:k, :k] = self.qs.T @ gx @ self.qs
        a[:k, k] = self.qs.T @ gp
        a[k, :k] = g_z
        a[k, k] = g_p1
        lo, hi = self.span(p2, 1e-6 * max(1.0, abs(p2)))
        e_hi, e_lo = self.at(hi), self.at(lo)
        d_r = self.qs.T @ (np.asarray(e_hi.residual(x, p1)) - np.asarray(e_lo.residual(x, p1)))
        d_gv = (np.asarray(e_hi.jacobian(x, p1)[0]) @ vf
                - np.asarray(e_lo.jacobian(x, p1)[0]) @ vf)
        return a, np.append(d_r, -float(wf @ d_gv)) / (hi - lo)


def start_borders(gx: np.ndarray, qa: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Left and right singular vectors of the smallest singular value of the antiperiodic
    block ``Q_a^T gx Q_a`` and that value relative to the largest (``(w, v, ratio)``).

    Examples
    --------
    >>> qs, qa = shift_bases(2, 2)
    >>> w, v, ratio = start_borders(np.diag([1.0, 1.0, 1.0]) - 0.5 * np.ones((3, 3)), qa)
    >>> round(ratio, 12)
    1.0
    """
    u, s, vt = np.linalg.svd(qa.T @ gx @ qa)
    return u[:, -1], vt[-1], float(s[-1] / max(s[0], 1e-300))


def check_symmetry(x: np.ndarray, kernel: np.ndarray, mode: int) -> str | None:
    """Why the shift symmetry cannot be used at the branch point (``None`` if it can): the
    state ``x = (v, c)`` must be periodic over ``N / l`` nodes and the critical vector
    ``kernel`` (the smallest singular vector of ``G_x``) antiperiodic.

    Examples
    --------
    >>> x = np.array([1.0, 2.0, 1.0, 2.0, 0.0])
    >>> check_symmetry(x, np.array([1.0, 0.0, -1.0, 0.0, 0.0]), 2) is None
    True
    >>> check_symmetry(x, np.array([1.0, 0.0, 1.0, 0.0, 0.0]), 2)[:24]
    'the critical vector keep'
    """
    n = x.size - 1
    if mode % 2 or n % mode:
        return f"the branch's mode l = {mode} is odd or does not divide the size {n}"
    m = n // mode
    v, e = x[:-1], kernel[:-1]
    scale = max(float(np.max(np.abs(v))), 1e-300)
    if float(np.max(np.abs(np.roll(v, m) - v))) > SYMMETRY_TOL * scale:
        return f"the branch is not invariant under the shift by {m} nodes"
    ev = max(float(np.max(np.abs(e))), 1e-300)
    if float(np.max(np.abs(np.roll(e, m) + e))) > SYMMETRY_TOL * ev or \
            abs(float(kernel[-1])) > SYMMETRY_TOL * ev:
        return (f"the critical vector keeps the shift by {m} nodes (not antiperiodic: "
                "no symmetry-breaking branch point)")
    return None


def locate_branch_point(system: BranchPointSystem, y0: np.ndarray, p2: float,
                        newton: NewtonOptions) -> np.ndarray | None:
    """Newton on ``(R, g) = 0`` in ``y = (z, b1)`` at ``p2`` from ``y0``, the borders
    refreshed at every iteration; ``None`` if it does not converge.

    Examples
    --------
    See :class:`BranchPointSystem`.
    """
    y = np.asarray(y0, float).copy()
    system.refresh(y, p2)
    for _ in range(LOCATE_MAXITER):
        a, _ = system.jacobian(y, p2)
        r = system.residual(y, p2)
        try:
            d = np.linalg.solve(a, -r)
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(d)):
            return None
        y = y + d
        system.refresh(y, p2)
        res = float(np.max(np.abs(system.residual(y, p2)[:-1])))
        if res <= newton.tol and abs(d[-1]) <= 1e-12 * (1 + abs(y[-1])):
            return y
    return None


def no_branch_point(kind: str, where: str, found: str, reason: str) -> ParameterError:
    """The refusal of a branch-point curve that cannot start (one line, exit 2 in the CLI)."""
    return ParameterError("curve", kind, f"a branch point of the one-parameter run at {where} "
                          f"(found: {found})", reason)


class _Stop:
    """Refreshes the borders at every point of the curve; ends it where the second parameter
    leaves ``[lo, hi]`` or ``b1`` the one-parameter run's range ``bounds``."""

    def __init__(self, system: BranchPointSystem, lo: float, hi: float,
                 bounds: tuple[float, float]):
        self.system, self.lo, self.hi, self.bounds = system, lo, hi, bounds

    def check(self, y: np.ndarray, p2: float) -> str | None:
        self.system.refresh(y, p2)
        b_lo, b_hi = self.bounds
        if not b_lo <= float(y[-1]) <= b_hi:
            return f"b1 left [{b_lo:g}, {b_hi:g}] at {p2:.6g}"
        span = self.hi - self.lo
        if not self.lo - 1e-12 * span <= p2 <= self.hi + 1e-12 * span:
            return "left the range"
        return None


def _start(problem: Problem, algorithm: PseudoArclength, opts: ContinuationOptions,
           curve) -> tuple:
    """The first branch point of the one-parameter run at ``curve.start2``, located on
    :class:`BranchPointSystem`: ``(run, system, y, mode)``."""
    from twistkit.continuation.driver import continuation

    prob = problem_at(problem, curve.param2, curve.start2)
    res = continuation(prob, algorithm, opts)
    where = f"{curve.param2} = {curve.start2:g}"
    found = ", ".join(sorted({e.kind for e in res.events})) or "none"
    bps = [e for e in res.events if e.kind == "branch-point" and e.branch >= 1]
    if not bps:
        raise no_branch_point(curve.kind, where, found, "no branch point at the start")
    ev = bps[0]
    br = res.branches[ev.branch]
    mode = int(br.mode or 1)
    lattice = "midpoint" if br.kind.endswith("midpoint") or (
        opts.switching.lattice == "midpoint") else "node"
    family = ModelFamily(problem, curve.param2, mode, lattice)
    eq = family(curve.start2)
    i = int(np.argmin(np.abs(br.values - ev.value)))
    c = 0.0 if br.speed is None else float(br.speed[i])
    x = solve_at(eq, np.append(br.states[i], c), ev.value, opts.newton)
    if x is None:
        raise no_branch_point(curve.kind, where, found, "Newton failed at the branch point "
                              f"b1 = {ev.value:.6g}")
    gx = np.asarray(eq.jacobian(x, ev.value)[0])
    kernel = np.linalg.svd(gx)[2][-1]
    why = check_symmetry(x, kernel, mode)
    if why:
        raise ParameterError("curve", curve.kind, f"a branch point of the one-parameter run at "
                             f"{where} whose critical vector is antiperiodic under the shift "
                             f"by N / l nodes, l even (found: {found})",
                             f"not followed: at b1 = {ev.value:.6g} {why}")
    qs, qa = shift_bases(eq.n, mode)
    w, v, _ = start_borders(gx, qa)
    system = BranchPointSystem(family, (qs, qa), (w, v),
                               lambda p, h: step_span(curve.param2, p, h))
    y = locate_branch_point(system, np.append(qs.T @ x, ev.value), curve.start2, opts.newton)
    if y is None:
        raise no_branch_point(curve.kind, where, found, "Newton on the branch-point system "
                              f"failed from b1 = {ev.value:.6g}")
    return res, system, y, mode


def _solve2(system: BranchPointSystem, pts: list[tuple[np.ndarray, float]], a: float,
            newton: NewtonOptions) -> list[np.ndarray]:
    """The branch points at the second parameter ``a``, one from each segment of the traced
    points that brackets it (a point of the trace at ``a`` itself counts once)."""
    out: list[np.ndarray] = []
    for j, ((ya, pa), (yb, pb)) in enumerate(zip(pts[:-1], pts[1:], strict=True)):
        if pa == pb or (pa - a) * (pb - a) > 0 or (pa == a and j > 0):
            continue
        t = (a - pa) / (pb - pa)
        saved = system.b.copy(), system.c.copy()
        got = locate_branch_point(system, (1 - t) * ya + t * yb, a, newton)
        system.b, system.c = saved
        if got is not None:
            out.append(got)
    return out


def branch_point_curve(problem: Problem, algorithm: PseudoArclength,
                       opts: ContinuationOptions, curve, out: Curves) -> None:
    """Append the curve of the first branch point of the one-parameter run at
    ``curve.start2`` (a :class:`~.curves.CurveOptions`) to ``out``, with its points at
    ``curve.at2``; the run becomes ``out.base``.

    Raises
    ------
    ParameterError
        If the run has no branch point on a bifurcating branch, or its critical vector is
        not antiperiodic under the branch's shift symmetry (module docstring).

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.continuation.curves import CurveOptions
    >>> prob = tk.ContinuumProblem(tk.Params(q=2, kappa=0.4, b3=0.5), modes=32)
    >>> out = Curves("b1", "b3", "cl")
    >>> branch_point_curve(prob, PseudoArclength(), ContinuationOptions(start=0.6, stop=0.3),
    ...                    CurveOptions("branch-point", "b3", 0.5, 0.6), out)
    >>> out.curves[0].kind, out.curves[0].mode
    ('branch-point', 2)
    """
    out.base, system, y, mode = _start(problem, algorithm, opts, curve)
    lo, hi = curve.bounds2
    sign = 1.0 if curve.stop2 > curve.start2 else -1.0
    tangent = np.zeros(y.size + 1)
    tangent[-1] = sign
    trace = algorithm.trace(system, StartPoint(y, curve.start2, tangent), curve.step,
                            opts.newton, _Stop(system, lo, hi, opts.bounds))
    pts = [(t.x, float(t.p)) for t in trace.points]
    if len(pts) >= 2 and not lo <= pts[-1][1] <= hi:
        edge = hi if pts[-1][1] > hi else lo
        got = _solve2(system, pts[-2:], edge, opts.newton)
        pts.pop()
        if got:
            pts.append((got[0], edge))
    index = len(out.curves)
    out.curves.append(Curve("branch-point", "b1", curve.param2,
                            np.array([float(p[0][-1]) for p in pts]),
                            np.array([p[1] for p in pts]), mode,
                            states=np.array([system.state(p[0])[:-1] for p in pts])))
    for a in curve.at2:
        for y2 in _solve2(system, pts, a, opts.newton):
            out.points2.append(CurvePoint(index, float(y2[-1]), float(a)))
    if trace.message and trace.message != "left the range":
        out.messages.append(f"branch-point curve: {trace.message}")
    speeds = [abs(float(system.state(p[0])[-1])) for p in pts]
    if max(speeds, default=0.0) > 1e-9:
        out.messages.append(f"curve {index}: where the branch is a rotating wave (c != 0) "
                            "the one-parameter run reports this crossing as period-doubling "
                            "(its critical vector is antiperiodic: the Floquet multiplier of "
                            "the symmetry-reduced return map is -1)")
