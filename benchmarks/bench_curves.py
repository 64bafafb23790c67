"""Speed of curves of events in a second parameter (``twistkit continue --curve``).

* ``km-fold``: a fold curve of the KM (q = 1, kappa = 0.4, b1 in [0, 0.6]) in b3 from 0,
  50 points, at ``--n`` nodes (default 1000): the time of the curve itself (``curve_s``:
  after its start, ``start_s``, the one-parameter run at b3 = 0 that locates the first
  fold) and of the whole call (``total_s``, with its CPU seconds ``total_cpu_s``);
* ``cl-curve``: the CL's (q = 1, kappa = 0.4, 64 modes) pitchfork curve in b3 with its
  degenerate point and the fold curve started there, the whole call;
* per-point cost: the fold curve's seconds per point against the one-parameter
  continuation's seconds per point of the same model (the run at the curve's start);
* ``map-agreement`` (with ``--agreement``): the CL's (q = 1, kappa = 0.4, 32 modes) map in
  (b1, b3) over ``[0, 0.5] x [0, 1]`` against simulations at every point of a
  ``--grid`` x ``--grid`` grid (:func:`~twistkit.continuation.maps.brute_force_regions`):
  the share of points that agree and each mismatch with its distance to the nearest curve
  in grid cells.

Each timing is the median of ``--repeat`` runs (default 3), with the load average
(``os.getloadavg()``) before and after.

Usage::

    python benchmarks/bench_curves.py [--n 1000] [--repeat 3] [--agreement] [--grid 21]
                                      [--json FILE]

Timings are wall-clock on whatever machine runs it (noisy under load).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import twistkit as tk  # noqa: E402
from twistkit.continuation import ContinuationOptions, PseudoArclength, StepControl  # noqa: E402
from twistkit.continuation import continuation as _continuation  # noqa: E402
from twistkit.continuation.curves import (  # noqa: E402
    CurveOptions,
    EventCurves,
    curve_continuation,
)
from twistkit.continuation.maps import (  # noqa: E402
    MapOptions,
    brute_force_regions,
    stability_map,
    sweep_agreement,
)

OPTS = ContinuationOptions(start=0.0, stop=0.6)


def km_fold(n: int, points: int = 50) -> dict:
    """The fold curve's own time: the whole call less its start (``_fold_start``, the
    one-parameter run at b3 = 0 and the fold located there, timed inside the call)."""
    from twistkit.continuation import curves as _curves

    prob = tk.KuramotoProblem(tk.Params(n=n, q=1, kappa=0.4, b1=0.0, b3=0.0), backend="numpy")
    t0 = time.perf_counter()
    one = _continuation(prob, PseudoArclength(), OPTS)
    t_one = time.perf_counter() - t0
    one_points = sum(len(b) for b in one.branches[1:]) + len(one.branches[0])
    branch_points = sum(len(b) for b in one.branches[1:])
    step = StepControl(ds=0.004, ds_max=0.008, max_steps=points - 1)
    start_s = []
    inner = _curves._fold_start

    def timed(*args, **kw):
        t = time.perf_counter()
        try:
            return inner(*args, **kw)
        finally:
            start_s.append(time.perf_counter() - t)

    _curves._fold_start = timed
    try:
        t0, c0 = time.perf_counter(), time.process_time()
        res = curve_continuation(prob, EventCurves(), OPTS,
                                 CurveOptions("fold", "b3", 0.0, 0.6, step=step))
        total, cpu = time.perf_counter() - t0, time.process_time() - c0
    finally:
        _curves._fold_start = inner
    curve_s = total - sum(start_s)
    got = len(res.curves[0])
    return {"n": n, "points": got, "total_s": total, "total_cpu_s": cpu,
            "start_s": sum(start_s), "curve_s": curve_s,
            "curve_s_per_point": curve_s / max(got - 1, 1),
            "one_parameter_s": t_one, "one_parameter_points": one_points,
            "one_parameter_branch_points": branch_points,
            "one_parameter_s_per_point": t_one / max(one_points, 1)}


def cl_curve(modes: int = 64) -> dict:
    prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4, b1=0.0, b3=0.0), modes=modes)
    t0 = time.perf_counter()
    res = curve_continuation(prob, EventCurves(), OPTS, CurveOptions("pitchfork", "b3", 0.0, 1.0))
    total = time.perf_counter() - t0
    return {"modes": modes, "total_s": total, "curves": [(c.kind, len(c)) for c in res.curves],
            "codim2": [p.kind for p in res.codim2]}


def median_of(fn, repeat: int) -> dict:
    """``fn()`` ``repeat`` times: the median of each timing (keys ending in ``_s``), the
    other entries of the last run, every run's timings and the load average round them."""
    load0 = os.getloadavg()
    runs = [fn() for _ in range(repeat)]
    out = dict(runs[-1])
    for key in [k for k in out if k.endswith("_s") or k.endswith("_per_point")]:
        out[key] = statistics.median(r[key] for r in runs)
    out["runs"] = [{k: r[k] for k in r if k.endswith("_s")} for r in runs]
    out["loadavg_before"], out["loadavg_after"] = list(load0), list(os.getloadavg())
    out["repeat"] = repeat
    return out


def map_agreement(grid: int, modes: int = 32) -> dict:
    prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4, b1=0.0, b3=0.0), modes=modes)
    t0 = time.perf_counter()
    m = stability_map(prob, MapOptions(("b1", 0.0, 0.5), ("b3", 0.0, 1.0), grid))
    t_map = time.perf_counter() - t0
    t0 = time.perf_counter()
    sweep = brute_force_regions(prob, m.xs, "b3", m.ys)
    t_sweep = time.perf_counter() - t0
    got = sweep_agreement(m, sweep)
    dist = [mm["distance"] for mm in got["mismatches"]]
    return {"modes": modes, "grid": grid, **got, "map_s": t_map, "sweep_s": t_sweep,
            "max_mismatch_distance": max(dist) if dist else None,
            "all_within_one_cell": all(d <= 1.0 for d in dist)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--agreement", action="store_true")
    ap.add_argument("--grid", type=int, default=21)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    out = {"km_fold": median_of(lambda: km_fold(args.n), args.repeat),
           "cl_curve": median_of(cl_curve, args.repeat)}
    km = out["km_fold"]
    km["curve_vs_one_parameter_per_point"] = (km["curve_s_per_point"]
                                              / km["one_parameter_s_per_point"])
    if args.agreement:
        out["map_agreement"] = map_agreement(args.grid)
    text = json.dumps(out, indent=2)
    print(text)
    if args.json:
        Path(args.json).write_text(text)


if __name__ == "__main__":
    main()
