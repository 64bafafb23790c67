"""``continuation(problem, algorithm, options)``: twisted branch, switching, events, user points.

The run: the twisted branch (``v = 0``, or the uniform lag behind a target that is not the
network's own) from ``start`` to ``stop`` with its exact stability (:mod:`.twisted`); at its
first instability (mode ``l``, possibly ``!= q``) a switch onto the bifurcating branch of
:class:`.problem.RelativeEquilibriumProblem` (:mod:`.switching`),
followed by the algorithm (pseudo-arclength, :mod:`.palc`) until ``r > r_max``, the
parameter leaves the range, the branch returns to the twisted state or ``max_steps``; then
the event detectors (:mod:`.detectors`) run along it, and with ``secondary`` the branch
crossing it at its first branch point is followed too.  Every branch is solved exactly at
the user points.
"""

from __future__ import annotations

import contextlib
import dataclasses
from dataclasses import dataclass

import numpy as np
import scipy.integrate as sint

from twistkit.continuation.base import ContinuationAlgorithm, StartPoint, Trace, TracePoint
from twistkit.continuation.branches import Branch, Branches, Event, UserPoint
from twistkit.continuation.detectors import (
    BranchScan,
    ScanContext,
    Segment,
    TracedPoints,
    scan_branch,
)
from twistkit.continuation.linalg import linear_algebra_for
from twistkit.continuation.newton import periodic_fold, solve_at
from twistkit.continuation.oddspace import OddEquations, odd_subspace
from twistkit.continuation.options import ContinuationOptions
from twistkit.continuation.points import SPEED_TOL, PointAnalysis, PointData
from twistkit.continuation.problem import (
    NEUTRAL_ALIGN,
    NEUTRAL_TOL,
    RelativeEquilibriumProblem,
    with_parameter,
)
from twistkit.continuation.switching import BranchStart, switch_branch, switch_secondary
from twistkit.continuation.twisted import (
    check_twisted_range,
    first_instability,
    twisted_branch,
    twisted_spectrum,
)
from twistkit.errors import ParameterError
from twistkit.guards import require_memory
from twistkit.models.base import Problem
from twistkit.models.spec import ModelSpec
from twistkit.progress import ProgressArg, check_progress, report

__all__ = ["continuation", "continuation_model", "km_orbit_defect", "FollowedBranch",
           "MAX_DENSE_N", "BACKEND"]

#: Largest number of unknowns (KM nodes or CL collocation points) a bifurcating branch is
#: followed with: its Newton and spectra use dense ``N x N`` matrices (about five of them at
#: once, 8 B per entry: 0.7 GB at the limit) and LU / eigenvalue problems of order ``N``.
MAX_DENSE_N = 4096

#: Kernel backend of the models continuation is run on (:func:`continuation_model`).
BACKEND = "numpy"


def continuation_model(spec: ModelSpec) -> ModelSpec:
    """``spec`` with the kernel backend :data:`BACKEND` (NumPy).

    Continuation evaluates only the model's NumPy ``rhs`` and dense ``jacobian``, never a
    compiled kernel, so another backend would only add its import and compile time.

    Examples
    --------
    >>> continuation_model(ModelSpec("cl", modes=32)).backend
    'numpy'
    """
    return dataclasses.replace(spec, backend=BACKEND)


