"""``twistkit bifurcation``: r against b1 with the theory of eq. (29) of the paper."""

from __future__ import annotations

import argparse
from dataclasses import replace

from twistkit.cli.base import figure_path, output_args, progress_args, progress_bar
from twistkit.cli.common import (
    add_kernel_args,
    add_model_args,
    add_run_args,
    add_strict_arg,
    finish_statuses,
    model_spec_from_args,
    params_from_args,
    print_json,
    settings_from_args,
)
from twistkit.cli.sweep import add_sweep_args, execution_from_args, print_stats, steady_from_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "bifurcation",
        help="bifurcation diagram: steady-state r against b1 with the theory "
        "(eq. (29) of the paper)",
        description="Sweep b1 (on Dask, resumable), run each point to a steady state and "
        "plot the amplitude r of the leading term (red dots) with the prediction "
        "r = sqrt(-(b1 - b1c)/beta) for the CL b1q and the n-node critical b1 (black lines).",
        conflict_handler="resolve",
    )
    add_kernel_args(p)
    add_model_args(p, defaults={"b3": "0.5"}, why={
        "b3": "the cubic gain saturates the bifurcating branch, whose steady states the "
        "diagram draws (with b3 = 0 it may be subcritical: no stable state beyond b1c)"})
    p.add_argument("--b1", required=True, metavar="START:STOP:COUNT",
                   help="b1 axis: START:STOP:COUNT (inclusive) or V1,V2,...")
    add_run_args(p)
    add_strict_arg(p)
    add_sweep_args(p)
    p.add_argument("--plot", default=None, metavar="FILE.png", help="write the diagram")
    progress_args(p)
    p.set_defaults(func=run)
    output_args(p, out="dir", plot="file")


def run(args: argparse.Namespace) -> int:
    from twistkit.experiments.bifurcation import bifurcation_diagram
    from twistkit.experiments.sweep import parse_values
    from twistkit.viz.bifurcation import plot_bifurcation
    from twistkit.viz.common import save_figure

    b1 = parse_values("b1", args.b1)
    model = model_spec_from_args(args)
    base = params_from_args(argparse.Namespace(**{**vars(args), "b1": "0"}))
    settings = settings_from_args(args)
    plot = figure_path(args.plot)
    steady = steady_from_args(args)
    execution = execution_from_args(args)
    with progress_bar(args, "bifurcation", "points") as bar:
        res = bifurcation_diagram(base, b1, settings, args.out, model=model, steady=steady,
                                  execution=replace(execution, progress=bar),
                                  save_final=args.save_final)
    stats, ds = res.stats, res.dataset
    if plot is not None:
        save_figure(plot_bifurcation(ds), plot, dpi=150, config_hash=stats.get("config_hash"))
        stats["plot"] = str(plot)
    theory = {k: ds.attrs[k] for k in ds.attrs if k.startswith("theory_")}
    if args.json:
        print_json({**stats, **theory, "b1": b1.tolist(), "r": ds["r"].values.tolist(),
                    "converged_flags": ds["converged"].values.tolist()})
    else:
        print_stats(stats, ds)
        for k, v in theory.items():
            print(f"{k:>16}: {v:.6g}" if isinstance(v, float) else f"{k:>16}: {v}")
        if plot is not None:
            print(f"{'plot':>16}: {plot}")
    return finish_statuses(args, ds["status"].values.ravel())
