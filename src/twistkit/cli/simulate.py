"""``twistkit simulate``: one run of the KM or the CL."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from twistkit.cli.base import CliError, output_args, progress_args, progress_bar
from twistkit.cli.common import (
    add_kernel_args,
    add_model_args,
    add_perturbation_args,
    add_run_args,
    model_spec_from_args,
    params_from_args,
    print_json,
    settings_from_args,
)
from twistkit.cli.schemas import fields_epilog

#: Fields of the run summary defined in ``--help`` (from the schema's descriptions).
SUMMARY_FIELDS = ("method", "nsteps", "max_deviation", "rms_deviation", "oscillating",
                  "rotation_period")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "simulate",
        help="simulate the KM (eq. (1) of the paper) or its continuum limit (eq. (6) of the paper)",
        description="Simulate the feedback-controlled Kuramoto model or its continuum limit "
        "from the paper's random initial condition and report the steady-state observables. "
        "On a fresh install, a small run without --method or --backend does not wait for the "
        "numba kernels to compile: it uses SciPy's DOP853 on the NumPy rhs, says so, and "
        "compiles them in the background for the next run (TWISTKIT_COLD_START=compile: "
        "compile first).",
        epilog=fields_epilog("simulate", SUMMARY_FIELDS),
    )
    add_model_args(p)
    add_kernel_args(p)
    add_run_args(p)
    add_perturbation_args(p)
    p.add_argument("--backend", default=None,
                   help="rhs kernels: numba (default when installed) or numpy (reference)")
    p.add_argument("--out", default=None, help="write the trajectory to FILE.nc (NetCDF)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    progress_args(p)
    p.set_defaults(func=run)
    output_args(p, out="file")


def check_out(out: str | None, suffixes: tuple[str, ...] = (".nc",)) -> Path | None:
    """``--out`` as a path with one of ``suffixes`` (where it may be written is checked by
    :func:`~twistkit.cli.base.check_outputs`)."""
    if out is None:
        return None
    path = Path(out)
    if path.suffix not in suffixes:
        raise CliError(f"--out: {out!r} must end with {' or '.join(suffixes)}")
    return path


def run(args: argparse.Namespace) -> int:
    from twistkit.experiments.simulate import simulate
    from twistkit.io import write_netcdf
    from twistkit.solve.kernels.coldstart import plan_cold_start

    params = params_from_args(args)
    settings = settings_from_args(args)
    model = model_spec_from_args(args)
    out = check_out(args.out)
    cold = plan_cold_start(params.n, settings.t_end, model, method=args.method,
                           backend=args.backend)
    if cold is not None:
        settings, model = cold.apply(settings, model)
        sys.stderr.write(cold.note() + "\n")
    # on a terminal only a run longer than two seconds draws a bar (--progress: any run)
    with progress_bar(args, f"simulate {args.model}", "t", settings.t_end, 2.0) as bar:
        res = simulate(params, settings, model, progress=bar)
    summary = res.summary()
    summary["backend"] = res.problem.backend
    if cold is not None:
        summary["cold_start"] = cold.report()
    if out is not None:
        write_netcdf(res.dataset, out)
        summary["path"] = str(out)
    if args.json:
        extra = {} if model.kernel is None else {"kernel": model.kernel.describe()}
        print_json({**summary, "params": params.to_dict(), **extra})
    else:
        keys = ["model", "t_end", "max_deviation", "rms_deviation", "r", "psi", "Omega_t",
                "oscillating",
                "rotation_period", "order_parameter", "nfev", "wall_s"]
        for k in keys:
            v = summary.get(k)
            print(f"{k:>16}: {v:.6g}" if isinstance(v, float) else f"{k:>16}: {v}")
        if out is not None:
            print(f"{'written':>16}: {out}")
    return 0
