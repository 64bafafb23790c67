"""``twistkit simulate``: one run of the KM or the CL."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from twistkit.cli.base import CliError, output_args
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
from twistkit.progress import Progress


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "simulate",
        help="simulate the KM (eq. dsys) or its continuum limit (eq. csys)",
        description="Simulate the feedback-controlled Kuramoto model or its continuum limit "
        "from the paper's random initial condition and report the steady-state observables. "
        "On a fresh install, a small run without --method or --backend does not wait for the "
        "numba kernels to compile: it uses SciPy's DOP853 on the NumPy rhs, says so, and "
        "compiles them in the background for the next run (TWISTKIT_COLD_START=compile: "
        "compile first).",
    )
    add_model_args(p)
    add_kernel_args(p)
    add_run_args(p)
    add_perturbation_args(p)
    p.add_argument("--backend", default=None,
                   help="rhs kernels: numba (default when installed) or numpy (reference)")
    p.add_argument("--out", default=None, help="write the trajectory to FILE.nc (NetCDF)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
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


def _cold_start(args: argparse.Namespace, n: int, t_end: float,
                model: Any) -> dict[str, Any] | None:
    """Whether this run takes the reference path because the numba cache is cold
    (:mod:`twistkit.solve.kernels.coldstart`); if so, what the JSON reports about it.

    Only when the user chose neither ``--method`` nor ``--backend``, the run is an ODE run
    (no noise, no delay), small (``coldstart.small_enough``) and ``TWISTKIT_COLD_START`` is
    not ``compile``.
    """
    from twistkit.registry import default_method

    if args.method is not None or args.backend is not None:
        return None
    if default_method() != "dop853-numba":
        return None
    pert = model.perturbations
    if pert is not None and (pert.noise > 0 or pert.delay > 0):
        return None
    from twistkit.solve.kernels import coldstart

    if coldstart.mode() != "background" or not coldstart.small_enough(n, t_end):
        return None
    if coldstart.serial_ready():
        return None
    state = coldstart.background_state()
    if state not in ("start", "running"):
        return None  # nothing would warm the cache: compile now, as a warm-up would
    pid = coldstart.start_background_warmup() if state == "start" else None
    if state == "start" and pid is None:
        return None  # the warm-up could not be started
    return {"reason": "the numba cache has no compiled integrator yet",
            "used": {"method": "DOP853", "backend": "numpy"},
            "background_warmup_pid": pid,
            "switch_off": f"{coldstart.ENV}=compile"}


def _cold_note(cold: dict[str, Any]) -> str:
    pid = cold["background_warmup_pid"]
    where = (f"compiling them in the background (pid {pid}, once, about 15 s)"
             if pid is not None else "a background warm-up started earlier compiles them")
    return ("twistkit: the compiled kernels are not in the cache yet; this run uses SciPy's "
            f"DOP853 on the NumPy rhs (same scheme, results within the tolerance), {where}. "
            f"{cold['switch_off']} compiles now instead.")


def run(args: argparse.Namespace) -> int:
    from twistkit.experiments.simulate import simulate
    from twistkit.io import write_netcdf

    params = params_from_args(args)
    settings = settings_from_args(args)
    model = model_spec_from_args(args)
    out = check_out(args.out)
    cold = _cold_start(args, params.n, settings.t_end, model)
    if cold is not None:
        args.method, args.backend = "DOP853", "numpy"
        settings = settings_from_args(args)
        model = model_spec_from_args(args)
        sys.stderr.write(_cold_note(cold) + "\n")
    with Progress(settings.t_end, desc=f"simulate {args.model}") as bar:
        res = simulate(params, settings, model, progress=bar)
    summary = res.summary()
    summary["method"] = res.settings.method
    summary["backend"] = getattr(res.problem, "backend", None)
    if cold is not None:
        summary["cold_start"] = cold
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