def _check_problem(problem: Problem, opts: ContinuationOptions) -> Problem:
    """The problem at ``start``; refuses sizes whose dense linear algebra would run away,
    step limits whose points would not fit in memory and ranges where the twisted state is
    no equilibrium."""
    n = int(problem.n)
    dense = not linear_algebra_for(opts.linear_algebra, n).matrix_free
    if opts.switching.switch and dense and n > MAX_DENSE_N:
        # the size parameter the problem was built with: collocation points or nodes
        name = "modes" if "modes" in problem.describe() else "n"
        gib = 5 * 8 * float(n) ** 2 / 2**30
        raise ParameterError(
            name, n, f"{name} <= {MAX_DENSE_N} for the continuation of a bifurcating branch",
            f"too large: its dense Jacobians would need about {gib:.1f} GiB and each LU / "
            f"eigenvalue problem O({name}^3) work (linear_algebra = matrix-free needs "
            "neither)")
    if opts.switching.switch:
        # every traced point keeps its state, tangent and a copy in the branch (8 B each),
        # on up to three branches (two lattice families and a secondary one)
        branches = len(opts.switching.families) + int(opts.switching.secondary)
        nbytes = 3 * 8.0 * (n + 2) * opts.step.max_steps * branches
        require_memory("max_steps", opts.step.max_steps, nbytes,
                       "storing the points of the branches")
    problem = with_parameter(problem, opts.param, opts.start)
    check_twisted_range(problem, opts)
    return problem


def km_orbit_defect(problem: Problem, v: np.ndarray, c: float, *, rtol: float = 1e-11
                    ) -> float:
    """Defect of the KM periodic orbit ``v_k(t) = V(x_k - c t)`` over the reduced time.

    Integrates the KM (``problem.rhs``, DOP853) from ``V`` for ``tau = 1/(n |c|)``
    and returns ``max_k |v_k(tau) - V_{k - sign(c)}|``: the spatio-temporal symmetry of the
    ring's periodic orbit (a shift by one node is a time shift ``T / n``) says it is zero.

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> prob = tk.KuramotoProblem(tk.Params(n=20, q=1, kappa=0.4, b1=0.5))
    >>> km_orbit_defect(prob, np.zeros(20), 0.1) < 1e-12
    True
    """
    tau = 1.0 / (problem.n * abs(c))
    sol = sint.solve_ivp(problem.rhs, (0.0, tau), np.asarray(v, float), method="DOP853",
                         rtol=rtol, atol=1e-13)
    shifted = np.roll(v, 1 if c > 0 else -1)
    return float(np.max(np.abs(sol.y[:, -1] - shifted)))


@dataclass(frozen=True)
class _BranchEnd:
    """Where a bifurcating branch ends (the algorithm's stop criterion); summarises every
    new point while its Jacobian is at hand."""

    equations: RelativeEquilibriumProblem
    analysis: PointAnalysis
    opts: ContinuationOptions
    steps: _Steps | None = None

    def check(self, x: np.ndarray, p: float) -> str | None:
        opts = self.opts
        lo, hi = opts.bounds
        span = hi - lo
        # the spectrum of a traced point as an estimate where the linear algebra offers one
        # (test functions and stability of the trace; user points get the full one)
        with (self.equations.linalg.estimates() if p not in opts.events.user_values
              else contextlib.nullcontext()):
            self.analysis.at(x, p)
        if self.steps is not None:
            self.steps.point(p)
        # the range first: a point outside it is replaced by the one on its edge
        # (_traced_points), and the message describes the branch's actual last point
        if not lo - 1e-12 * span <= p <= hi + 1e-12 * span:
            return f"{opts.param} left [{lo:g}, {hi:g}]"
        r = self.equations.r(x)
        if r > opts.r_max:
            return f"r = {r:.4g} > r_max = {opts.r_max:g} at {opts.param} = {p:.6g}"
        if self.equations.amplitude(x) < 0.5 * opts.switching.amplitude0:
            return "returned to the twisted state"
        return None


class _Steps:
    """The progress of a continuation: the points of each bifurcating branch followed, out
    of ``max_steps`` per branch it may follow (a branch that ends early counts in full)."""

    def __init__(self, progress: ProgressArg, opts: ContinuationOptions):
        self.progress = check_progress(progress)
        self.param = opts.param
        self.per_branch = opts.step.max_steps
        sw = opts.switching
        branches = len(sw.families) + int(sw.secondary) if sw.switch else 0
        self.total = max(1, branches) * self.per_branch
        self.base = 0
        self.done = 0
        self.branch = 0
        report(self.progress, 0, self.total)

    def start(self, index: int) -> None:
        self.branch = index

    def point(self, p: float) -> None:
        self.done = min(self.done + 1, self.base + self.per_branch)
        report(self.progress, self.done, self.total,
               f"branch {self.branch}, {self.param} = {p:.6g}")

    def end_branch(self) -> None:
        self.base = min(self.base + self.per_branch, self.total)
        self.done = self.base
        report(self.progress, self.done, self.total)

    def finish(self) -> None:
        self.done = self.total
        report(self.progress, self.total, self.total)


