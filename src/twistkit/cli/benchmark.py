"""``twistkit benchmark``: measure twistkit against its baselines in one run."""

from __future__ import annotations

import argparse

from twistkit.cli.base import CliError, output_args, progress_args, progress_bar
from twistkit.cli.common import print_json
from twistkit.expressions import parse_expr, parse_int


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "benchmark",
        help="time the kernels, the paper's run and memory against the baselines",
        description="Measure, side by side in one run: (a) ns per oscillator per rhs "
        "evaluation (numpy and numba, ring and complete), (b) the paper's run against a plain "
        "NumPy + SciPy implementation, (c) the uncontrolled problem against the kuramoto "
        "package (if installed), (d) reproduce wall times (--with-reproduce), (e) sweep "
        "throughput (1 against 2 workers, long and short points), (f) peak memory per "
        "oscillator and wall time of a large ring run (n = 1e7, t = 100 unless --quick), (g) "
        "the hard case (sigma = pi/3) warm and as one CLI call against NumPy + SciPy, (h) the "
        "cold start, (i) the memory bandwidth and the floor it puts under the ring rhs, (j) the "
        "CLI's per-call cost (a tiny simulate against import numpy, numba), (k) with --peers "
        "the ODE, delayed and noisy cases against JiTCODE, JiTCDDE, JiTCSDE and diffrax; then "
        "each performance goal with its target and whether it holds.",
    )
    p.add_argument("--quick", action="store_true", help="smaller sizes; about a minute")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--rhs-max-n", default=None, help="largest n of item (a)")
    p.add_argument("--scale-n", default=None, help="n of the memory run (f)")
    p.add_argument("--scale-t", default=None, help="t_end of the memory run (f)")
    p.add_argument("--with-reproduce", action="store_true",
                   help="also time twistkit reproduce (default and --full; minutes)")
    p.add_argument("--no-kuramoto", action="store_true", help="skip item (c)")
    p.add_argument("--no-cold-start", action="store_true",
                   help="skip item (h), the first simulate with an empty numba cache")
    p.add_argument("--peers", action="store_true",
                   help="also run item (k) against JiTCODE, JiTCDDE, JiTCSDE and diffrax "
                   "(pip install twistkit[peers]; without them the item says it was skipped)")
    p.add_argument("--only", default=None, metavar="continuation-scaling",
                   help="run one item alone: continuation-scaling (matrix-free continuation: "
                   "cost per Newton iteration and per step for n = 1e3 .. 1e6 with the "
                   "fitted exponents, the branch of the paper's fig. 5 (a4) at n = 1e5 with its "
                   "peak memory, "
                   "and the n = 1000 panel against twistkit bifurcation; --quick: n <= 1e5)")
    p.add_argument("--markdown", default=None, help="write the tables to FILE.md")
    p.add_argument("--plot", default=None, help="write the log-log rhs plot to FILE.png")
    progress_args(p)
    p.set_defaults(func=run)
    output_args(p, plot="file")


def run(args: argparse.Namespace) -> int:
    from twistkit.bench.benchmark import run_benchmarks
    from twistkit.bench.report import write_report

    if args.markdown is not None and not args.markdown.endswith(".md"):
        raise CliError(f"--markdown: {args.markdown!r} must end with .md")
    if args.plot is not None and not args.plot.endswith(".png"):
        raise CliError(f"--plot: {args.plot!r} must end with .png")
    rhs_max_n = None if args.rhs_max_n is None else parse_int(
        args.rhs_max_n, "rhs_max_n", "an integer rhs_max_n >= 1000")
    scale_n = None if args.scale_n is None else parse_int(
        args.scale_n, "scale_n", "an integer scale_n >= 1000")
    scale_t = None if args.scale_t is None else parse_expr(args.scale_t, "scale_t")
    if args.only is not None:
        return _only(args)
    with progress_bar(args, "benchmark", "items") as bar:
        res = run_benchmarks(args.quick, rhs_max_n=rhs_max_n, scale_n=scale_n,
                             scale_t=scale_t,
                             extra=tuple(x for x, on in (("reproduce", args.with_reproduce),
                                                         ("peers", args.peers)) if on),
                             kuramoto=not args.no_kuramoto, cold_start=not args.no_cold_start,
                             progress=bar)
    text = write_report(res, args.markdown, args.plot)
    if args.json:
        print_json(res)
    else:
        print(text)
    return 0


def _only(args: argparse.Namespace) -> int:
    """``--only ITEM``: one item, its JSON or a few lines of text."""
    from twistkit.errors import ParameterError

    if args.only != "continuation-scaling":
        raise ParameterError("only", args.only, "continuation-scaling")
    from twistkit.bench.continuation_scaling import bench_continuation_scaling

    ns = (1000, 10_000, 100_000) if args.quick else (1000, 10_000, 100_000, 1_000_000)
    res = bench_continuation_scaling(ns, branch_n=10_000 if args.quick else 100_000,
                                     panel=not args.quick)
    if args.json:
        print_json(res)
        return 0
    for r in res["rows"]:
        print(f"n = {r['n']:>8d}: Newton iteration {r['newton_s_per_iteration']:.3g} s "
              f"(CPU {r['newton_cpu_s_per_iteration']:.3g} s), step {r['step_s']:.3g} s "
              f"(CPU {r['step_cpu_s']:.3g} s), load {r['load_before']}")
    print(f"exponents (CPU): Newton iteration {res['exponent_newton']:.3f}, "
          f"step {res['exponent_step']:.3f}")
    br = res.get("branch")
    if br and "wall_s" in br:
        print(f"fig:5a4 branch at n = {br['n']}: {br['wall_s']:.1f} s (CPU {br['cpu_s']:.1f} "
              f"s), peak RSS {br['peak_rss_mb']:.0f} MB, {br['user_points']} user points")
    pan = res.get("panel")
    if pan and pan.get("speedup"):
        print(f"n = 1000 panel: continuation {pan['continuation']['wall_s']:.2f} s, "
              f"bifurcation {pan['bifurcation']['wall_s']:.2f} s, "
              f"speed-up {pan['speedup']:.2f}")
    return 0
