"""``twistkit plot``: figures of a trajectory file written by ``twistkit simulate``."""

from __future__ import annotations

import argparse
from pathlib import Path

from twistkit.cli.base import output_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plot",
        help="time history, space-time plot and final state of a trajectory file",
        description="Render the time history (every 100th node from the 50th, mod 2 pi), a "
        "space-time plot (cyclic colour map) and the final state with its fitted leading term.",
    )
    p.add_argument("file", help="a NetCDF file written by twistkit simulate")
    p.add_argument("--out", default=".", help="output folder (default: current folder)")
    p.add_argument("--format", default="png", choices=["png", "pdf", "svg"])
    p.set_defaults(func=run)
    output_args(p, out="dir")


def run(args: argparse.Namespace) -> int:
    from twistkit.viz import simulation as plots

    ds = plots.open_trajectory_file(args.file)
    plots.check_trajectory(ds, args.file)
    written = plots.save_trajectory_figures(ds, Path(args.out), fmt=args.format)
    for w in written:
        print(w)
    return 0