@dataclass
class FollowedBranch:
    """A traced bifurcating branch: the result's :class:`Branch`, what the detectors found
    along it, and its equations with their point summaries (for a secondary switch)."""

    branch: Branch
    scan: BranchScan
    equations: RelativeEquilibriumProblem
    analysis: PointAnalysis


@dataclass(frozen=True)
class _FullStop:
    """A stop criterion asked with the full state of a point traced on a subspace."""

    inner: _BranchEnd
    full: OddEquations

    def check(self, x: np.ndarray, p: float) -> str | None:
        return self.inner.check(self.full.full(x), p)


def _trace_odd(rep: RelativeEquilibriumProblem, start: StartPoint,
               algorithm: ContinuationAlgorithm, opts: ContinuationOptions,
               end: _BranchEnd) -> Trace | None:
    """The trace of a branch odd under the ring's reflection (sigma = 0: the branches
    bifurcating from a twisted state) on that fixed subspace (:mod:`~.oddspace`: half the
    unknowns, dense LU an eighth of the work; with the ``Z_l`` symmetry of a mode-``l``
    state also folded to one period, ``N / (2 l)`` unknowns), its points and tangents
    mapped back to the full state; ``None`` where it does not apply (the dense linear
    algebra only)."""
    if rep.linalg.matrix_free:
        return None
    y0 = np.append(np.asarray(start.x, dtype=float), float(start.p))
    sym = odd_subspace(rep, rep.reflection, start.x, start.p)
    if sym is None:
        return None
    keep, refl = sym
    size = y0.size - 1
    fold = periodic_fold(y0, rep.n, rep.fold_period(y0))
    period = None if fold is None else fold[1]
    if period is not None:  # one period: its nodes k < refl[k] (mod the period)
        idx = np.arange(period)
        keep = idx[idx < refl[:period] % period]
    red = OddEquations(rep, keep, refl, size, period)
    t = np.asarray(start.tangent, dtype=float)
    got = algorithm.trace(red, StartPoint(np.asarray(start.x)[keep], start.p,
                                          np.append(t[keep], t[-1])),
                          opts.step, opts.newton, _FullStop(end, red),
                          targets=opts.events.user_values)
    got.points = [TracePoint(red.full(pt.x), pt.p,
                             np.append(red.full(pt.tangent[:-1]), pt.tangent[-1]),
                             pt.iterations) for pt in got.points]
    return got


def _traced_points(start: BranchStart, algorithm: ContinuationAlgorithm,
                   analysis: PointAnalysis, opts: ContinuationOptions,
                   steps: _Steps | None = None) -> tuple[Trace, TracedPoints]:
    """The trace from ``start``, with its last point outside the range replaced by the
    solution at the boundary; returns the trace's status and message and the points."""
    rep = start.equations
    lo, hi = opts.bounds
    end = _BranchEnd(rep, analysis, opts, steps)
    res = _trace_odd(rep, start.start, algorithm, opts, end)
    if res is None:
        res = algorithm.trace(rep, start.start, opts.step, opts.newton, end,
                              targets=opts.events.user_values)
    pts = list(start.head) + [(pt.x, pt.p) for pt in res.points]
    taus = [start.start.tangent] * len(start.head) + [pt.tangent for pt in res.points]
    # drop a last point outside the range: solve it exactly at the boundary instead
    if not lo <= pts[-1][1] <= hi and len(pts) >= 2:
        (xa, pa), (xb, pb) = pts[-2], pts[-1]
        edge = hi if pb > hi else lo
        t = (edge - pa) / (pb - pa)
        xe = solve_at(rep, (1 - t) * xa + t * xb, edge, opts.newton)
        pts[-1] = (xe, edge) if xe is not None else pts[-1]
        if xe is None:
            pts.pop(), taus.pop()
    traced = TracedPoints(pts, taus, [analysis.at(x, p) for x, p in pts])
    return res, traced


