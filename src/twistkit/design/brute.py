"""The brute-force search :func:`~twistkit.design.design` is checked against: every point of
a ``grid x grid`` lattice in ``(b1, b3)`` is evaluated, then in every column ``b3`` the
admissible boundary is refined by ``grid`` more gains between its last inadmissible and its
first admissible ``b1`` (so about ``2 grid^2`` points in all).

A point is admissible when the twisted state meets the linear requirements there (the
exact formulas, evaluated directly) or, with ``r_max``, when the bifurcating branch of its
``b3`` solved exactly at its ``b1`` (user points of one continuation per ``b3``) is stable
with ``r <= r_max`` and decay rate ``>= margin``.  Each lattice point counts as one model
evaluation (the continuation's own steps between them are not counted).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from twistkit.continuation import (
    ContinuationOptions,
    EventOptions,
    PseudoArclength,
    StepControl,
    continuation,
)
from twistkit.design.intervals import STABLE_EPS
from twistkit.design.linear import TwistedLinear
from twistkit.design.modulated import START_ABOVE, continued_problem
from twistkit.design.requirements import DesignProblem, Objective, Requirements
from twistkit.design.solve import DesignOptions, critical_gain

__all__ = ["BruteForce", "brute_force"]


@dataclass(frozen=True)
class BruteForce:
    """The best lattice point: ``feasible``, the gains, the objective and the lattice
    points evaluated."""

    feasible: bool
    b1: float | None
    b3: float | None
    objective: float | None
    evaluations: int


def _twisted_ok(lin: TwistedLinear, req: Requirements, b1: float) -> bool:
    alpha = req.margin if req.margin is not None else STABLE_EPS
    if -lin.abscissa(b1) < alpha:
        return False
    if req.delay_max is not None and lin.critical_delay(b1) < req.delay_max:
        return False
    if req.noise is not None and not lin.msd(b1, req.noise.noise) <= req.noise.rms_max ** 2:
        return False
    return True


def _modulated_ok(problem: DesignProblem, req: Requirements, b1c: float, b3: float,
                  b1s: np.ndarray) -> np.ndarray:
    """Admissible on the bifurcating branch of ``b3`` at each ``b1`` of ``b1s``."""
    assert req.r_max is not None
    ok = np.zeros(b1s.size, bool)
    below = b1s[(b1s < b1c) & (b1s >= max(0.0, b1c - 1.0))]
    if below.size == 0 or req.delay_max is not None or req.noise is not None:
        return ok
    start = max(b1c, 0.0) + START_ABOVE
    stop = float(min(below.min(), start - 1e-3))
    opts = ContinuationOptions(param="b1", start=start, stop=stop, r_max=2 * req.r_max + 0.1,
                               step=StepControl(ds=min(0.01, start - stop),
                                                max_steps=400),
                               events=EventOptions(at=tuple(float(b) for b in below),
                                                   detectors=()))
    res = continuation(continued_problem(problem, start, b3), PseudoArclength(), opts)
    alpha = req.margin if req.margin is not None else 0.0
    good = {u.value for u in res.points
            if u.branch >= 1 and u.stable and u.r <= req.r_max and -u.max_re >= alpha}
    for i, b in enumerate(b1s):
        ok[i] = float(b) in good
    return ok


def _lattice(problem: DesignProblem, req: Requirements, obj: Objective, lin: TwistedLinear,
             b1s: np.ndarray, b3s: np.ndarray) -> tuple[np.ndarray, int]:
    """Objective on the lattice (``inf`` where inadmissible) and the points evaluated."""
    tw = np.array([_twisted_ok(lin, req, float(b)) for b in b1s])
    val = np.full((b1s.size, b3s.size), math.inf)
    b1c = critical_gain(problem) if req.r_max is not None else math.nan
    for j, b3 in enumerate(b3s):
        ok = tw.copy()
        if req.r_max is not None and b1c > 0:
            ok |= _modulated_ok(problem, req, b1c, float(b3), b1s)
        val[ok, j] = b1s[ok] + obj.w * b3
    return val, b1s.size * b3s.size


def brute_force(problem: DesignProblem, requirements: Requirements,
                objective: Objective | None = None, options: DesignOptions | None = None,
                grid: int = 41) -> BruteForce:
    """The brute-force optimum of ``b1 + w b3`` (module docstring), for comparison.

    Examples
    --------
    >>> import twistkit as tk
    >>> bf = brute_force(DesignProblem(tk.Params(n=40, q=2, kappa=0.4)),
    ...                  Requirements(margin=0.1), grid=11)
    >>> bf.feasible, bf.evaluations
    (True, 242)
    """
    obj = objective or Objective()
    opts = options or DesignOptions()
    req = requirements
    lin = TwistedLinear(problem.params, problem.graph, problem.cl, req.controlled,
                        opts.control_seed)
    top1 = req.b1_max if req.b1_max is not None else opts.b1_search
    top3 = req.b3_max if req.b3_max is not None else opts.b3_search
    b1s, b3s = np.linspace(0.0, top1, grid), np.linspace(0.0, top3, grid)
    val, count = _lattice(problem, req, obj, lin, b1s, b3s)
    if not np.isfinite(val).any():
        return BruteForce(False, None, None, None, count)
    best = (math.inf, math.nan, math.nan)
    for j, b3 in enumerate(b3s):
        col = val[:, j]
        if not np.isfinite(col).any():
            continue
        i = int(np.argmin(col))
        best = min(best, (float(col[i]), float(b1s[i]), float(b3)))
        if i == 0:
            continue
        # refine the column's boundary between its last inadmissible and first admissible b1
        f1 = np.linspace(b1s[i - 1], b1s[i], grid)
        fine, more = _lattice(problem, req, obj, lin, f1, np.array([b3]))
        count += more
        k = int(np.argmin(fine[:, 0]))
        if np.isfinite(fine[k, 0]):
            best = min(best, (float(fine[k, 0]), float(f1[k]), float(b3)))
    return BruteForce(True, best[1], best[2], best[0], count)
