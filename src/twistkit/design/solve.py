"""``design(problem, requirements, objective, options)``: the least control that meets the
requirements, with a certificate.

The method, exact where it can be:

1. The linear requirements of the twisted state (stability, margin, delay, noise) depend on
   ``b1`` alone (``b3`` drops out of the linearisation at ``v = 0``): each admits a union of
   ``b1`` intervals whose ends are roots of the exact formulas
   (:mod:`~twistkit.design.intervals`).  Their intersection is the twisted route; its
   least ``b1`` at ``b3 = 0`` minimises ``b1 + w b3`` there.
2. With ``r_max``, gains below the critical one are admitted when the bifurcating branch is
   stable with ``r <= r_max``: for each ``b3`` the least such ``b1`` comes from one
   continuation (:func:`~twistkit.design.modulated.modulated_bound`); ``b1(b3) + w b3`` is
   minimised over ``b3`` by a scan and SciPy's bounded Brent search (derivative-free).
3. With ``basin_min``, the optimum is checked by sequential sampling
   (:func:`~twistkit.design.basin.sequential_basin`); if it fails, ``b1`` is raised by
   bisection inside the admitted interval until the basin is large enough.
4. With the ``effort`` objective, the control effort along the transient (one simulation
   per evaluation) is minimised over the admitted ``b1`` interval by the bounded Brent
   search.

Every model evaluation (spectrum, branch point, basin sample, simulation) is counted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import minimize_scalar

from twistkit.design.basin import BasinDecision, sequential_basin
from twistkit.design.intervals import conflicts, intersect, linear_sets
from twistkit.design.linear import Counter, TwistedLinear
from twistkit.design.modulated import ModulatedBound, branch_point, modulated_bound
from twistkit.design.requirements import DesignProblem, Objective, Requirements
from twistkit.design.result import DesignResult, RequirementValue
from twistkit.errors import ParameterError
from twistkit.progress import ProgressArg, check_progress, report
from twistkit.theory.spectrum import critical_b1, finite_n_critical_b1

__all__ = ["DesignOptions", "design", "critical_gain"]


@dataclass(frozen=True)
class DesignOptions:
    """How far and how finely the design searches (validated on construction).

    Parameters
    ----------
    b1_search, b3_search : float
        Upper ends of the searched gains when ``b1_max`` / ``b3_max`` are not given.
    b3_scan : int
        Cubic gains scanned before the bounded search (``>= 3``).
    b3_xtol : float
        Tolerance of the bounded search in ``b3``, relative to its range.
    control_seed : int
        Seed of ``fraction:p`` control sets.
    basin_steps : int
        Bisection steps in ``b1`` when the basin is too small at the optimum.
    effort_xtol : float
        Tolerance in ``b1`` of the effort search.

    Examples
    --------
    >>> DesignOptions().b3_scan
    5
    """

    b1_search: float = 4.0
    b3_search: float = 2.0
    b3_scan: int = 5
    b3_xtol: float = 1e-3
    control_seed: int = 0
    basin_steps: int = 6
    effort_xtol: float = 1e-3

    def __post_init__(self) -> None:
        for name in ("b1_search", "b3_search", "b3_xtol", "effort_xtol"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ParameterError(name, v, f"{name} > 0")
        for name, low in (("b3_scan", 3), ("control_seed", 0), ("basin_steps", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise ParameterError(name, v, f"an integer {name} >= {low}")


def critical_gain(problem: DesignProblem) -> float:
    """The critical gain of the twisted state with every node controlled (finite n or CL).

    Examples
    --------
    >>> import twistkit as tk
    >>> round(critical_gain(DesignProblem(tk.Params(n=40, q=2, kappa=0.4))), 6)
    0.522168
    """
    p = problem.params
    if problem.cl:
        return float(critical_b1(p.q, p.kappa, p.sigma)[0])
    return float(finite_n_critical_b1(p.n, p.q, p.kappa, p.sigma, problem.graph)[0])


@dataclass
class _Candidate:
    state: str
    b1: float
    b3: float
    objective: float
    interval: tuple[float, float]
    branch: ModulatedBound | None = None


def _modulated_candidates(problem: DesignProblem, req: Requirements, obj: Objective,
                          opts: DesignOptions, counter: Counter, top: float,
                          curve: list[tuple[float, float | None]]) -> _Candidate | None:
    """The best candidate below the critical gain (method step 2), or ``None``."""
    assert req.r_max is not None
    b1c = critical_gain(problem)
    if b1c <= 0:
        return None
    b3_top = req.b3_max if req.b3_max is not None else opts.b3_search
    cache: dict[float, ModulatedBound] = {}

    def bound(b3: float) -> ModulatedBound:
        key = round(float(b3), 14)
        if key not in cache:
            assert req.r_max is not None
            mb = modulated_bound(problem, b1c, key, req.r_max, req.margin, counter)
            if mb.b1 is not None and mb.b1 > top:
                mb = replace(mb, b1=None)
            cache[key] = mb
            curve.append((key, mb.b1))
        return cache[key]

    penalty = b1c + top + obj.w * b3_top + 1.0

    def f(b3: float) -> float:
        mb = bound(b3)
        return obj.value(mb.b1, b3) if mb.b1 is not None else penalty + b3

    grid = np.linspace(0.0, b3_top, opts.b3_scan) if b3_top > 0 else np.zeros(1)
    vals = [f(float(b)) for b in grid]
    j = int(np.argmin(vals))
    if vals[j] >= penalty:
        return None
    if 0 < j < grid.size - 1 and obj.w > 0:
        lo, hi = float(grid[max(j - 1, 0)]), float(grid[min(j + 1, grid.size - 1)])
        res = minimize_scalar(f, bounds=(lo, hi), method="bounded",
                              options={"xatol": opts.b3_xtol * b3_top, "maxiter": 12})
        cands = [float(res.x), float(grid[j])]
    else:
        cands = [float(grid[j])]
    b3 = min(cands, key=f)
    mb = bound(b3)
    if mb.b1 is None:
        return None
    return _Candidate(mb.kind or "modulated", float(mb.b1), b3, f(b3), (float(mb.b1), b1c), mb)


def _effort_search(problem: DesignProblem, lin: TwistedLinear, obj: Objective,
                   opts: DesignOptions, interval: tuple[float, float], controlled: str,
                   counter: Counter) -> tuple[float, float]:
    """``(b1, effort)`` minimising the control effort over ``interval`` (method step 4)."""
    from twistkit.design.simulation import control_effort

    def f(b1: float) -> float:
        counter.add("simulation")
        return control_effort(problem, b1, 0.0, controlled, obj.init, obj.t_end,
                              opts.control_seed)

    lo, hi = interval
    if hi - lo <= opts.effort_xtol:
        return lo, f(lo)
    res = minimize_scalar(f, bounds=(lo, hi), method="bounded",
                          options={"xatol": opts.effort_xtol, "maxiter": 30})
    best = min([(float(res.x), float(res.fun)), (lo, f(lo))], key=lambda t: t[1])
    return best


def _basin_search(problem: DesignProblem, req: Requirements, cand: _Candidate,
                  opts: DesignOptions, counter: Counter
                  ) -> tuple[_Candidate | None, BasinDecision, float]:
    """The least ``b1`` of the candidate's interval whose basin is large enough."""
    assert req.basin is not None
    state = "twisted" if cand.state == "twisted" else cand.state

    def decide(b1: float) -> BasinDecision:
        assert req.basin is not None
        return sequential_basin(problem, b1, cand.b3, req.basin, state, counter)

    dec = decide(cand.b1)
    if dec.met:
        return cand, dec, cand.b1
    lo, hi = cand.b1, cand.interval[1]
    top = decide(hi)
    if not top.met:
        return None, top, hi
    best = top
    for _ in range(opts.basin_steps):
        mid = 0.5 * (lo + hi)
        d = decide(mid)
        if d.met:
            hi, best = mid, d
        else:
            lo = mid
    return replace(cand, b1=hi, objective=cand.objective + (hi - cand.b1)), best, hi