def _trace(start: BranchStart, algorithm: ContinuationAlgorithm, analysis: PointAnalysis,
           opts: ContinuationOptions, index: int, secondary: bool = False,
           steps: _Steps | None = None) -> FollowedBranch:
    """Follow the branch from ``start`` as branch ``index`` and run the detectors on it."""
    rep = start.equations
    if steps is not None:
        steps.start(index)
    res, traced = _traced_points(start, algorithm, analysis, opts, steps)
    if steps is not None:
        steps.end_branch()
    pts, data = traced.points, traced.data
    c = np.array([d.speed for d in data])
    oscillating = bool(np.max(np.abs(c)) > SPEED_TOL)
    max_re = np.array([d.max_re for d in data])
    kind = "oscillating" if oscillating else "modulated"
    br = Branch(
        kind=("secondary-" if secondary else "") + kind, mode=rep.mode,
        values=np.array([p for _, p in pts]), states=np.array([x[:-1] for x, _ in pts]),
        r=np.array([d.r for d in data]), stable=max_re < 0, max_re=max_re,
        speed=c if oscillating else None,
        period=1.0 / (rep.mode * np.abs(c)) if oscillating else None,
        status=res.status, message=res.message,
    )
    context = ScanContext(rep, analysis, opts.newton, opts.events.locate_tol, index,
                          oscillating)
    scan = scan_branch(traced, context, opts.events.scanning)
    br.message += _translation_notes(traced, rep.param)
    for loc in scan.located:
        if loc.within is not None:
            br.message += (f"; the {loc.event.kind} at {rep.param} = {loc.event.value:.8g} is "
                           f"located only to within {loc.within:.2g} in {rep.param}: Newton at "
                           f"fixed {rep.param} did not converge closer to it (a smaller --ds "
                           "puts a traced point nearer)")
    return FollowedBranch(br, scan, rep, analysis)


def _threshold_jump(da: PointData, db: PointData) -> bool:
    """Whether ``max_re`` changes sign between two points only because the eigenvalue
    aligned with the translation mode crossed ``NEUTRAL_TOL``: removed as neutral at one
    end (where ``max_re`` is another eigenvalue), kept and rightmost at the other."""
    if da.neutral_found == db.neutral_found or da.aligned_re is None or db.aligned_re is None:
        return False
    kept = db if da.neutral_found else da
    return kept.max_re == kept.aligned_re


def _translation_pins(traced: TracedPoints) -> list[float]:
    """Parameter values where the pinned translation eigenvalue passes ``NEUTRAL_TOL``
    (:func:`_threshold_jump`; linear interpolation of ``|lambda_aligned|``, it only labels
    the branch's message): the stability changes there, but no eigenvalue of the other
    modes crosses, so no event is reported."""
    pins = []
    for i in range(1, len(traced) - 1):
        seg = Segment(i, traced)
        da, db = seg.data_a, seg.data_b
        if seg.turns or da.max_re * db.max_re >= 0 or not _threshold_jump(da, db):
            continue
        assert da.aligned_re is not None and db.aligned_re is not None
        pa, pb = seg.a[1], seg.b[1]
        fa = abs(da.aligned_re) - NEUTRAL_TOL
        fb = abs(db.aligned_re) - NEUTRAL_TOL
        pins.append(float(pa + (pb - pa) * fa / (fa - fb)) if fa != fb else float(pb))
    return pins


