"""Curves of codimension-one events in a second parameter.

``curve_continuation(problem, algorithm, options, curve)`` follows one kind of event of a
one-parameter run (parameter ``options.param``, here ``b1``) as a second parameter
``curve.param2`` goes from ``curve.start2`` to ``curve.stop2``:

* ``pitchfork`` / ``hopf``: the twisted state's stability boundary.  At the twisted state
  the linearisation is circulant and block-diagonal in the Fourier modes (each mode ``l`` is
  its own block of the ring's symmetry: the critical eigenvector lies in that fixed
  subspace), so the minimally augmented system of the crossing of mode ``l`` is the scalar
  equation ``Re lambda_l(b1; p2) = 0`` of the exact spectrum
  (:class:`~.crossing.TwistedCrossing`), followed by pseudo-arclength in
  ``(b1, p2)``.  Where another mode becomes critical first (a corner of the boundary) the
  curve ends in a ``mode-interaction`` point (:mod:`.codim2`) and goes on with that mode.
* ``fold``: the folds of the bifurcating branch, pseudo-arclength on the minimally
  augmented system ``(G, g) = 0`` of :class:`~.locate.FoldSystem` in ``(x, b1, p2)``,
  started from the fold located exactly (:func:`~.locate.locate_fold`) on the one-parameter
  branch at ``start2``; ``cusp`` points where the curve turns in ``p2``.
* ``hopf`` in ``delay``: the twisted state's Hopf curve ``tau_c(b1)`` of the delay
  characteristic equation ``lambda = a_l - b1 exp(-lambda tau)``
  (:func:`~twistkit.theory.robustness.delay.critical_delay`), mode by mode; where the
  crossing mode changes, a ``hopf-hopf`` point.

The result is a :class:`~.curve_results.Curves`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize as sopt

from twistkit.continuation.base import NewtonOptions, StartPoint, StepControl, finite_option
from twistkit.continuation.crossing import ModelFamily, TwistedCrossing, problem_at, step_span
from twistkit.continuation.curve_results import Codim2Point, Curve, CurvePoint, Curves
from twistkit.continuation.foldcurve import trace_fold_curve
from twistkit.continuation.locate import FoldSystem, locate_fold
from twistkit.continuation.options import ContinuationOptions
from twistkit.continuation.palc import PseudoArclength
from twistkit.continuation.problem import check_parameter
from twistkit.continuation.twisted import twisted_offset, twisted_spectrum
from twistkit.errors import ParameterError
from twistkit.models.base import Problem

__all__ = ["CurveOptions", "EventCurves", "curve_continuation", "CURVE_KINDS",
           "SECOND_PARAMETERS", "problem_at", "TwistedCrossing"]

#: Kinds of codimension-one curve.
CURVE_KINDS = ("pitchfork", "hopf", "fold", "branch-point")
#: Second parameters of a curve (``kappa`` only for the CL; ``delay`` for Hopf curves).
SECOND_PARAMETERS = ("b3", "sigma", "kappa", "delay")
#: Newton tolerance of the twisted-state curves (a scalar equation, residual = b1 error).
TWISTED_TOL = 1e-13


@dataclass(frozen=True)
class CurveOptions:
    """What curve to follow (validated on construction).

    Parameters
    ----------
    kind : {"pitchfork", "hopf", "fold", "branch-point"}
        The event followed.
    param2 : {"b3", "sigma", "kappa", "delay"}
        The second parameter.
    start2, stop2 : float
        Its range; ``start2`` is where the curve starts (b3 >= 0, sigma in
        ``(-pi/2, pi/2)``, kappa in ``(0, 1/2]``, delay >= 0).
    at2 : tuple of float
        Second-parameter values where the curve is solved exactly (within the range).
    step : StepControl
        Arclength step along the curve.
    branches : bool
        Also run the one-parameter continuation at ``start2`` and keep it as the result's
        ``base`` (a fold curve needs it to start in any case).
    folds : bool
        Start the fold curve of the bifurcating branch at each degenerate-pitchfork and
        Bautin point found (default ``True``).

    Examples
    --------
    >>> CurveOptions(kind="fold", param2="b3", start2=0.0, stop2=0.3, at2=(0.2, 0.1)).at2
    (0.1, 0.2)
    """

    kind: str = "fold"
    param2: str = "b3"
    start2: float = 0.0
    stop2: float = 0.5
    at2: tuple[float, ...] = ()
    step: StepControl = field(default_factory=lambda: StepControl(ds=0.01, max_steps=300))
    branches: bool = False
    folds: bool = True

    def __post_init__(self) -> None:
        if self.kind not in CURVE_KINDS:
            raise ParameterError("curve", self.kind, "one of " + ", ".join(CURVE_KINDS))
        if self.param2 not in SECOND_PARAMETERS:
            raise ParameterError("param2", self.param2, "one of " + ", ".join(SECOND_PARAMETERS))
        a = finite_option("start2", self.start2, "a finite number")
        b = finite_option("stop2", self.stop2, f"a finite number != start2 ({a:g})")
        if a == b:
            raise ParameterError("stop2", self.stop2, f"a finite number != start2 ({a:g})",
                                 "equal to start2")
        ranges = {"b3": (0.0, 1e4, "[0, 1e4]"), "delay": (0.0, 1e4, "[0, 1e4]"),
                  "sigma": (-math.pi / 2, math.pi / 2, "(-pi/2, pi/2)"),
                  "kappa": (0.0, 0.5, "(0, 1/2]")}
        lo, hi, text = ranges[self.param2]
        for name, v in (("start2", a), ("stop2", b)):
            open_lo = self.param2 in ("sigma", "kappa")
            bad = v < lo or v > hi or (open_lo and v == lo) or (self.param2 == "sigma"
                                                               and v == hi)
            if bad:
                raise ParameterError(name, v, f"values of {self.param2} in {text}")
        at2 = tuple(sorted(finite_option("at2", v, "finite values") for v in self.at2))
        for v in at2:
            if not min(a, b) <= v <= max(a, b):
                raise ParameterError("at2", v, f"values in [{min(a, b):g}, {max(a, b):g}]")
        if not isinstance(self.step, StepControl):
            raise ParameterError("step", type(self.step).__name__, "a StepControl")
        object.__setattr__(self, "start2", a)
        object.__setattr__(self, "stop2", b)
        object.__setattr__(self, "at2", at2)

    @property
    def bounds2(self) -> tuple[float, float]:
        return min(self.start2, self.stop2), max(self.start2, self.stop2)


class _Range:
    """Stop criterion of a curve: the second parameter leaves its range; calls ``hook``."""

    def __init__(self, curve: CurveOptions, hook=None,
                 bounds: tuple[float, float] | None = None):
        self.lo, self.hi = curve.bounds2 if bounds is None else bounds
        self.hook = hook

    def check(self, x: np.ndarray, p: float) -> str | None:
        if self.hook is not None:
            why = self.hook(x, p)
            if why:
                return why
        span = self.hi - self.lo
        if not self.lo - 1e-12 * span <= p <= self.hi + 1e-12 * span:
            return "left the range"
        return None


# ------------------------------------------------------------------ twisted-state curves
def _check_twisted_zero(problem: Problem) -> None:
    if twisted_offset(problem, "b1", max(problem.params.b1, 1e-3)) != 0.0:
        raise ParameterError("target", problem.params.target,
                             "the network's own target (the twisted state v = 0)",
                             "the twisted state lags it: its curves depend on b3 too")


def _twisted_curves(problem: Problem, algorithm: PseudoArclength, curve: CurveOptions,
                    out: Curves) -> None:
    """The twisted state's stability boundary in ``(b1, p2)`` (module docstring)."""
    _check_twisted_zero(problem)
    p2 = curve.start2
    eq0 = TwistedCrossing(problem, curve.param2, 1)
    lam, modes = twisted_spectrum(problem_at(problem, curve.param2, p2), "b1", 0.0)
    l = np.minimum(modes, problem.n - modes)
    lam = np.where(l == 0, -np.inf, lam.real) + 1j * lam.imag
    i = int(np.argmax(lam.real))
    mode = int(l[i])
    kind = "hopf" if abs(lam[i].imag) > 1e-12 else "pitchfork"
    if kind != curve.kind:
        raise ParameterError("curve", curve.kind, f"{kind} (the twisted state's first "
                             f"instability at {curve.param2} = {p2:g})",
                             "no such event at the start")
    newton = NewtonOptions(tol=TWISTED_TOL, maxiter=20)
    sign = 1.0 if curve.stop2 > curve.start2 else -1.0
    for _ in range(16):  # one segment per critical mode
        eq = TwistedCrossing(problem, curve.param2, mode)
        b1 = eq.critical(p2)
        rivals: list[tuple[float, int]] = []

        def corner(x: np.ndarray, p: float, eq=eq, rivals=rivals) -> str | None:
            r, k = eq.rival(p)
            if r > float(x[0]) + 1e-12:
                rivals.append((p, k))
                return "mode interaction"
            return None

        trace = algorithm.trace(eq, StartPoint(np.array([b1]), p2, np.array([0.0, sign])),
                                curve.step, newton, _Range(curve, corner))
        pts = [(float(t.x[0]), float(t.p)) for t in trace.points]
        lo, hi = curve.bounds2
        end = None
        if rivals:
            pa, pb = pts[-2][1], pts[-1][1]
            k = rivals[-1][1]
            f = lambda s, eq=eq, k=k: eq.critical(s) - eq.critical(s, k)  # noqa: E731
            end = float(sopt.brentq(f, pa, pb, xtol=1e-15, rtol=1e-15))
        elif not lo <= pts[-1][1] <= hi:
            end = curve.stop2
        if end is not None:
            pts = [pt for pt in pts if (pt[1] - end) * sign < 0] + [(eq.critical(end), end)]
        index = len(out.curves)
        kind_here = "hopf" if abs(eq.eigenvalue(pts[-1][0], pts[-1][1]).imag) > 1e-12 \
            else curve.kind
        out.curves.append(Curve(curve.kind if index == 0 else kind_here, "b1", curve.param2,
                                np.array([a for a, _ in pts]), np.array([b for _, b in pts]),
                                mode))
        for a in curve.at2:
            if min(pts[0][1], pts[-1][1]) <= a <= max(pts[0][1], pts[-1][1]):
                out.points2.append(CurvePoint(index, eq.critical(a), float(a)))
        if not rivals or end is None:
            return
        k = rivals[-1][1]
        out.codim2.append(Codim2Point(_corner_kind(eq, end, mode, k), index,
                                      eq.critical(end), end, [mode, k]))
        mode, p2 = k, end
        if (curve.stop2 - p2) * sign <= 0:
            return
    del eq0


