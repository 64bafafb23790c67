"""``twistkit basin``: basins of attraction of twisted states (uncontrolled or under feedback)."""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

from twistkit.cli.base import CliError, flag_names, output_args, progress_args, progress_bar
from twistkit.cli.common import (
    add_init_arg,
    add_strict_arg,
    finish_statuses,
    json_text,
    own_default,
    print_json,
)
from twistkit.errors import ParameterError
from twistkit.expressions import parse_expr, parse_int
from twistkit.params import Params


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "basin",
        help="basins of attraction of twisted states: fractions per winding number and kind",
        description="Draw random initial states, integrate each until its class stops "
        "changing, classify the final state (winding number; twisted, modulated, oscillating "
        "or other) and report the fraction of samples per class with Wilson 95%% intervals. "
        "With --b1 0 --b3 0 the model is the uncontrolled Kuramoto model on the "
        "floor(n kappa)-nearest-neighbour ring (--kappa 1/N for one neighbour per side). "
        "--grid runs one experiment per grid point on Dask (resumable with --out).",
    )
    g = p.add_argument_group("model")
    g.add_argument("--n", default="100", help="number of oscillators (" + own_default(
        "n", "100", "every one of the --samples states is integrated until it settles") + ")")
    g.add_argument("--q", default="1", help="twist of the target (default %(default)s)")
    g.add_argument("--kappa", default="0.4", help="neighbourhood size, floor(n kappa) "
                   "neighbours per side (default %(default)s; e.g. 1/100)")
    g.add_argument("--sigma", default="0", help="phase lag, e.g. pi/3 (default 0)")
    g.add_argument("--omega", default=None, help="natural frequency (default: eq. (26))")
    g.add_argument("--b1", default="0", help="linear feedback gain (default 0: uncontrolled)")
    g.add_argument("--b3", default="0", help="cubic feedback gain (default 0)")
    s = p.add_argument_group("sampling and classification")
    s.add_argument("--samples", default="1000", help="initial states (default %(default)s)")
    add_init_arg(s, default="uniform", extra=": a basin samples the whole torus of phases; "
                 "bare gaussian is gaussian:1")
    s.add_argument("--spread", default="1", help="factor s on the deviations of --init paper "
                   "and gaussian (default 1)")
    s.add_argument("--seed", default="0", help="seed; sample i uses default_rng([seed, i])")
    s.add_argument("--t-max", default="1e5", help="longest integration (default %(default)s)")
    s.add_argument("--t-segment", default="50",
                   help="first segment between classifications (default %(default)s; doubles)")
    s.add_argument("--tol-twisted", default="1e-2",
                   help="deviation below which a state is twisted (default %(default)s)")
    s.add_argument("--rtol", default="1e-8", help="integrator rtol (default %(default)s)")
    s.add_argument("--atol", default="1e-10", help="integrator atol (default %(default)s)")
    x = p.add_argument_group("execution and output")
    x.add_argument("--grid", action="append", default=None, metavar="NAME=SPEC",
                   help="NAME=START:STOP:COUNT or NAME=V1,V2,... with NAME one of b1 b3 "
                   "kappa sigma spread n q (repeatable); runs on Dask")
    x.add_argument("--workers", default=None, metavar="N", help="threads sharing the samples "
                   "(no grid) or workers of the embedded Dask cluster (grid); default: cores")
    x.add_argument("--task-threads", default="1", metavar="N",
                   help="threads per grid point (default 1)")
    x.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="existing Dask scheduler for --grid (default: embedded LocalCluster)")
    x.add_argument("--out", default=None, metavar="DIR", help="output directory (grid: "
                   "the resumable store; rerunning the same command resumes it)")
    x.add_argument("--plot", default=None, metavar="FILE", help="figure: winding "
                   "distribution (no grid) or the target's fraction against the grid")
    x.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    add_strict_arg(x)
    progress_args(p)
    p.set_defaults(func=run)
    output_args(p, out="dir", plot="file")
    flag_names(p, threads="--task-threads")


def _int(text: str, name: str) -> int:
    return parse_int(text, name, f"an integer {name}")


def _params(args: argparse.Namespace) -> Params:
    omega = {} if args.omega is None else {"omega": parse_expr(args.omega, "omega")}
    return Params(
        n=_int(args.n, "n"),
        q=args.q,
        kappa=parse_expr(args.kappa, "kappa"),
        sigma=parse_expr(args.sigma, "sigma"),
        b1=parse_expr(args.b1, "b1"),
        b3=parse_expr(args.b3, "b3"),
        **omega,
    )


def _options(args: argparse.Namespace):
    from twistkit.experiments.basin import BasinOptions, Classification, Sampling, Schedule
    from twistkit.solve import StepControl

    return BasinOptions(
        sampling=Sampling(samples=_int(args.samples, "samples"), init=args.init,
                          spread=parse_expr(args.spread, "spread"), seed=_int(args.seed, "seed")),
        schedule=Schedule(t_max=parse_expr(args.t_max, "t_max"),
                          t_segment=parse_expr(args.t_segment, "t_segment")),
        classification=Classification(tol_twisted=parse_expr(args.tol_twisted, "tol_twisted")),
        step=StepControl(rtol=parse_expr(args.rtol, "rtol"), atol=parse_expr(args.atol, "atol")),
    )


