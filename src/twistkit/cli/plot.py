"""``twistkit plot``: figures of a trajectory file written by ``twistkit simulate``, or the
bifurcation diagram of a branches file written by ``twistkit continue --out``."""

from __future__ import annotations

import argparse
from pathlib import Path

from twistkit.cli.base import output_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plot",
        help="time history, space-time plot and final state of a trajectory file",
        description="Render the time history (every 100th node from the 50th, mod 2 pi), a "
        "space-time plot (cyclic colour map) and the final state with its fitted leading term; "
        "for a branches file (twistkit continue --out), its bifurcation diagram "
        "(bifurcation.FORMAT; the file is checked against its checksums first).",
    )
    p.add_argument("file", help="a NetCDF file written by twistkit simulate, or the "
                   "branches.nc of twistkit continue --out")
    p.add_argument("--out", default=".", help="output folder (default: current folder)")
    p.add_argument("--format", default="png", choices=["png", "pdf", "svg"])
    p.set_defaults(func=run)
    output_args(p, out="dir")


def run(args: argparse.Namespace) -> int:
    from twistkit.viz import simulation as plots

    ds = plots.open_trajectory_file(args.file)
    from twistkit.continuation.branches import is_branches_dataset

    if is_branches_dataset(ds):
        return _plot_branches(args, Path(args.file))
    plots.check_trajectory(ds, args.file)
    written = plots.save_trajectory_figures(ds, Path(args.out), fmt=args.format)
    for w in written:
        print(w)
    return 0


def _plot_branches(args: argparse.Namespace, path: Path) -> int:
    """The bifurcation diagram of a branches file, read by the one checked reader."""
    from twistkit.continuation import open_branches
    from twistkit.io import atomic_path
    from twistkit.viz.continuation import plot_branches

    result = open_branches(path, name="file")  # a BranchesFileError is one line, exit 2
    fig = plot_branches(result, theory=False)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    target = out / f"bifurcation.{args.format}"
    with atomic_path(target, suffix=target.suffix) as tmp:
        fig.savefig(tmp, dpi=150, format=args.format)
    print(target)
    return 0
