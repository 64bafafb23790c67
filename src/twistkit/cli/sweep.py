"""``twistkit sweep``: steady states over a grid of parameters, on Dask."""

from __future__ import annotations

import argparse
from dataclasses import replace
from typing import TYPE_CHECKING

from twistkit.cli.base import flag_names, output_args, progress_args, progress_bar
from twistkit.cli.common import (
    add_kernel_args,
    add_model_args,
    add_perturbation_args,
    add_run_args,
    add_strict_arg,
    finish_statuses,
    model_spec_from_args,
    params_from_args,
    print_json,
    settings_from_args,
)
from twistkit.expressions import parse_expr, parse_int

if TYPE_CHECKING:  # the experiments load NumPy, SciPy and Dask: only when a command runs
    from twistkit.experiments.cluster import Execution
    from twistkit.experiments.steady import SteadyOptions


def add_sweep_args(p: argparse.ArgumentParser, *, out_required: bool = True) -> None:
    """Execution, store and stationarity flags shared by ``sweep`` and ``bifurcation``."""
    g = p.add_argument_group("sweep")
    g.add_argument("--out", required=out_required, metavar="PATH",
                   help="sweep store (a directory); rerunning the same command resumes it")
    g.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="existing Dask scheduler (tcp://HOST:PORT or a scheduler file); "
                   "default: an embedded LocalCluster on 127.0.0.1")
    g.add_argument("--workers", default=None, metavar="N",
                   help="workers of the embedded cluster (default: one per core)")
    g.add_argument("--threads", action="store_true",
                   help="run the embedded cluster's workers as threads of this process")
    g.add_argument("--batch", default="auto", metavar="N",
                   help="points per Dask task (default auto: sized from the timed first "
                   "point, and a sweep shorter than starting the workers runs in this "
                   "process; 1: each point on its own)")
    g.add_argument("--task-threads", default="1", metavar="N",
                   help="threads running a task's batch, for workers with several cores "
                   "(default 1)")
    g.add_argument("--t-max", default=None,
                   help="longest run of a point (default 10 t_end); --t-end is the shortest")
    g.add_argument("--chunk", default=None,
                   help="continuation length between stationarity tests (default t_end/2)")
    g.add_argument("--rtol-r", default="1e-3", help="relative tolerance on r and the "
                   "rotation rate of the stationarity test (default %(default)s)")
    g.add_argument("--atol-r", default="1e-6",
                   help="absolute tolerance on r (default %(default)s)")
    g.add_argument("--save-final", action="store_true", help="store each point's final state")
    g.add_argument("--retry-failed", action="store_true",
                   help="recompute points recorded as failed")
    g.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    flag_names(p, threads="--task-threads")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="steady states over a parameter grid, on Dask (resumable)",
        description="Run the model to a steady state at every point of a grid over model "
        "parameters and run settings, on an embedded Dask LocalCluster or an existing Dask "
        "cluster.  Each finished point is stored at once; rerunning the same command "
        "computes only the missing points.",
    )
    add_kernel_args(p)
    add_model_args(p)
    add_run_args(p)
    add_strict_arg(p)
    add_perturbation_args(p)
    p.add_argument("--grid", action="append", required=True, metavar="NAME=SPEC",
                   help="NAME=START:STOP:COUNT or NAME=V1,V2,... (repeatable; NAME one of "
                   "n q kappa sigma omega b1 b3 seed t_end save_every rtol atol max_step, "
                   "delay noise omega_spread, or kernel.ell, kernel.A, kernel.alpha, "
                   "kernel.kappa with a --kernel preset)")
    add_sweep_args(p)
    progress_args(p)
    p.set_defaults(func=run)
    output_args(p, out="dir")


def _int_flag(name: str, text: str | None) -> int | None:
    if text is None:
        return None
    return parse_int(text, name, f"an integer {name} >= 1")


def execution_from_args(args: argparse.Namespace) -> Execution:
    """The execution flags (``--scheduler --workers --threads --batch --task-threads``)."""
    from twistkit.experiments.cluster import Execution

    batch = "auto" if str(args.batch) == "auto" else _int_flag("batch", args.batch)
    threads = _int_flag("task_threads", args.task_threads)
    return Execution(
        scheduler=args.scheduler,
        workers=_int_flag("workers", args.workers),
        processes=not args.threads,
        batch="auto" if batch is None else batch,
        threads=1 if threads is None else threads,
        retry_failed=args.retry_failed,
    )


def steady_from_args(args: argparse.Namespace) -> SteadyOptions:
    """The stationarity flags (``--t-max --chunk --rtol-r --atol-r``)."""
    from twistkit.experiments.steady import SteadyOptions

    return SteadyOptions(
        t_max=None if args.t_max is None else parse_expr(args.t_max, "t_max"),
        chunk=None if args.chunk is None else parse_expr(args.chunk, "chunk"),
        rtol_r=parse_expr(args.rtol_r, "rtol_r"),
        atol_r=parse_expr(args.atol_r, "atol_r"),
    )


def print_stats(stats: dict, ds) -> None:
    for k in ("points", "computed", "reused", "failed", "converged", "wall_s", "path"):
        v = stats.get(k)
        print(f"{k:>10}: {v:.4g}" if isinstance(v, float) else f"{k:>10}: {v}")
    statuses = ds["status"].values.ravel()
    messages = ds["message"].values.ravel()
    for status, message in zip(statuses, messages, strict=True):
        if status != "success":
            print(f"{'first fail':>10}: {message}")
            break


def run(args: argparse.Namespace) -> int:
    from twistkit.experiments.sweep import run_sweep
    from twistkit.experiments.sweep.grid import normalise_grid
    from twistkit.models.perturbations import PERTURBATION_NAMES

    grid = normalise_grid(args.grid)
    model = model_spec_from_args(args, swept=tuple(k for k in grid if k in PERTURBATION_NAMES))
    params = params_from_args(args)
    settings = settings_from_args(args)
    steady = steady_from_args(args)
    execution = execution_from_args(args)
    with progress_bar(args, "sweep", "points") as bar:
        res = run_sweep(params, settings, grid, args.out, model=model, steady=steady,
                        execution=replace(execution, progress=bar), save_final=args.save_final)
    stats, ds = res.stats, res.dataset
    if args.json:
        print_json({**stats, "dims": {k: int(ds.sizes[k]) for k in grid}})
    else:
        print_stats(stats, ds)
    return finish_statuses(args, ds["status"].values.ravel())
