"""Below the critical gain: the stable modulated or oscillating state of amplitude ``r``,
from the branch continued from the twisted state's first instability.

For a fixed cubic gain ``b3``, :func:`modulated_bound` continues the twisted state in
``b1`` downward from just above its critical gain (:func:`twistkit.continuation.continuation`),
switches onto the bifurcating branch and returns the smallest ``b1`` at which that branch
is stable with ``r <= r_max`` (and decay rate ``>= margin``): between two traced points the
boundary is interpolated (``r^2`` linearly in ``b1``, as near a pitchfork; the largest real
part linearly).  :func:`branch_point` solves the branch exactly at one ``b1`` (a user point
of a second run) for the certificate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from twistkit.continuation import (
    Branches,
    ContinuationOptions,
    EventOptions,
    PseudoArclength,
    StepControl,
    continuation,
)
from twistkit.design.linear import Counter
from twistkit.design.requirements import DesignProblem
from twistkit.models.base import Problem

__all__ = ["ModulatedBound", "modulated_bound", "branch_point", "continued_problem",
           "START_ABOVE", "SPAN_BELOW"]

#: How far above the critical gain the continuation starts.
START_ABOVE = 1e-3
#: How far below the critical gain the branch may be followed (at most).
SPAN_BELOW = 1.0


@dataclass(frozen=True)
class ModulatedBound:
    """The smallest admissible ``b1`` on the bifurcating branch at one ``b3``.

    ``b1`` is ``None`` when no stable point of the branch meets the bounds (a subcritical
    branch); ``kind`` is the branch's kind; ``r`` and ``max_re`` are interpolated there.
    """

    b3: float
    b1: float | None
    r: float | None
    max_re: float | None
    kind: str | None


def continued_problem(problem: DesignProblem, b1: float, b3: float) -> Problem:
    """The model whose branches are continued: the KM on its ring or the CL."""
    import dataclasses

    from twistkit.models.continuum import ContinuumProblem
    from twistkit.models.network import KuramotoProblem

    p = dataclasses.replace(problem.params, b1=b1, b3=b3)
    if problem.cl:
        return ContinuumProblem(p, modes=problem.modes, backend="numpy")
    return KuramotoProblem(p, problem.graph, backend="numpy")


def _run(problem: DesignProblem, b1c: float, b3: float, r_max: float, counter: Counter,
         at: tuple[float, ...] = ()) -> Branches:
    start = max(b1c, 0.0) + START_ABOVE
    stop = max(0.0, b1c - SPAN_BELOW)
    ds = min(0.02, abs(start - stop))
    opts = ContinuationOptions(
        param="b1", start=start, stop=stop, r_max=1.25 * r_max + 0.05,
        step=StepControl(ds=ds, ds_max=max(ds, min(0.05, abs(start - stop))), max_steps=80),
        events=EventOptions(at=at, detectors=()),
    )
    res = continuation(continued_problem(problem, start, b3), PseudoArclength(), opts)
    counter.add("spectrum")  # the twisted branch: one spectrum at v = 0
    counter.add("branch point", sum(len(b.values) for b in res.branches[1:]) + len(at))
    return res


def _cross(x0: float, x1: float, f0: float, f1: float) -> float:
    """Where the linear interpolant of ``f`` from ``(x0, f0)`` to ``(x1, f1)`` is zero."""
    return x0 if f0 == f1 else x0 + (x1 - x0) * f0 / (f0 - f1)


def modulated_bound(problem: DesignProblem, b1c: float, b3: float, r_max: float,
                    margin: float | None, counter: Counter) -> ModulatedBound:
    """Smallest ``b1 < b1c`` at which the bifurcating branch of gain ``b3`` is stable with
    ``r <= r_max`` and decay rate ``>= margin`` (module docstring).

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.theory import finite_n_critical_b1
    >>> prob = DesignProblem(tk.Params(n=40, q=2, kappa=0.4))
    >>> b1c = finite_n_critical_b1(40, 2, 0.4, 0.0)[0]
    >>> mb = modulated_bound(prob, b1c, 0.5, 0.2, None, Counter())
    >>> mb.kind, mb.b1 < b1c, abs(mb.r - 0.2) < 1e-9
    ('modulated', True, True)
    """
    res = _run(problem, b1c, b3, r_max, counter)
    alpha = 0.0 if margin is None else float(margin)
    best: ModulatedBound = ModulatedBound(b3, None, None, None, None)
    for br in res.branches[1:]:
        b = np.asarray(br.values, float)
        r = np.asarray(br.r, float)
        mr = np.asarray(br.max_re, float)
        ok = br.stable & (r <= r_max) & (-mr >= alpha) & (b <= b1c)
        for i in np.flatnonzero(ok):
            cand = (float(b[i]), float(r[i]), float(mr[i]))
            j = i + 1
            if j < b.size and not ok[j] and b[j] < b[i]:
                # the boundary between i (admissible) and j: the first bound to fail
                t_r = _cross(b[i], b[j], r[i] ** 2 - r_max ** 2, r[j] ** 2 - r_max ** 2) \
                    if r[j] > r_max else -math.inf
                t_m = _cross(b[i], b[j], mr[i] + alpha, mr[j] + alpha) \
                    if (-mr[j] < alpha or not br.stable[j]) else -math.inf
                edge = max(t_r, t_m)
                if math.isfinite(edge) and b[j] <= edge <= b[i]:
                    s = (b[i] - edge) / (b[i] - b[j]) if b[i] != b[j] else 0.0
                    rr = math.sqrt(max((1 - s) * r[i] ** 2 + s * r[j] ** 2, 0.0))
                    cand = (float(edge), rr, float((1 - s) * mr[i] + s * mr[j]))
            if best.b1 is None or cand[0] < best.b1:
                best = ModulatedBound(b3, cand[0], cand[1], cand[2], br.kind)
    return best


def branch_point(problem: DesignProblem, b1c: float, b1: float, b3: float, r_max: float,
                 counter: Counter) -> tuple[float, float, str] | None:
    """``(r, max_re, kind)`` of the bifurcating branch solved exactly at ``b1`` (``None``
    if no branch reaches it)."""
    res = _run(problem, b1c, b3, r_max, counter, at=(float(b1),))
    pts = [u for u in res.points if u.branch >= 1 and abs(u.value - b1) < 1e-12]
    if not pts:
        return None
    u = min(pts, key=lambda u: u.r)
    return float(u.r), float(u.max_re), res.branches[u.branch].kind