def _corner_kind(eq: TwistedCrossing, p2: float, mode: int, other: int) -> str:
    """Two modes critical at once: ``mode-interaction`` (two real crossings),
    ``hopf-hopf`` (two pairs) or ``zero-hopf`` (a pair and a real eigenvalue)."""
    pairs = sum(abs(eq.eigenvalue(0.0, p2, m).imag) > 1e-12 for m in (mode, other))
    return ("mode-interaction", "zero-hopf", "hopf-hopf")[pairs]


# ------------------------------------------------------------------ delay Hopf curve
def _delay_curves(problem: Problem, opts: ContinuationOptions, curve: CurveOptions,
                  out: Curves) -> None:
    """The twisted state's Hopf curve in ``(b1, tau)`` (module docstring)."""
    from twistkit.theory.robustness.delay import critical_delay

    if curve.kind != "hopf":
        raise ParameterError("curve", curve.kind, "hopf with --param2 delay",
                             "no such event of the delayed twisted state")
    _check_twisted_zero(problem)
    lam, modes = twisted_spectrum(problem, "b1", 0.0)
    # modes l and n - l (-l) are complex conjugates: the same critical delay, kept once
    half = problem.n // 2 + 1
    a, modes = np.asarray(lam)[:half], modes[:half]

    def tau_c(b1: float, mode: int | None = None) -> tuple[float, int]:
        th = critical_delay(a if mode is None else a[[mode]], b1)
        if th.tau_c is None or th.mode is None:
            return math.inf, -1
        return float(th.tau_c), int(th.mode if mode is None else mode)

    lo, hi = opts.bounds
    b1c = float(np.max(a.real[1:])) if a.size > 1 else 0.0
    lo = max(lo, b1c + 1e-9 * max(1.0, abs(b1c)))
    if lo >= hi:
        raise ParameterError("to", opts.stop, f"a range of b1 above the critical gain "
                             f"{b1c:.6g} (where the twisted state is stable without delay)")
    grid = np.linspace(lo, hi, max(2, curve.step.max_steps))
    got = [tau_c(b) for b in grid]
    lo2, hi2 = curve.bounds2
    seg: list[tuple[float, float]] = []
    mode = got[0][1]

    def close(seg: list[tuple[float, float]], mode: int) -> None:
        if len(seg) >= 2:
            idx = len(out.curves)
            l = int(min(modes[mode], problem.n - modes[mode]))
            out.curves.append(Curve("hopf", "b1", "delay", np.array([s[0] for s in seg]),
                                    np.array([s[1] for s in seg]), l))
            for t in curve.at2:
                taus = np.array([s[1] for s in seg])
                j = np.flatnonzero(np.diff(np.sign(taus - t)) != 0)
                if j.size:
                    b_lo, b_hi = seg[int(j[0])][0], seg[int(j[0]) + 1][0]
                    root = sopt.brentq(lambda b, t=t: tau_c(b, mode)[0] - t, b_lo, b_hi,
                                       xtol=1e-14)
                    out.points2.append(CurvePoint(idx, float(root), float(t)))

    for j, (b, (t, m)) in enumerate(zip(grid, got, strict=True)):
        if m != mode and m >= 0 and mode >= 0 and j > 0:
            f = lambda s, m=m, k=mode: tau_c(s, m)[0] - tau_c(s, k)[0]  # noqa: E731
            bb = float(sopt.brentq(f, grid[j - 1], b, xtol=1e-14))
            tt = tau_c(bb, mode)[0]
            seg.append((bb, tt))
            close(seg, mode)
            lm = [int(min(modes[k], problem.n - modes[k])) for k in (mode, m)]
            out.codim2.append(Codim2Point("hopf-hopf", len(out.curves) - 1, bb, tt, lm))
            seg = [(bb, tt)]
        mode = m
        if lo2 <= t <= hi2:
            seg.append((float(b), t))
    close(seg, mode)