def _translation_notes(traced: TracedPoints, param: str) -> str:
    """What the branch's message says about the translation eigenvalue at its points, in
    words (each note after ``"; "``; the thresholds are given by their values)."""
    data = traced.data
    out = ""
    missing = sum(not d.neutral_found and d.aligned_re is None for d in data)
    if missing:
        out += (f"; at {missing} of {len(data)} points no eigenvector is the translation of "
                f"the profile (none has a cosine above {NEUTRAL_ALIGN:g} with the shifted "
                "profile: the profile is under-resolved, or strong pinning mixes the "
                "translation with other modes), so the stability there counts every "
                "eigenvalue")
    pin = max(d.neutral_re for d in data)
    if pin > 1e-8:
        out += (f"; the translation eigenvalue (zero on a continuous ring) is up to "
                f"{pin:.2g} in size, because the nodes or grid points break the symmetry, "
                "and is left out of the stability")
    pins = _translation_pins(traced)
    kept = [d.aligned_re for d in data if not d.neutral_found and d.aligned_re is not None]
    up = sum(a > 0 for a in kept)
    if up:
        where = (" from " + ", ".join(f"{param} = {pv:.4g}" for pv in pins)) if pins else ""
        out += (f"; at {up} of {len(data)} points{where} the translation eigenvalue is "
                f"positive and larger than {NEUTRAL_TOL:g}: the state is pinned to the "
                "lattice unstably and slides along it to the other lattice family, so "
                "those points are unstable, which is not a bifurcation of the branch")
    if len(kept) > up:
        out += (f"; at {len(kept) - up} of {len(data)} points the translation eigenvalue "
                f"is below {-NEUTRAL_TOL:g}: the lattice pins the state stably")
    return out


def _twisted_points(problem: Problem, opts: ContinuationOptions) -> list[UserPoint]:
    """The twisted branch at the user values, from its exact spectrum."""
    out = []
    for a in opts.events.user_values:
        lam, _ = twisted_spectrum(problem, opts.param, a, opts.newton.tol)
        mr = float(np.max(lam.real))
        out.append(UserPoint(0, float(a), 0.0, mr < 0, None, None, mr))
    return out


def _unique_points(points: list[UserPoint]) -> list[UserPoint]:
    """Sorted by branch and value, one per (branch, value, r): crossings at a shared end
    point of two segments appear twice."""
    out = sorted(points, key=lambda u: (u.branch, u.value))
    uniq: list[UserPoint] = []
    for u in out:
        if not uniq or (u.branch, u.value) != (uniq[-1].branch, uniq[-1].value) \
                or abs(u.r - uniq[-1].r) > 1e-8:
            uniq.append(u)
    return uniq


def continuation(problem: Problem, algorithm: ContinuationAlgorithm,
                 options: ContinuationOptions | None = None, *,
                 progress: ProgressArg = None) -> Branches:
    """Continue the twisted state and the branch bifurcating at its first instability.

    Parameters
    ----------
    problem : Problem
        The model (on a circulant graph for the KM); its value of ``options.param`` is
        replaced by ``options.start``.
    algorithm : ContinuationAlgorithm
        How the bifurcating branches are followed, e.g.
        :class:`~twistkit.continuation.palc.PseudoArclength` ``()``.
    options : ContinuationOptions, optional
        Parameter, range, step control, Newton, events and switching (default
        ``ContinuationOptions()``).
    progress : callable or ProgressLike, optional
        Receives ``(done, total)`` after every point of a bifurcating branch: ``total`` is
        ``max_steps`` per branch that may be followed, and a branch that ends early counts
        in full (:func:`twistkit.progress.report`).

    Returns
    -------
    Branches
        Branch 0 is the twisted state; branch 1 (if any) the one switched onto.  Newton
        failures end a branch with status ``SOLVER_FAILED`` and a message; nothing raises
        for them.

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.continuation import EventOptions, PseudoArclength
    >>> prob = tk.ContinuumProblem(tk.Params(q=2, kappa=0.4, b3=0.5), modes=32)
    >>> opts = ContinuationOptions(start=0.6, stop=0.45, events=EventOptions(at=(0.5,)))
    >>> res = continuation(prob, PseudoArclength(), opts)
    >>> [b.kind for b in res.branches], res.events[0].kind
    (['twisted', 'modulated'], 'pitchfork')
    """
    opts = options or ContinuationOptions()
    problem = _check_problem(problem, opts)
    steps = _Steps(progress, opts)
    with _blas_limit(opts.blas_threads):
        result = _continuation(problem, algorithm, opts, steps)
    steps.finish()
    return result