def _requirement_values(req: Requirements, lin: TwistedLinear, cand: _Candidate,
                        basin: BasinDecision | None, cert: dict) -> list[RequirementValue]:
    out: list[RequirementValue] = []
    rate = -cert["spectral_abscissa"]
    if req.margin is not None:
        out.append(RequirementValue("margin", rate, req.margin, rate - req.margin))
    if req.r_max is not None:
        r = cert.get("r", 0.0)
        out.append(RequirementValue("r_max", r, req.r_max, req.r_max - r))
    if req.delay_max is not None:
        tc = cert["critical_delay"]
        out.append(RequirementValue("delay_max", tc, req.delay_max,
                                    None if tc is None else tc - req.delay_max))
    if req.noise is not None:
        rms = cert["predicted_rms"]
        out.append(RequirementValue("rms_max", rms, req.noise.rms_max,
                                    None if rms is None else req.noise.rms_max - rms))
    if req.basin is not None and basin is not None:
        out.append(RequirementValue("basin_min", basin.lo, req.basin.p_min,
                                    basin.lo - req.basin.p_min))
    if req.b1_max is not None:
        out.append(RequirementValue("b1_max", cand.b1, req.b1_max, req.b1_max - cand.b1))
    if req.b3_max is not None:
        out.append(RequirementValue("b3_max", cand.b3, req.b3_max, req.b3_max - cand.b3))
    return out


