"""``twistkit plot``: the figures of a trajectory file, a sweep store, a basin store or a
branches file, recognised by its format (:func:`twistkit.viz.files.save_file_figures`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from twistkit.cli.base import output_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plot",
        help="figures of a trajectory file, a sweep store, a basin store or a branches file",
        description="Recognise the file by its format and draw what fits it.  A trajectory "
        "(twistkit simulate --out): the time history (every 100th node from the 50th, mod "
        "2 pi), a space-time plot (cyclic colour map), the final state with its fitted "
        "leading term and the deviation.  A sweep store (twistkit sweep / bifurcation "
        "--out): the bifurcation diagram for a grid along b1 (bifurcation.FORMAT, with the "
        "critical gains of theory), r against the swept parameter for another 1-d grid (a "
        "delay grid marked at the critical delay) or a heat map of r over a 2-d grid "
        "(sweep.FORMAT).  A basin store (twistkit basin --grid --out): the target's basin "
        "fraction against the grid (basin.FORMAT).  A branches file (twistkit continue "
        "--out; the file is checked against its checksums first): its bifurcation diagram "
        "with the special points labelled (bifurcation.FORMAT).  Any other file or folder "
        "is refused (exit status 2).",
    )
    p.add_argument("file", help="a NetCDF file written by twistkit simulate, a sweep or "
                   "basin store (folder), or the branches.nc of twistkit continue --out "
                   "(or its folder)")
    p.add_argument("--out", default=".", help="output folder (default: current folder)")
    p.add_argument("--format", default="png", choices=["png", "pdf", "svg"])
    p.set_defaults(func=run)
    output_args(p, out="dir")


def run(args: argparse.Namespace) -> int:
    from twistkit.viz.files import save_file_figures

    for path in save_file_figures(args.file, Path(args.out), fmt=args.format):
        print(path)
    return 0