def _blas_limit(threads: int | None) -> contextlib.AbstractContextManager:
    """``threadpoolctl.threadpool_limits`` for BLAS, or a no-op without it / for ``None``."""
    if threads is None:
        return contextlib.nullcontext()
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # optional at run time: only speed depends on it
        return contextlib.nullcontext()
    return threadpool_limits(limits=threads, user_api="blas")


def _add(result: Branches, points: list[UserPoint], followed: FollowedBranch,
         events: list[Event]) -> None:
    index = len(result.branches)
    result.branches.append(followed.branch)
    result.events.extend(events)
    points.extend(followed.scan.points)
    if followed.branch.message:
        result.messages.append(f"branch {index}: {followed.branch.message}")


def _secondary(result: Branches, points: list[UserPoint], first: FollowedBranch,
               algorithm: ContinuationAlgorithm, opts: ContinuationOptions,
               steps: _Steps | None = None) -> None:
    """Switch at the first branch point of ``first`` and trace the secondary branch."""
    bp = first.scan.branch_points[0]
    event = bp.event
    if first.equations.linalg.matrix_free:
        result.messages.append("the secondary switch needs the null space of a dense "
                               "Jacobian: not made on the matrix-free path")
        return
    assert bp.x is not None and bp.tangent is not None
    got = switch_secondary(first.equations, opts.step.ds, opts.newton,
                           StartPoint(bp.x, event.value, bp.tangent))
    if got is None:
        result.messages.append(f"no secondary branch found at the branch point "
                               f"{opts.param} = {event.value:.6g}")
        return
    followed = _trace(got, algorithm, first.analysis, opts, len(result.branches),
                      secondary=True, steps=steps)
    # the branch point switched at is on the new branch too: reported once, on the first
    tol = 10 * opts.events.locate_tol
    events = [e for e in followed.scan.events
              if e.kind != "branch-point" or abs(e.value - event.value) > tol]
    _add(result, points, followed, events)


def _continuation(problem: Problem, algorithm: ContinuationAlgorithm,
                  opts: ContinuationOptions, steps: _Steps | None = None) -> Branches:
    sw = opts.switching
    result = Branches(parameter=opts.param, model=problem.describe().get("model", ""),
                      params={**problem.params.to_dict(), "modes_or_n": problem.n,
                              "lattice": sw.lattice,
                              "linear_algebra": linear_algebra_for(opts.linear_algebra,
                                                                   problem.n).name})
    result.branches.append(twisted_branch(problem, opts))
    points = _twisted_points(problem, opts)
    ev = first_instability(problem, opts)
    if ev is not None:
        result.events.append(ev)
    if ev is not None and sw.switch:
        first: FollowedBranch | None = None
        for lattice in sw.families:
            fopts = dataclasses.replace(opts, switching=dataclasses.replace(sw, lattice=lattice))
            start = switch_branch(problem, fopts, ev)
            if start is None:
                result.messages.append(f"branch switching at {opts.param} = {ev.value:.6g} "
                                       "did not converge")
                continue
            followed = _trace(start, algorithm, PointAnalysis(start.equations), fopts,
                              len(result.branches), steps=steps)
            br = followed.branch
            if len(sw.families) > 1:
                br.message = f"lattice family: {lattice}; " + br.message
                if lattice == "midpoint" and br.kind == "modulated":
                    br.kind = "modulated-midpoint"
            _add(result, points, followed, followed.scan.events)
            if first is None:
                first = followed
            if br.kind == "oscillating":
                break  # a rotating wave: the other centre is the same orbit, phase-shifted
        if sw.secondary and first is not None and first.scan.branch_points:
            _secondary(result, points, first, algorithm, opts, steps)
    result.points = _unique_points(points)
    return result