# ------------------------------------------------------------------ fold curves
def _fold_start(problem: Problem, opts: ContinuationOptions, curve: CurveOptions,
                smallest: bool = False):
    """The fold of the one-parameter run at ``start2`` (its first, or with ``smallest`` the
    one of smallest ``r``), located exactly: ``(run, (family, system, x, b1, mode))``."""
    from twistkit.continuation.driver import continuation

    prob = problem_at(problem, curve.param2, curve.start2)
    res = continuation(prob, PseudoArclength(), opts)
    folds = [e for e in res.events if e.kind == "fold" and e.branch >= 1]
    if not folds:
        raise ParameterError("curve", curve.kind, "an event of the one-parameter run at "
                             f"{curve.param2} = {curve.start2:g} (found: "
                             + (", ".join(sorted({e.kind for e in res.events})) or "none")
                             + ")", "no fold at the start")
    ev = min(folds, key=lambda e: math.inf if e.r is None else e.r) if smallest else folds[0]
    br = res.branches[ev.branch]
    i = int(np.argmin(np.abs(br.values - ev.value)))
    c = 0.0 if br.speed is None else float(br.speed[i])
    family = ModelFamily(problem, curve.param2, int(br.mode or 1), opts.switching.lattice
                          if opts.switching.lattice != "both" else "node")
    x0 = np.append(br.states[i], c)
    j = min(i + 1, len(br) - 1)
    tangent = np.append(np.append(br.states[j] - br.states[max(i - 1, 0)], 0.0), 0.0)
    system = FoldSystem(family, tangent[:-1], tangent[:-1], curve.start2,
                        lambda p, h: step_span(curve.param2, p, h), family.reflection)
    got = locate_fold(system, x0, float(br.values[i]), opts.newton, tangent=tangent)
    if not got.converged:
        raise ParameterError("curve", curve.kind, "a fold that Newton locates",
                             f"the fold at b1 = {ev.value:.6g} could not be located")
    return res, (family, system, got.x, got.p, int(br.mode or 1))