def _certificate(problem: DesignProblem, req: Requirements, lin: TwistedLinear,
                 cand: _Candidate, counter: Counter) -> dict:
    cert: dict = {"state": cand.state}
    if cand.state == "twisted":
        cert["spectral_abscissa"] = lin.abscissa(cand.b1)
        if req.delay_max is not None:
            tc = lin.critical_delay(cand.b1)
            cert["critical_delay"] = tc if math.isfinite(tc) else None
        if req.noise is not None:
            msd = lin.msd(cand.b1, req.noise.noise)
            cert["predicted_rms"] = math.sqrt(msd) if math.isfinite(msd) else None
        if req.r_max is not None:
            cert["r"] = 0.0
        return cert
    assert req.r_max is not None and cand.branch is not None
    b1c = critical_gain(problem)
    exact = branch_point(problem, b1c, cand.b1, cand.b3, req.r_max, counter)
    if exact is None:
        r, max_re = cand.branch.r, cand.branch.max_re
    else:
        r, max_re = exact[0], exact[1]
    cert["spectral_abscissa"] = float(max_re) if max_re is not None else math.nan
    cert["r"] = float(r) if r is not None else math.nan
    cert["critical_gain"] = b1c
    return cert


def _fixed(problem: DesignProblem, req: Requirements, obj: Objective, opts: DesignOptions,
           controlled: str, counter: Counter) -> DesignResult:
    """The design for one control set."""
    lin = TwistedLinear(problem.params, problem.graph, problem.cl, controlled,
                        opts.control_seed, counter)
    top = req.b1_max if req.b1_max is not None else opts.b1_search
    sets = linear_sets(lin, req, top)
    admitted = intersect(sets)
    boundaries: dict = {"b1_range": [0.0, top],
                        "b3_range": [0.0, req.b3_max if req.b3_max is not None
                                     else opts.b3_search],
                        "sets": {s.label: [list(iv) for iv in s.intervals] for s in sets},
                        "admitted": [list(iv) for iv in admitted]}
    cands: list[_Candidate] = []
    if admitted:
        lo, hi = admitted[0]
        if obj.kind == "effort":
            b1, eff = _effort_search(problem, lin, obj, opts, (lo, hi), controlled, counter)
            cands.append(_Candidate("twisted", b1, 0.0, eff, (lo, hi)))
        else:
            cands.append(_Candidate("twisted", lo, 0.0, obj.value(lo, 0.0), (lo, hi)))
    notes: list[str] = []
    if req.r_max is not None:
        if controlled.strip() != "all":
            raise ParameterError("controlled", controlled,
                                 "all with r_max (the branches are continued with every "
                                 "node controlled)")
        if obj.kind == "effort":
            raise ParameterError("objective", "effort", "b1+w*b3 with r_max")
        if req.delay_max is not None or req.noise is not None:
            notes.append("below the critical gain the delay and noise requirements are not "
                         "certified: only the twisted state is considered")
        else:
            curve: list[tuple[float, float | None]] = []
            mod = _modulated_candidates(problem, req, obj, opts, counter, top, curve)
            boundaries["r_max"] = sorted(curve, key=lambda c: c[0])
            boundaries["critical_gain"] = critical_gain(problem)
            if mod is not None:
                cands.append(mod)
    if not cands:
        conf = conflicts(sets) if not admitted else []
        if req.r_max is not None:
            conf.append(f"r-max {req.r_max:g}: no stable state of amplitude r <= "
                        f"{req.r_max:g} below the critical gain {critical_gain(problem):.4g}"
                        " for the b3 searched")
        return DesignResult(False, None, None, controlled, None, None, obj.kind,
                            conflicts=conf + notes, evaluations=dict(counter.counts),
                            boundaries=boundaries, problem=problem.label)
    best = min(cands, key=lambda c: c.objective)
    basin = None
    if req.basin is not None:
        found, basin, where = _basin_search(problem, req, best, opts, counter)
        if found is None:
            conf = [f"basin-min {req.basin.p_min:g} from {req.basin.init}: the fraction "
                    f"is in [{basin.lo:.3g}, {basin.hi:.3g}] at b1 = {where:.4g}, the "
                    f"largest gain of the {best.state} state's admitted range"]
            return DesignResult(False, None, None, controlled, None, None, obj.kind,
                                conflicts=conf, evaluations=dict(counter.counts),
                                boundaries=boundaries, problem=problem.label)
        best = found
    cert = _certificate(problem, req, lin, best, counter)
    if basin is not None:
        cert["basin"] = basin.to_dict()
    values = _requirement_values(req, lin, best, basin, cert)
    boundaries["optimum"] = [best.b1, best.b3]
    res = DesignResult(True, best.b1, best.b3, controlled, best.state, best.objective,
                       obj.kind, values, cert, dict(counter.counts), notes, boundaries,
                       problem=problem.label)
    return res


