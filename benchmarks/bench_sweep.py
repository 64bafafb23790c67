"""Sweep throughput with 2 workers against 1 (the ratio is measured in one run).

Run ``python benchmarks/bench_sweep.py [--points 8] [--n 400] [--t-end 200]``, or call
:func:`twistkit.bench.sweep.bench_sweep` (``twistkit benchmark`` does).  The same sweep (a ``b1``
axis of the KM, each point run to its steady state) is run on an embedded LocalCluster with
1 and with 2 single-threaded worker processes, each in a fresh store; the wall time includes
starting the cluster.  The ideal ratio on a machine with two free cores is 2.  The output also
has the fixed ``long`` and ``short`` cases (``--cases``; ``--quick`` for fewer points).
"""

from __future__ import annotations

import argparse
import json
import sys

from twistkit.bench.sweep import bench_sweep


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--points", type=int, default=8)
    p.add_argument("--n", type=int, default=400)
    p.add_argument("--t-end", type=float, default=200.0)
    p.add_argument("--repeats", type=int, default=1)
    p.add_argument("--quick", action="store_true", help="fewer points (about 30 s in all)")
    p.add_argument("--cases", default="long,short",
                   help="fixed cases to add: long (points >= 1 s), short (<= 0.05 s); '' for none")
    args = p.parse_args(argv)
    cases = tuple(c for c in args.cases.split(",") if c)
    res = bench_sweep(args.points, args.n, args.t_end, repeats=args.repeats, quick=args.quick,
                      cases=cases)
    sys.stdout.write(json.dumps(res, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
