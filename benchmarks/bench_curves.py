"""Speed of curves of events in a second parameter (``twistkit continue --curve``).

* ``km-fold``: a fold curve of the KM (q = 1, kappa = 0.4, b1 in [0, 0.6]) in b3 from 0,
  50 points, at ``--n`` nodes (default 1000): the time of the curve itself (after its start,
  the one-parameter run at b3 = 0 that locates the first fold) and of the whole call;
* ``cl-curve``: the CL's (q = 1, kappa = 0.4, 64 modes) pitchfork curve in b3 with its
  degenerate point and the fold curve started there, the whole call;
* per-point cost: the fold curve's seconds per point against the one-parameter
  continuation's seconds per point of the same model (the run at the curve's start).

Usage::

    python benchmarks/bench_curves.py [--n 1000] [--json FILE]

Timings are wall-clock on whatever machine runs it (noisy under load).
"""

from __future__ import annotations

import argparse
import json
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

OPTS = ContinuationOptions(start=0.0, stop=0.6)


def km_fold(n: int, points: int = 50) -> dict:
    prob = tk.KuramotoProblem(tk.Params(n=n, q=1, kappa=0.4, b1=0.0, b3=0.0), backend="numpy")
    t0 = time.perf_counter()
    one = _continuation(prob, PseudoArclength(), OPTS)
    t_one = time.perf_counter() - t0
    one_points = sum(len(b) for b in one.branches[1:])
    step = StepControl(ds=0.004, ds_max=0.008, max_steps=points - 1)
    t0 = time.perf_counter()
    res = curve_continuation(prob, EventCurves(), OPTS,
                             CurveOptions("fold", "b3", 0.0, 0.6, step=step))
    total = time.perf_counter() - t0
    curve_s = total - t_one
    got = len(res.curves[0])
    return {"n": n, "points": got, "total_s": total, "curve_s": curve_s,
            "curve_s_per_point": curve_s / max(got - 1, 1),
            "one_parameter_s": t_one, "one_parameter_points": one_points,
            "one_parameter_s_per_point": t_one / max(one_points, 1)}


def cl_curve(modes: int = 64) -> dict:
    prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4, b1=0.0, b3=0.0), modes=modes)
    t0 = time.perf_counter()
    res = curve_continuation(prob, EventCurves(), OPTS, CurveOptions("pitchfork", "b3", 0.0, 1.0))
    total = time.perf_counter() - t0
    return {"modes": modes, "total_s": total, "curves": [(c.kind, len(c)) for c in res.curves],
            "codim2": [p.kind for p in res.codim2]}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    out = {"km_fold": km_fold(args.n), "cl_curve": cl_curve()}
    text = json.dumps(out, indent=2)
    print(text)
    if args.json:
        Path(args.json).write_text(text)


if __name__ == "__main__":
    main()