def _fold_curve(problem: Problem, algorithm: PseudoArclength, opts: ContinuationOptions,
                curve: CurveOptions, out: Curves, smallest: bool = False,
                bounds: tuple[float, float] | None = None) -> None:
    """Append the fold curve from the fold of the run at ``curve.start2`` (``smallest``: the
    fold of smallest ``r``), started towards ``curve.stop2`` and ended where the second
    parameter leaves ``bounds`` (default the curve's range)."""
    out.base, (family, system, x, b1, mode) = _fold_start(problem, opts, curve, smallest)
    sign = 1.0 if curve.stop2 > curve.start2 else -1.0
    y = np.append(x, b1)

    rng = _Range(curve, bounds=bounds)
    points, message = trace_fold_curve(system, y, curve.start2, sign, curve.step,
                                       opts.newton, rng.check)
    pts = [(t.y, float(t.p2), t.tangent) for t in points]
    lo, hi = rng.lo, rng.hi
    if len(pts) >= 2 and not lo <= pts[-1][1] <= hi:
        (ya, pa, _), (yb, pb, tb) = pts[-2], pts[-1]
        edge = hi if pb > hi else lo
        t = (edge - pa) / (pb - pa)
        got = _fold_at(system, (1 - t) * ya + t * yb, edge, opts.newton)
        pts[-1] = (got, edge, tb) if got is not None else pts[-1]
        if got is None:
            pts.pop()
    index = len(out.curves)
    states = np.array([p[0][:-2] for p in pts])
    out.curves.append(Curve("fold", "b1", curve.param2, np.array([p[0][-1] for p in pts]),
                            np.array([p[1] for p in pts]), mode, states=states))
    from twistkit.continuation.codim2 import locate_cusp

    for i in range(len(pts) - 1):
        if pts[i][2][-1] * pts[i + 1][2][-1] < 0:
            za, zb = (np.append(pts[k][0], pts[k][1]) for k in (i, i + 1))
            z = locate_cusp(system, za, zb, pts[i][2], opts.newton)
            if z is not None:  # else a turn in p2 without a cusp
                out.codim2.append(Codim2Point("cusp", index, float(z[-2]), float(z[-1]),
                                              None))
    from twistkit.continuation.codim2 import fold_curve_points

    def locate(guess: np.ndarray, p2: float) -> np.ndarray | None:
        return _fold_at(system, guess, p2, opts.newton)

    out.codim2.extend(fold_curve_points(system, [np.append(p[0], p[1]) for p in pts], index,
                                        locate))
    for a in curve.at2:
        for i in range(len(pts) - 1):
            (ya, pa, _), (yb, pb, _) = pts[i], pts[i + 1]
            if (pa - a) * (pb - a) <= 0 and pa != pb:
                t = (a - pa) / (pb - pa)
                got = _fold_at(system, (1 - t) * ya + t * yb, a, opts.newton)
                if got is not None:
                    out.points2.append(CurvePoint(index, float(got[-1]), float(a)))
    if message and message != "left the range":
        out.messages.append(f"fold curve: {message}")


