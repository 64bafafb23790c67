"""Event detectors run along a traced branch: folds, bifurcations, period doubling, user points.

A branch is a sequence of points ``(x_i, p_i)`` with unit tangents ``tau_i`` and their
:class:`~twistkit.continuation.points.PointData`.  Each detector looks at one segment
``[i, i + 1]`` at a time (:class:`Segment`) and reports what it finds there: a located
:class:`Event` (as :class:`Located`, with the state) or a :class:`UserPoint`.
:func:`scan_branch` runs a list of detectors over every segment, in order; an event of a
kind an earlier detector already reported on the same segment is not reported again.

* :class:`FoldDetector`: the parameter component of the tangent changes sign; the fold is
  located by Newton on the minimally augmented system (:func:`~.locate.locate_fold`; on the
  matrix-free path :func:`~.linalg.fold.locate_fold`, with bordered Krylov solves) from
  the traced point nearest it, independent of the step size; should that fail, it is the
  vertex of the parabola ``p(s)`` through points ``i - 1, i, i + 1``.
* :class:`BifurcationDetector`: the test function ``unaligned_max`` (the rightmost
  eigenvalue of the modes other than the translation) changes sign; the crossing is located
  by Illinois (regula falsi) at fixed parameter and classified by
  :func:`~twistkit.continuation.floquet.crossing_kind`: ``branch-point`` or ``hopf`` on
  equilibria, ``branch-point``, ``period-doubling`` or ``torus`` on rotating waves.
* :class:`PeriodDoublingDetector`: the test function ``pd_test`` (``log |mu*|`` of the real
  negative multiplier nearest ``-1``) changes sign, also when that multiplier is not the
  rightmost one.
* :class:`UserPointDetector`: the branch solved exactly at given parameter values (near a
  fold on the segment's own side of it, :func:`solve_between`).

Near a fold the fixed-parameter solves of the locating are ill-posed, so the crossing
detectors skip the segments where the tangent turns; no detector reports on the first
segment except the user points.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from twistkit.continuation.base import NewtonOptions, OwnLinearAlgebra, finite_option
from twistkit.continuation.branches import Event, UserPoint
from twistkit.continuation.floquet import crossing_kind
from twistkit.continuation.linalg import DenseJacobianError
from twistkit.continuation.locate import FoldResult, FoldSystem, locate_fold
from twistkit.continuation.newton import Border, bordered_newton, periodic_fold, solve_at
from twistkit.continuation.points import (
    LEADING_KEPT,
    BranchProblem,
    PointAnalysis,
    PointData,
    crossing_multiplier,
    period_doubling_value,
)
from twistkit.errors import ParameterError

__all__ = ["TracedPoints", "Segment", "ScanContext", "Located", "BranchScan", "Detector",
           "FoldDetector", "BifurcationDetector", "PeriodDoublingDetector",
           "UserPointDetector", "DEFAULT_DETECTORS", "BIFURCATION_KINDS", "scan_branch",
           "locate_crossing", "LOCATE_ITERATIONS", "near_fold", "solve_between", "FOLD_SHARE"]

#: Kinds of event the :class:`BifurcationDetector` classifies a crossing as.
BIFURCATION_KINDS = ("branch-point", "hopf", "torus", "period-doubling")
#: Largest number of regula falsi steps of :func:`locate_crossing` and
#: :func:`solve_between`.
LOCATE_ITERATIONS = 40
#: Largest number of Newton iterations of each solve of :func:`locate_crossing`.
LOCATE_NEWTON = 6
#: Share ``|tau_p| sqrt(W_p)`` of the parameter in the unit tangent below which a user
#: point is solved by :func:`solve_between` (as ``PseudoArclength.land_min``).
FOLD_SHARE = 0.2


@dataclass(frozen=True)
class TracedPoints:
    """The points ``(x, p)`` of a branch, their unit tangents and their summaries."""

    points: list[tuple[np.ndarray, float]]
    tangents: list[np.ndarray]
    data: list[PointData]

    def __len__(self) -> int:
        return len(self.points)


@dataclass(frozen=True)
class Segment:
    """The segment between points ``index`` and ``index + 1`` of a :class:`TracedPoints`."""

    index: int
    trace: TracedPoints

    @property
    def a(self) -> tuple[np.ndarray, float]:
        return self.trace.points[self.index]

    @property
    def b(self) -> tuple[np.ndarray, float]:
        return self.trace.points[self.index + 1]

    @property
    def data_a(self) -> PointData:
        return self.trace.data[self.index]

    @property
    def data_b(self) -> PointData:
        return self.trace.data[self.index + 1]

    @property
    def turns(self) -> bool:
        """The parameter component of the tangent changes sign (past the first segment)."""
        i, tau = self.index, self.trace.tangents
        return bool(i >= 1 and tau[i][-1] * tau[i + 1][-1] < 0)


@dataclass(frozen=True)
class ScanContext:
    """What the detectors of one branch share: its problem and point summaries, Newton's
    settings, the tolerance of located events, the branch's index and whether it
    oscillates."""

    problem: BranchProblem
    analysis: PointAnalysis
    newton: NewtonOptions
    locate_tol: float
    branch: int
    oscillating: bool


@dataclass(frozen=True)
class Located:
    """A located event with the state there (``None`` for a fold Newton did not reach)
    and, for a branch point, the branch's tangent next to it (the start of a secondary
    switch)."""

    event: Event
    x: np.ndarray | None = None
    tangent: np.ndarray | None = None
    #: The width of the parameter bracket where a solve next to the event failed before
    #: the bracket reached the locating tolerance (``None``: located to the tolerance).
    within: float | None = None


@dataclass
class BranchScan:
    """What :func:`scan_branch` found along one branch."""

    located: list[Located]
    points: list[UserPoint]

    @property
    def events(self) -> list[Event]:
        return [loc.event for loc in self.located]

    @property
    def branch_points(self) -> list[Located]:
        """The located branch points (with their states and tangents)."""
        return [loc for loc in self.located if loc.event.kind == "branch-point"]


class Detector(Protocol):
    """What every detector offers: what it finds on one segment of a branch."""

    def scan(self, segment: Segment, context: ScanContext) -> list[Located | UserPoint]:
        """Events or user points on ``segment``."""
        ...


def locate_crossing(test: CrossingTest, context: ScanContext, segment: Segment, fa: float,
                    fb: float) -> tuple[float, np.ndarray, float | None]:
    """Illinois (regula falsi) on ``test`` at fixed parameter between the ends of
    ``segment``, where it takes the values ``fa`` and ``fb`` of opposite signs.

    Each solve starts from the Hermite curve of the segment (:func:`hermite_guess`) and
    takes at most :data:`LOCATE_NEWTON` Newton iterations.  Stops when the bracket is below
    ``context.locate_tol``, a solve fails or the test is undefined; returns ``(p, x)`` at
    the end with the smaller ``|test|``, and the bracket's width where a failed solve
    stopped it short of the tolerance (else ``None``)."""
    (xa, pa), (xb, pb) = segment.a, segment.b
    side = 0
    failed = False
    # from the Hermite curve's state Newton converges in a few iterations or not at all
    # (at fixed parameter next to the crossing the Jacobian is nearly singular)
    newton = dataclasses.replace(context.newton,
                                 maxiter=min(context.newton.maxiter, LOCATE_NEWTON))
    for _ in range(LOCATE_ITERATIONS):
        if abs(pb - pa) <= context.locate_tol:
            break
        pm = (pa * fb - pb * fa) / (fb - fa)
        # the start: the Hermite curve of the whole segment (which brackets the crossing)
        guess = hermite_guess(segment, context.problem.weights, pm)
        xm = solve_at(context.problem, guess, pm, newton)
        fm = None if xm is None else test.value(context, xm, pm)
        if xm is None or fm is None:
            failed = True
            break
        if fm * fb > 0:
            pb, xb, fb = pm, xm, fm
            if side == -1:
                fa /= 2
            side = -1
        else:
            pa, xa, fa = pm, xm, fm
            if side == 1:
                fb /= 2
            side = 1
        if fm == 0:
            break
    within = abs(pb - pa) if failed and abs(pb - pa) > context.locate_tol else None
    return (pa, xa, within) if abs(fa) < abs(fb) else (pb, xb, within)


class CrossingTest(Protocol):
    """A test function that changes sign at an event (:func:`locate_crossing`)."""

    def value(self, context: ScanContext, x: np.ndarray, p: float) -> float | None:
        """The test function at ``(x, p)`` (``None`` where it is undefined)."""
        ...


@dataclass(frozen=True)
class FoldDetector:
    """Folds (limit points) of the parameter along the branch (module docstring).

    Examples
    --------
    >>> FoldDetector() in DEFAULT_DETECTORS
    True
    """

    def scan(self, segment: Segment, context: ScanContext) -> list[Located | UserPoint]:
        if not segment.turns:
            return []
        i, pts = segment.index, segment.trace.points
        p3 = np.array([pts[i - 1][1], segment.a[1], segment.b[1]])
        cf = np.polyfit([-1.0, 0.0, 1.0], p3, 2)
        s = -cf[1] / (2 * cf[0]) if cf[0] else 0.0
        rep = context.problem
        # Newton on the minimally augmented system from the traced point nearest the fold
        taus = segment.trace.tangents
        j = min((i, i + 1), key=lambda k: abs(taus[k][-1]))
        got: FoldResult | None
        if isinstance(rep, OwnLinearAlgebra) and rep.linalg.matrix_free:
            # the same equations with bordered Krylov solves
            got = rep.linalg.locate_fold(rep, pts[j][0], pts[j][1], context.newton, taus[j])
        else:
            system = FoldSystem(lambda _p2: rep, taus[j][:-1], taus[j][:-1])
            try:
                got = locate_fold(system, pts[j][0], pts[j][1], context.newton,
                                  tangent=taus[j])
            except DenseJacobianError:  # equations without a dense Jacobian
                got = None
        near = got is not None and (abs(got.p - float(np.polyval(cf, s)))
                                    <= 10 * abs(p3[2] - p3[0]) + 1e-12)
        if got is not None and got.converged and near:
            ev = Event("fold", got.p, context.branch, None, rep.r(got.x))
            return [Located(ev, got.x)]
        ev = Event("fold", float(np.polyval(cf, s)), context.branch, None,
                   float(segment.data_a.r))
        return [Located(ev)]


@dataclass(frozen=True)
class PeriodDoublingDetector:
    """Period doublings of rotating waves: a real negative multiplier passes ``-1``.

    Examples
    --------
    >>> PeriodDoublingDetector() in DEFAULT_DETECTORS
    True
    """

    def value(self, context: ScanContext, x: np.ndarray, p: float) -> float | None:
        return period_doubling_value(context.problem, x, p)

    def scan(self, segment: Segment, context: ScanContext) -> list[Located | UserPoint]:
        ga, gb = segment.data_a.pd_test, segment.data_b.pd_test
        if segment.index < 1 or segment.turns or ga is None or gb is None or ga * gb >= 0:
            return []
        p, x, within = locate_crossing(self, context, segment, ga, gb)
        return [Located(Event("period-doubling", float(p), context.branch, None,
                              context.problem.r(x)), x, within=within)]


@dataclass(frozen=True)
class BifurcationDetector:
    """Crossings of the rightmost eigenvalue of the modes other than the translation,
    located and classified (module docstring); only those of ``kinds`` are reported.

    Examples
    --------
    >>> BifurcationDetector(kinds=("hopf",)).kinds
    ('hopf',)
    """

    kinds: tuple[str, ...] = BIFURCATION_KINDS

    def __post_init__(self) -> None:
        kinds = tuple(self.kinds)
        for k in kinds:
            if k not in BIFURCATION_KINDS:
                raise ParameterError("kinds", k, "kinds among " + ", ".join(BIFURCATION_KINDS))
        object.__setattr__(self, "kinds", kinds)

    def value(self, context: ScanContext, x: np.ndarray, p: float) -> float | None:
        return context.problem.spectrum(x, p).unaligned_max

    def scan(self, segment: Segment, context: ScanContext) -> list[Located | UserPoint]:
        da, db = segment.data_a, segment.data_b
        ga, gb = da.unaligned_max, db.unaligned_max
        if segment.index < 1 or segment.turns or ga * gb >= 0:
            return []
        rep = context.problem
        dc = da if abs(ga) < abs(gb) else db
        lam = dc.leading
        crit = lam[int(np.argmin(np.abs(lam.real - dc.unaligned_max)))]
        p, x, within = locate_crossing(self, context, segment, ga, gb)
        mu = None
        if context.oscillating:
            at = rep.spectrum(x, p).eigenvalues
            crit = at[int(np.argmin(np.abs(at[:LEADING_KEPT].real)))]
            mu = crossing_multiplier(rep, x, p, crit)
        kind = crossing_kind(mu, crit, context.oscillating)
        if kind not in self.kinds:
            return []
        tangent = segment.trace.tangents[segment.index + 1]
        return [Located(Event(kind, float(p), context.branch, None, rep.r(x)), x, tangent,
                        within)]


def near_fold(segment: Segment, weights: np.ndarray) -> bool:
    """Whether the branch turns on ``segment`` or the parameter's share of the unit tangent
    (``|tau_p| sqrt(W_p)``) is below :data:`FOLD_SHARE` at one of its ends: a solve at fixed
    parameter from an interpolated state may then converge on the other side of the fold."""
    taus = segment.trace.tangents
    share = min(abs(float(taus[k][-1])) for k in (segment.index, segment.index + 1))
    return segment.turns or share * float(np.sqrt(weights[-1])) < FOLD_SHARE


def _hermite(segment: Segment, weights: np.ndarray):
    """The cubic Hermite curve ``y(t)``, ``t in [0, 1]``, through the ends of ``segment``
    with their unit tangents (scaled by the chord's ``W`` length), and its derivative."""
    (xa, pa), (xb, pb) = segment.a, segment.b
    ya, yb = np.append(xa, pa), np.append(xb, pb)
    i = segment.index
    d = yb - ya
    length = float(np.sqrt(np.sum(weights * d * d)))
    ta = np.asarray(segment.trace.tangents[i], dtype=float) * length
    tb = np.asarray(segment.trace.tangents[i + 1], dtype=float) * length
    if ta @ (weights * d) < 0:  # tangents oriented along the segment
        ta = -ta
    if tb @ (weights * d) < 0:
        tb = -tb

    def curve(t: float) -> tuple[np.ndarray, np.ndarray]:
        h = (2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t, -2 * t**3 + 3 * t**2, t**3 - t**2)
        dh = (6 * t**2 - 6 * t, 3 * t**2 - 4 * t + 1, -6 * t**2 + 6 * t, 3 * t**2 - 2 * t)
        return (h[0] * ya + h[1] * ta + h[2] * yb + h[3] * tb,
                dh[0] * ya + dh[1] * ta + dh[2] * yb + dh[3] * tb)

    return curve


def _curve_root(curve, value: float, fa: float, fb: float) -> float:
    """Where the parameter of the Hermite ``curve`` reaches ``value`` (Newton steps from
    the linear interpolation, kept in ``[0, 1]``; ``fa``, ``fb``: ``p - value`` at the
    ends)."""
    t = -fa / (fb - fa)
    for _ in range(8):
        point, normal = curve(t)
        pt, slope = float(point[-1]) - value, float(normal[-1])
        if slope == 0 or not 0 <= t - pt / slope <= 1:
            break
        t -= pt / slope
    return t


def hermite_guess(segment: Segment, weights: np.ndarray, value: float) -> np.ndarray:
    """The state of the Hermite curve of ``segment`` (:func:`solve_between`) where its
    parameter is ``value``: a start for Newton at that parameter, within ``O(ds^4)`` of the
    branch away from folds."""
    pa, pb = segment.a[1], segment.b[1]
    curve = _hermite(segment, weights)
    return curve(_curve_root(curve, value, pa - value, pb - value))[0][:-1]


def solve_between(context: ScanContext, segment: Segment, value: float
                  ) -> np.ndarray | None:
    """The state of the branch at the parameter ``value`` between the ends of ``segment``
    (whose parameters bracket it), on the segment's side of a fold.

    The branch between the ends is approximated by the cubic Hermite curve ``y(t)`` of
    their states and tangents; the points of the branch on the hyperplanes through
    ``y(t)`` normal to ``y'(t)`` (transverse to the branch, so the bordered solves stay well
    conditioned at a fold) are solved for ``t`` in ``[0, 1]`` by Illinois on
    ``p(t) - value``, from the root of the curve's own ``p(t) = value``, until the state
    solves ``G(x, value) = 0`` to Newton's tolerance; if the last point is not yet there
    it is corrected at the fixed parameter ``value`` (a small step, which stays on the
    same side).  ``None`` if a solve fails."""
    (xa, pa), (xb, pb) = segment.a, segment.b
    rep = context.problem
    w = rep.weights
    curve = _hermite(segment, w)
    ya = np.append(xa, pa)
    fold = periodic_fold(ya, rep.n, rep.fold_period(ya)) if periodic_fold(
        np.append(xb, pb) - ya, rep.n, rep.fold_period(np.append(xb, pb) - ya)) else None
    sa, sb, fa, fb = 0.0, 1.0, pa - value, pb - value
    t = _curve_root(curve, value, fa, fb)
    y, side = ya, 0
    for _ in range(LOCATE_ITERATIONS):
        point, normal = curve(t)
        row = w * normal
        got = bordered_newton(rep, point, context.newton, Border(row, float(row @ point)),
                              fold=fold)
        if not got.converged:
            return None
        y = got.y
        f = float(y[-1]) - value
        if np.max(np.abs(rep.residual(y[:-1], value))) <= context.newton.tol:
            return y[:-1]
        if f * fb > 0:
            sb, fb = t, f
            if side == -1:
                fa /= 2
            side = -1
        else:
            sa, fa = t, f
            if side == 1:
                fb /= 2
            side = 1
        if abs(f) <= 1e-13 * (1 + abs(value)) or sb - sa <= 1e-15:
            break
        t = (sa * fb - sb * fa) / (fb - fa)
    y = y.copy()
    y[-1] = value
    out = bordered_newton(rep, y, context.newton, fold=fold)
    return out.y[:-1] if out.converged else None


@dataclass(frozen=True)
class UserPointDetector:
    """The branch solved exactly at the parameter values ``values`` (AUTO's user points):
    a point of the trace that landed on a value is taken as it is, otherwise Newton at that
    value from the interpolated state, or, near a fold (:func:`near_fold`), as the point of
    the branch at that value on the segment (:func:`solve_between`).

    Examples
    --------
    >>> UserPointDetector((0.5, 0.4)).values
    (0.4, 0.5)
    """

    values: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        vals = tuple(sorted(finite_option("values", v, "finite values") for v in self.values))
        object.__setattr__(self, "values", vals)

    def scan(self, segment: Segment, context: ScanContext) -> list[Located | UserPoint]:
        (xa, pa), (xb, pb) = segment.a, segment.b
        rep = context.problem
        out: list[Located | UserPoint] = []
        for a in self.values:
            if (pa - a) * (pb - a) > 0 or pa == pb:
                continue
            if pa == a or pb == a:  # a traced point landed on it
                x: np.ndarray | None = xa if pa == a else xb
            elif near_fold(segment, rep.weights):
                x = solve_between(context, segment, a)
            else:
                t = (a - pa) / (pb - pa)
                x = solve_at(rep, (1 - t) * xa + t * xb, a, context.newton)
            if x is None:
                continue
            d = context.analysis.at(x, a)
            osc = context.oscillating
            out.append(UserPoint(
                context.branch, float(a), d.r, bool(d.max_re < 0), d.speed if osc else None,
                1.0 / (rep.mode * abs(d.speed)) if osc else None, d.max_re))
        return out


#: The detectors of :class:`~twistkit.continuation.options.EventOptions` by default.
DEFAULT_DETECTORS: tuple[Detector, ...] = (FoldDetector(), PeriodDoublingDetector(),
                                           BifurcationDetector())


def scan_branch(trace: TracedPoints, context: ScanContext, detectors: tuple[Detector, ...]
                ) -> BranchScan:
    """Run ``detectors`` over every segment of ``trace`` (module docstring).

    Examples
    --------
    Two points of the modulated branch of the CL (q = 2), solved at b1 = 0.5 and 0.48, and
    the user point between them:

    >>> import twistkit as tk
    >>> from twistkit.continuation.problem import RelativeEquilibriumProblem
    >>> prob = tk.ContinuumProblem(tk.Params(q=2, kappa=0.4, b3=0.5), modes=32)
    >>> rep = RelativeEquilibriumProblem(prob, "b1", 2)
    >>> x0 = np.append(0.3 * np.sin(4 * np.pi * prob.x), 0.0)
    >>> pts = [(solve_at(rep, x0, p, NewtonOptions()), p) for p in (0.5, 0.48)]
    >>> analysis = PointAnalysis(rep)
    >>> trace = TracedPoints(pts, [np.ones(34)] * 2, [analysis.at(x, p) for x, p in pts])
    >>> ctx = ScanContext(rep, analysis, NewtonOptions(), 1e-8, 1, False)
    >>> [(u.value, u.stable) for u in scan_branch(trace, ctx, (UserPointDetector((0.49,)),)).points]
    [(0.49, True)]
    """
    located: list[Located] = []
    points: list[UserPoint] = []
    values = tuple(v for det in detectors if isinstance(det, UserPointDetector)
                   for v in det.values)
    for i in range(len(trace) - 1):
        segment = Segment(i, trace)
        kinds: set[str] = set()
        for det in detectors:
            for found in det.scan(segment, context):
                if isinstance(found, UserPoint):
                    points.append(found)
                elif found.event.kind not in kinds:
                    kinds.add(found.event.kind)
                    located.append(found)
                    if found.event.kind == "fold" and values:
                        points += _beyond_ends(segment, found, values, context)
    return BranchScan(located, points)


def _beyond_ends(segment: Segment, fold: Located, values: tuple[float, ...],
                 context: ScanContext) -> list[UserPoint]:
    """The user points of a segment that turns at ``fold`` whose values lie between both
    ends' parameters and the fold's: the branch passes them twice within the segment, so
    neither end brackets them.  Solved on the two halves of the segment split at the fold
    (the fold's tangent: the chord's state part, the parameter's share zero)."""
    (xa, pa), (xb, pb) = segment.a, segment.b
    pf = fold.event.value
    gap = tuple(v for v in values if (v - pa) * (pf - v) > 0 and (v - pb) * (pf - v) > 0)
    if fold.x is None or not gap:
        return []
    w = context.problem.weights
    d = np.append(xb - xa, 0.0)
    tau = d / max(float(np.sqrt(np.sum(w * d * d))), 1e-300)
    tangents = segment.trace.tangents
    halves = TracedPoints([segment.a, (fold.x, pf), segment.b],
                          [tangents[segment.index], tau, tangents[segment.index + 1]],
                          [segment.data_a, context.analysis.at(fold.x, pf), segment.data_b])
    det = UserPointDetector(gap)
    return [u for k in (0, 1) for u in det.scan(Segment(k, halves), context)
            if isinstance(u, UserPoint)]
