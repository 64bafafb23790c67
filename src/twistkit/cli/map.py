"""``twistkit map``: where the twisted state and the bifurcating branch are stable in two
parameters, drawn from the curves of events.

Flags -> :class:`~twistkit.continuation.maps.MapOptions` -> one call of
:func:`twistkit.continuation.maps.stability_map` -> the regions printed, drawn and saved.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from twistkit.cli.base import CliError, output_args, progress_args
from twistkit.cli.common import (
    add_kernel_args,
    add_model_args,
    model_spec_from_args,
    params_from_args,
    print_json,
)
from twistkit.errors import ParameterError
from twistkit.expressions import parse_expr, parse_int

_FLAGS = {"path": "out", "resolution": "resolution"}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "map",
        help="stability map in (b1, b3 | sigma | kappa | delay) from curves of events",
        description="The regions where the twisted state is stable, where the branch "
        "bifurcating from it is stable, where both are (hysteresis) and where none is, over "
        "b1 and a second parameter, bounded by the continued pitchfork, Hopf and fold curves "
        "(not by a grid of simulations); codimension-two points marked and labelled.",
        conflict_handler="resolve",
    )
    add_kernel_args(p)
    add_model_args(p, defaults={"b1": "0", "b3": "0", "n": "60", "modes": "32"}, why={
        "b1": "the map's b1 axis is --x", "b3": "the value when --y is not b3",
        "n": "every fold-curve point solves dense n x n systems",
        "modes": "every fold-curve point solves dense systems of this size"})
    p.add_argument("--x", required=True, metavar="b1=START:STOP",
                   help="the horizontal axis: b1=START:STOP (0 <= START < STOP)")
    p.add_argument("--y", required=True, metavar="NAME=START:STOP",
                   help="the vertical axis: b3, sigma, kappa (CL only) or tau (the feedback "
                   "delay) =START:STOP")
    p.add_argument("--resolution", default="201", help="grid points per axis the regions "
                   "are evaluated on (default 201)")
    p.add_argument("--plot", default=None, metavar="FILE.png", help="draw the map")
    p.add_argument("--overlay-sweep", default=None, metavar="DIR", help="with --plot: the "
                   "final r of a sweep store over b1 and the --y parameter on the map")
    p.add_argument("--out", default=None, metavar="DIR", help="save the curves to "
                   "DIR/branches.nc (read back by the branches reader)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    progress_args(p)
    output_args(p, out="dir", plot="file")
    p.set_defaults(func=run)


def _axis(flag: str, text: str) -> tuple[str, float, float]:
    name, sep, span = text.partition("=")
    lo, sep2, hi = span.partition(":")
    if not sep or not sep2:
        raise ParameterError(flag, text, "NAME=START:STOP")
    name = name.strip()
    if name == "tau":
        name = "delay"
    return name, parse_expr(lo, flag), parse_expr(hi, flag)


def run(args: argparse.Namespace) -> int:
    try:
        return _run(args)
    except ParameterError as err:
        name = _FLAGS.get(err.name, err.name)
        if err.name in ("curve", "param2"):
            name = "y"
        raise ParameterError(name, err.value, err.allowed, err.reason) from None


def _run(args: argparse.Namespace) -> int:
    from twistkit.continuation import continuation_model
    from twistkit.continuation.branches import save_location
    from twistkit.continuation.maps import MapOptions, stability_map
    from twistkit.io import atomic_path

    opts = MapOptions(_axis("x", args.x), _axis("y", args.y),
                      parse_int(args.resolution, "resolution",
                                "an integer 2 <= resolution <= 4001"))
    params = params_from_args(args)
    plot = None
    if args.plot is not None:
        plot = Path(args.plot)
        if plot.suffix.lower() not in (".png", ".pdf", ".svg"):
            raise CliError(f"--plot: {args.plot!r} must end with .png, .pdf or .svg")
    sweep = None
    if args.overlay_sweep is not None:
        from twistkit.viz.maps import open_map_sweep

        if plot is None:
            raise CliError("--overlay-sweep: needs --plot FILE")
        sweep = open_map_sweep(args.overlay_sweep, "b1", opts.y[0])
    if args.out is not None:
        save_location(args.out)
    model = continuation_model(model_spec_from_args(args))
    if opts.y[0] == "kappa" and model.model != "cl":
        raise ParameterError("y", "kappa", "b3, sigma or tau for the network (kappa only "
                             "for the CL)", "not continuous in the network")
    smap = stability_map(model.build(params), opts)
    saved = smap.curves.save(Path(args.out)) if args.out is not None else None
    if plot is not None:
        from twistkit.viz.maps import plot_map

        fig = plot_map(smap, sweep=sweep)
        with atomic_path(plot, suffix=plot.suffix) as tmp:
            fig.savefig(tmp, dpi=150, format=plot.suffix[1:].lower())
    if args.json:
        print_json(smap.to_dict())
        return 0
    for name, share in smap.fractions().items():
        print(f"{name}: {100 * share:.1f} % of the map")
    for i, cv in enumerate(smap.curves.curves):
        print(f"curve {i}: {cv.kind}, mode {cv.mode}, {len(cv)} points")
    for pt in smap.curves.codim2:
        print(f"{pt.kind} on curve {pt.curve}: b1 = {pt.value:.10g}, {smap.y} = "
              f"{pt.value2:.10g}" + (f", modes {pt.modes}" if pt.modes else ""))
    for m in smap.messages:
        print(f"note: {m}")
    if saved is not None:
        print(f"saved: {saved}")
    if plot is not None:
        print(f"plot: {plot}")
    return 0