def _fold_from_degenerate(problem: Problem, algorithm: PseudoArclength,
                          opts: ContinuationOptions, curve: CurveOptions, point: Codim2Point,
                          out: Curves) -> None:
    """The fold curve of the bifurcating branch born at a degenerate pitchfork or a Bautin
    point: started on the subcritical side (``g_3 > 0``, ``Re c_1 > 0``) a little off the
    point, followed to the end of the range there and back towards the point, where it
    ends (the fold merges with the pitchfork or Hopf curve)."""
    from twistkit.continuation.codim2 import cubic_coefficient, hopf_coefficient

    def criticality(prob: Problem, mode: int, b1: float) -> float:
        if point.kind == "bautin":
            return hopf_coefficient(prob, mode, b1).real
        return cubic_coefficient(prob, mode, b1)

    lo, hi = curve.bounds2
    delta = 0.02 * (hi - lo)
    mode = int((point.modes or [1])[0])
    sides = [s for s in (point.value2 + delta, point.value2 - delta) if lo <= s <= hi]
    if point.kind == "bautin":
        side = _small_fold_side(problem, opts, curve.param2, sides)
    else:
        side = next((s for s in sides if criticality(
            problem_at(problem, curve.param2, s), mode,
            TwistedCrossing(problem, curve.param2, mode).critical(s)) > 0), None)
    if side is None:
        return
    end = hi if side > point.value2 else lo
    parts: list[Curve] = []
    cusps: list[Codim2Point] = []
    for stop in (end, point.value2):
        if stop == side:
            continue
        sub = dataclasses.replace(curve, kind="fold", start2=side, stop2=stop, at2=(),
                                  branches=False)
        tmp = Curves(out.param, out.param2, out.model)
        try:
            _fold_curve(problem, algorithm, opts, sub, tmp, smallest=point.kind == "bautin",
                        bounds=(lo, hi) if stop == end else None)
        except ParameterError as err:
            out.messages.append(f"fold curve from the {point.kind} point at "
                                f"{curve.param2} = {point.value2:.6g}: {err}")
            return
        parts.append(tmp.curves[0])
        cusps.extend(p for p in tmp.codim2 if p.kind == "cusp" and not parts[1:])
    if not parts:
        return
    first = parts[0]
    vals, vals2 = first.values, first.values2
    if len(parts) == 2:
        # the way back passes the point onto the mirror image of the branch (-v): keep it
        # up to its closest approach (short of the point itself), then the point
        back = parts[1]
        near = np.abs(back.values2 - point.value2)
        near[near <= 1e-12 * (hi - lo)] = np.inf
        k = int(np.argmin(near))
        vals = np.concatenate([[point.value], back.values[k::-1], first.values[1:]])
        vals2 = np.concatenate([[point.value2], back.values2[k::-1], first.values2[1:]])
    out.curves.append(Curve("fold", out.param, out.param2, vals, vals2, mode))
    out.codim2.extend(dataclasses.replace(p, curve=len(out.curves) - 1) for p in cusps)
    out.messages.append(f"curve {len(out.curves) - 1}: the fold curve of the branch born at "
                        f"the {point.kind} point {curve.param2} = {point.value2:.6g}")