def _execution(args: argparse.Namespace):
    from twistkit.experiments.cluster import Execution

    workers = None if args.workers is None else _int(args.workers, "workers")
    threads = _int(args.task_threads, "task_threads")
    return Execution(scheduler=args.scheduler, workers=workers, threads=threads)


def run(args: argparse.Namespace) -> int:
    from twistkit.experiments import basin as bs
    from twistkit.experiments.cluster import default_workers
    from twistkit.viz import basin as viz_basin

    params = _params(args)
    options = _options(args)
    execution = _execution(args)
    out = None if args.out is None else Path(args.out)
    if args.plot is not None and Path(args.plot).suffix.lower() not in (".png", ".pdf", ".svg"):
        raise ParameterError("plot", args.plot, "a .png, .pdf or .svg file", "unsupported")
    t0 = time.perf_counter()
    if not args.grid:
        if args.scheduler is not None:
            raise CliError("--scheduler applies to --grid runs only")
        if out is not None and out.is_dir() and any(out.iterdir()) \
                and not (out / "basin.nc").exists():  # before any sample runs
            raise CliError(f"--out {str(out)!r} is a non-empty directory that is not a "
                           "basin output")
        # run_basin refuses bad input (check_basin) before it computes anything
        with progress_bar(args, "basin", "samples") as bar:
            res = bs.run_basin(params, options, workers=execution.workers or default_workers(),
                               progress=bar)
        _refuse_all_failed(res)
        summary = res.summary()
        if out is not None:
            res.save(out / "basin.nc")
            from twistkit.io import write_text_atomic

            write_text_atomic(out / "basin.json", json_text(summary, indent=2))
        if args.plot is not None:
            viz_basin.plot_winding_distribution(res, args.plot)
        if args.json:
            print_json(summary)
        else:
            _print(summary)
        return 0
    if out is None:
        raise ParameterError("out", None, "a directory (the store) with --grid", "missing")
    with progress_bar(args, "basin grid", "points") as bar:
        gres = bs.run_basin_grid(params, options, args.grid, out=out,
                                 execution=replace(execution, progress=bar))
    from twistkit.io import write_netcdf, write_text_atomic

    write_netcdf(gres.to_dataset(), out / "basin.nc")
    summary = {"grid": gres.summary(), **gres.stats, "wall_s": round(time.perf_counter() - t0, 3)}
    write_text_atomic(out / "basin-summary.json", json_text(summary, indent=2))
    if args.plot is not None:
        viz_basin.plot_target_fraction(gres, args.plot)
    if args.json:
        print_json(summary)
    else:
        for pt in summary["grid"]:
            vals = ", ".join(f"{k}={pt[k]:.4g}" for k in gres.names)
            tg = pt["target"]
            print(f"{vals}: target {tg['count']}/{pt['samples']} = {tg['fraction']:.3f} "
                  f"[{tg['ci'][0]:.3f}, {tg['ci'][1]:.3f}], unsettled {pt['unclassified']}")
        print(f"points {gres.stats['points']} (computed {gres.stats['computed']}, reused "
              f"{gres.stats['reused']}), {summary['wall_s']} s, store {out}")
    return finish_statuses(args, [_point_status(r) for r in gres.results])


def _point_status(res) -> str:
    """A grid point's status: ``success`` when every sample integrated, else its samples'
    most common other status."""
    from collections import Counter

    failed = [str(s) for s in res.status if str(s) != "success"]
    return Counter(failed).most_common(1)[0][0] if failed else "success"


def _refuse_all_failed(res) -> None:
    """A basin whose every sample failed to integrate is a failed run (exit status 1), with
    the integrator's status message."""
    from collections import Counter

    from twistkit.experiments.simulate import SimulationError
    from twistkit.solve.solution import Status

    failed = [str(s) for s in res.status if str(s) != Status.SUCCESS]
    if res.samples and len(failed) == res.samples:
        status = Counter(failed).most_common(1)[0][0]
        why = Status(status).message if status in Status._value2member_map_ else status
        raise SimulationError(f"every one of the {res.samples} samples failed to integrate "
                              f"(status {status}: {why})")


def _print(summary: dict) -> None:
    print(f"{'winding':>8} {'kind':>12} {'count':>7} {'fraction':>9}  95% CI (Wilson)")
    for f in summary["fractions"]:
        print(f"{f['winding']:>8} {f['kind']:>12} {f['count']:>7} {f['fraction']:>9.4f}  "
              f"[{f['ci'][0]:.4f}, {f['ci'][1]:.4f}]")
    print(f"samples {summary['samples']}, unclassified {summary['unclassified']}, "
          f"median time to classification {summary['t_class_median']}, "
          f"{summary['wall_s']} s")
