"""Benchmark: the paper's run (t = 1000, DOP853) with the O(n) coupling against a dense one.

Both runs integrate the same equations (eq. (1) in the target's frame) with the same
integrator and tolerances from the same initial state; the only difference is the coupling
operator: :class:`twistkit.graphs.RingCoupling` (prefix-sum window, O(n)) against
:class:`twistkit.graphs.DenseCoupling` (the n x n weight matrix, O(n^2)).  Both are timed in the
same process, so the ratio is meaningful even on a loaded machine.

Usage::

    python benchmarks/bench_core.py [--n 1000,4000] [--t-end 1000] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import numpy as np  # noqa: E402

from twistkit import DenseCoupling, Params, RunSettings, make_graph, simulate  # noqa: E402


def bench(n: int, t_end: float) -> dict:
    p = Params(n=n, q=2, kappa=0.4, sigma=0.0, b1=0.55, b3=0.5)
    s = RunSettings(t_end=t_end, save_every=max(1.0, t_end / 1000))
    fast_graph = make_graph("ring", n, p.kappa)
    dense_graph = DenseCoupling(fast_graph.dense(), circulant=True)
    out = {"n": n, "t_end": t_end}
    results = {}
    for name, graph in (("fast", fast_graph), ("dense", dense_graph)):
        t0 = time.perf_counter()
        res = simulate(p, s, graph=graph)
        out[f"{name}_s"] = time.perf_counter() - t0
        out[f"{name}_nfev"] = res.solution.nfev
        results[name] = res
    out["ratio"] = out["dense_s"] / out["fast_s"]
    out["max_abs_diff"] = float(np.max(np.abs(results["fast"].v - results["dense"].v)))
    out["max_deviation"] = results["fast"].summary()["max_deviation"]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", default="1000,4000")
    ap.add_argument("--t-end", type=float, default=1000.0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    rows = [bench(int(n), args.t_end) for n in args.n.split(",")]
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        print(f"{'n':>6} {'fast s':>9} {'dense s':>9} {'ratio':>8} {'nfev':>6} {'|diff|':>9}")
        for r in rows:
            print(f"{r['n']:>6} {r['fast_s']:9.3f} {r['dense_s']:9.3f} {r['ratio']:8.1f} "
                  f"{r['fast_nfev']:>6} {r['max_abs_diff']:9.2e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