def _small_fold_side(problem: Problem, opts: ContinuationOptions, param2: str,
                     sides: list[float]) -> float | None:
    """Of the values ``sides`` of the second parameter next to a Bautin point, the one whose
    one-parameter run has the fold of smallest amplitude (the fold born at the point:
    which side it is on depends on the sign of the next, quintic, coefficient)."""
    from twistkit.continuation.driver import continuation

    best: tuple[float, float] | None = None
    for s in sides:
        res = continuation(problem_at(problem, param2, s), PseudoArclength(), opts)
        rs = [float(e.r) for e in res.events
              if e.kind == "fold" and e.branch >= 1 and e.r is not None]
        if rs and (best is None or min(rs) < best[0]):
            best = (min(rs), s)
    return None if best is None else best[1]


def _fold_at(system: FoldSystem, y: np.ndarray, p2: float, newton: NewtonOptions
             ) -> np.ndarray | None:
    """The fold at the second parameter ``p2`` from the guess ``y = (x, b1)``."""
    saved = system.p2
    system.p2 = float(p2)
    try:
        got = locate_fold(system, y[:-1], float(y[-1]), newton)
    finally:
        system.p2 = saved
    return np.append(got.x, got.p) if got.converged else None


# ------------------------------------------------------------------ the algorithm
def _blas_threads(threads: int | None):
    """``threadpoolctl.threadpool_limits`` for BLAS (as the one-parameter runs), or a
    no-op without it or for ``None``."""
    import contextlib

    if threads is None:
        return contextlib.nullcontext()
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - threadpoolctl ships with scikit-learn/scipy
        return contextlib.nullcontext()
    return threadpool_limits(limits=threads, user_api="blas")