def _control_candidates(problem: DesignProblem, kind: str) -> list[str]:
    """The control sets tried by ``min_controlled``, fewest nodes first."""
    n = problem.params.n
    if kind == "every":
        return [f"every:{m}" for m in range(n // 2, 1, -1) if n % m == 0] + ["all"]
    return [f"fraction:{k / n:.12g}" for k in range(1, n + 1)]


def design(problem: DesignProblem, requirements: Requirements,
           objective: Objective | None = None, options: DesignOptions | None = None, *,
           progress: ProgressArg = None) -> DesignResult:
    """The least control that meets ``requirements``, with its certificate (module docstring).

    Parameters
    ----------
    problem : DesignProblem
    requirements : Requirements
    objective : Objective, optional
        Default ``b1 + b3``.
    options : DesignOptions, optional
    progress : callable or ProgressLike, optional
        Receives ``(done, total)`` control sets tried (one without ``min_controlled``).

    Returns
    -------
    DesignResult
        ``feasible = False`` with the conflicts when no gain meets the requirements.

    Examples
    --------
    >>> import twistkit as tk
    >>> prob = DesignProblem(tk.Params(n=40, q=2, kappa=0.4))
    >>> res = design(prob, Requirements(margin=0.1))
    >>> res.feasible, round(res.b1, 6), res.b3
    (True, 0.622168, 0.0)
    """
    obj = objective or Objective()
    opts = options or DesignOptions()
    counter = Counter()
    prog = check_progress(progress)
    if requirements.min_controlled is None:
        report(prog, 0, 1)
        res = _fixed(problem, requirements, obj, opts, requirements.controlled, counter)
        report(prog, 1, 1)
        return res
    if problem.cl:
        raise ParameterError("min_controlled", requirements.min_controlled,
                             "a finite n (the CL controls every point)")
    names = _control_candidates(problem, requirements.min_controlled)
    report(prog, 0, len(names))
    last: DesignResult | None = None
    if requirements.min_controlled == "fraction":
        # the smallest count k of a seeded random set: bisection, assuming more nodes help
        lo, hi = -1, len(names) - 1
        best = _fixed(problem, requirements, obj, opts, names[hi], counter)
        if not best.feasible:
            best.evaluations = dict(counter.counts)
            return best
        steps = 0
        while hi - lo > 1:
            mid = (lo + hi) // 2
            got = _fixed(problem, requirements, obj, opts, names[mid], counter)
            steps += 1
            report(prog, steps, len(names))
            if got.feasible:
                hi, best = mid, got
            else:
                lo = mid
        best.evaluations = dict(counter.counts)
        report(prog, len(names), len(names))
        return best
    for i, name in enumerate(names):
        got = _fixed(problem, requirements, obj, opts, name, counter)
        report(prog, i + 1, len(names))
        if got.feasible:
            got.evaluations = dict(counter.counts)
            report(prog, len(names), len(names))
            return got
        last = got
    assert last is not None
    last.evaluations = dict(counter.counts)
    return last