@dataclass(frozen=True)
class EventCurves:
    """Continuation of curves of events in a second parameter (module docstring), with the
    pseudo-arclength ``corrector`` on the minimally augmented systems.

    Call :meth:`follow` with the problem, the one-parameter options (``param = "b1"``) and
    the :class:`CurveOptions` of the curve.

    Parameters
    ----------
    corrector : PseudoArclength
        The predictor-corrector that traces each curve (and the one-parameter runs a fold
        curve starts from); default settings unless given.

    Examples
    --------
    >>> import twistkit as tk
    >>> prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4), modes=32)
    >>> res = EventCurves().follow(prob, ContinuationOptions(start=0.0, stop=0.6),
    ...                            CurveOptions("pitchfork", "kappa", 0.4, 0.3))
    >>> from twistkit.theory.spectrum import critical_b1
    >>> cv = res.curves[0]
    >>> cv.mode, bool(abs(cv.values[-1] - critical_b1(1, 0.3, 0.0)[0]) < 1e-12)
    (1, True)
    """

    corrector: PseudoArclength = field(default_factory=PseudoArclength)

    def follow(self, problem: Problem, options: ContinuationOptions, curve: CurveOptions
               ) -> Curves:
        """The curves of ``curve.kind`` in ``(options.param, curve.param2)``, with
        ``options.blas_threads`` BLAS threads.

        Parameters
        ----------
        problem : Problem
            The model (a network or its continuum limit) at the start of the curve.
        options : ContinuationOptions
            The one-parameter run: ``param`` must be ``b1``; its range bounds a delay
            curve and a fold curve's starting branch.
        curve : CurveOptions
            The event, the second parameter and its range.

        Returns
        -------
        Curves
            The curves with their codimension-two points, the points at ``curve.at2`` and,
            for a fold curve or with ``curve.branches``, the one-parameter run as ``base``.

        Raises
        ------
        ParameterError
            For a first parameter other than ``b1``, a second parameter the model lacks, or
            a curve that cannot start there (e.g. a pitchfork where the twisted state's
            first instability at ``start2`` is a Hopf bifurcation).
        """
        with _blas_threads(options.blas_threads):
            return self._follow(problem, options, curve)

    def _follow(self, problem: Problem, options: ContinuationOptions, curve: CurveOptions
                ) -> Curves:
        if options.param != "b1":
            raise ParameterError("param", options.param, "b1 (the first parameter of a curve)")
        if curve.param2 not in ("delay",):
            try:
                check_parameter(problem, curve.param2)
            except ParameterError as err:
                raise ParameterError("param2", curve.param2, err.allowed, err.reason) from None
        out = Curves(param="b1", param2=curve.param2,
                     model=problem.describe().get("model", ""),
                     params={**problem.params.to_dict(), "modes_or_n": problem.n})
        if curve.param2 == "delay":
            _delay_curves(problem, options, curve, out)
        elif curve.kind in ("pitchfork", "hopf"):
            _twisted_curves(problem, self.corrector, curve, out)
        elif curve.kind == "fold":
            _fold_curve(problem, self.corrector, options, curve, out)
        else:
            from twistkit.continuation.bpcurve import branch_point_curve

            branch_point_curve(problem, self.corrector, options, curve, out)
        from twistkit.continuation.codim2 import (
            bautin_points,
            degenerate_points,
            frequency_zeros,
        )
        from twistkit.continuation.driver import continuation

        out.codim2.extend(degenerate_points(problem, out))
        out.codim2.extend(bautin_points(problem, out))
        bt, notes = frequency_zeros(problem, out)
        out.codim2.extend(bt)
        out.messages.extend(notes)
        starts = ("degenerate-pitchfork", "bautin") if curve.folds else ()
        for pt in [p for p in out.codim2 if p.kind in starts]:
            _fold_from_degenerate(problem, self.corrector, options, curve, pt, out)
        if curve.branches and out.base is None:
            prob = problem_at(problem, curve.param2, curve.start2)
            out.base = continuation(prob, self.corrector, options)
        return out


def curve_continuation(problem: Problem, algorithm: EventCurves, options: ContinuationOptions,
                       curve: CurveOptions) -> Curves:
    """``algorithm.follow(problem, options, curve)``: the curves of an event in a second
    parameter.

    Parameters
    ----------
    problem : Problem
        The model (a network or its continuum limit); the second parameter is varied
        from ``curve.start2``.
    algorithm : EventCurves
        The curve continuation, with its pseudo-arclength corrector.
    options : ContinuationOptions
        The one-parameter run in ``b1`` (``options.param`` must be ``b1``).
    curve : CurveOptions
        What to follow: ``pitchfork``, ``hopf`` or ``fold`` in ``b3``, ``sigma``, ``kappa``
        or ``delay``, from ``start2`` to ``stop2``.

    Returns
    -------
    Curves
        ``curves`` (first parameter ``values``, second ``values2``, critical ``mode``),
        ``codim2`` (mode interactions, cusps, degenerate pitchforks, ...), ``points2`` (the
        curves solved at ``curve.at2``) and ``messages``.

    Examples
    --------
    >>> import twistkit as tk
    >>> prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4, sigma=0.3), modes=32)
    >>> res = curve_continuation(prob, EventCurves(), ContinuationOptions(start=0.0, stop=0.6),
    ...                          CurveOptions("hopf", "sigma", 0.3, 0.6, at2=(0.5,)))
    >>> [c.kind for c in res.curves], len(res.points2)
    (['hopf'], 1)
    """
    return algorithm.follow(problem, options, curve)
