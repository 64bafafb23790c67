"""``twistkit continue``: numerical continuation of twisted, modulated and oscillating states.

Flags -> :class:`~twistkit.continuation.ContinuationOptions` -> one call of
:func:`twistkit.continuation.continuation` -> the branches printed, saved and drawn.  Errors
of the library name its options; they are reported under their flags here (``stop`` as
``--to``, ``start`` as the parameter's flag).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from twistkit.cli.base import CliError, output_args, progress_args, progress_bar
from twistkit.cli.common import (
    add_kernel_args,
    add_model_args,
    model_spec_from_args,
    params_from_args,
    print_json,
)
from twistkit.errors import ParameterError
from twistkit.expressions import parse_expr, parse_int

if TYPE_CHECKING:
    from twistkit.continuation import ContinuationOptions
    from twistkit.continuation.curves import CurveOptions

#: Library option names reported under another CLI flag (``start`` is the value given to
#: the flag of the continuation parameter, e.g. ``--b1``; ``path`` is the output directory,
#: ``sweep`` the store of --overlay-sweep).
_FLAGS = {"stop": "to", "path": "out", "sweep": "overlay_sweep", "stop2": "to2",
          "start2": "param2", "linear_algebra": "linear_algebra"}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "continue",
        help="continue the twisted state and the branch bifurcating from it (with stability)",
        description="Pseudo-arclength continuation: the twisted state from START (the value "
        "of the --param flag) to --to with its exact stability, a switch at its first "
        "instability onto the modulated (sigma = 0) or oscillating (sigma != 0) branch, "
        "followed until r > --r-max or the parameter leaves the range; folds, branch points "
        "and Hopf points are located.",
        conflict_handler="resolve",
    )
    add_kernel_args(p)
    add_model_args(p, defaults={"b1": "0.6", "b3": "0.5", "n": "200", "modes": "64"}, why={
        "b1": "the start of the continuation (the value of --param b1), a gain where the "
        "default twisted state is stable",
        "b3": "the cubic gain makes the default branch bifurcate supercritically",
        "n": "every step solves a dense n x n linear system and eigenproblem",
        "modes": "every step solves a dense eigenproblem of this size"})
    p.add_argument("--param", default="b1", help="b1 (default), b3, sigma or kappa (CL only)")
    p.add_argument("--to", required=True, metavar="STOP", help="end of the parameter range")
    p.add_argument("--ds", default="0.01", help="initial arclength step, from 1e-12 to "
                   "|STOP - START| (or 0.05 for a shorter range; default 0.01)")
    p.add_argument("--max-steps", default="400", help="steps per branch (default 400; the "
                   "points must fit in memory)")
    p.add_argument("--r-max", default="1.5", help="end a branch once r exceeds this, above "
                   "the first point's r = 0.02 (default 1.5)")
    p.add_argument("--at", default=None, metavar="VALUES",
                   help="user points V1,V2,...: every branch is solved exactly there")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="save the branches (every point's state, with checksums) to "
                   "DIR/branches.nc; DIR is a directory (created if missing), never a .nc "
                   "file name")
    p.add_argument("--plot", default=None, metavar="FILE.png", help="draw r against the "
                   "parameter (stable solid, unstable dashed, events, leading-order theory)")
    p.add_argument("--secondary", action="store_true",
                   help="also switch at the first branch point of the bifurcating branch "
                   "(experimental, see docs/continuation.md)")
    p.add_argument("--lattice", default="node", metavar="node|midpoint|both",
                   help="representative of a modulated state on the discrete ring or grid: "
                   "odd about a node (default) or about the midpoint between nodes; the two "
                   "are distinct families, pinned oppositely (see docs/continuation.md); "
                   "both: the node family as branch 1, the midpoint family as branch 2")
    p.add_argument("--overlay-sweep", default=None, metavar="DIR",
                   help="with --plot: overlay the r of a sweep store (twistkit sweep / "
                   "bifurcation --out DIR) along the continued parameter, with the same "
                   "model and fixed parameters (checked before the run)")
    c = p.add_argument_group("curves of events in a second parameter")
    c.add_argument("--curve", default=None, metavar="KIND",
                   help="follow the curve of an event of the run in a second parameter: "
                   "pitchfork or hopf (the twisted state's stability boundary), fold or "
                   "branch-point (of the bifurcating branch: its first fold or symmetry-"
                   "breaking branch point); needs --param b1, --param2 and --to2")
    c.add_argument("--param2", default=None, help="the second parameter: b3, sigma, kappa "
                   "(CL only) or delay (with --curve hopf); it starts at its flag's value")
    c.add_argument("--to2", default=None, metavar="STOP2", help="end of the second "
                   "parameter's range")
    c.add_argument("--at2", default=None, metavar="VALUES", help="second-parameter values "
                   "V1,V2,... where the curves are solved exactly")
    c.add_argument("--delay", default="0", metavar="TAU", help="with --param2 delay: the "
                   "delay the Hopf curve starts at (default 0)")
    p.add_argument("--linear-algebra", default="auto", metavar="auto|dense|matrix-free",
                   help="linear algebra of the bifurcating branches: dense LU and eigenvalue "
                   "problems, or matrix-free Newton-Krylov and Lanczos/Arnoldi on "
                   "Jacobian-vector products (no n x n matrix; for large n); auto (default): "
                   "dense up to 1500 unknowns, matrix-free above")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    progress_args(p)
    output_args(p, out="dir", plot="file")
    p.set_defaults(func=run)


def _int(name: str, text: str) -> int:
    return parse_int(text, name, f"an integer {name}")


def options_from_args(args: argparse.Namespace, start: float) -> ContinuationOptions:
    """The :class:`ContinuationOptions` of the command line (``start``: the parameter's
    value in the model's parameters)."""
    from twistkit.continuation import ContinuationOptions, EventOptions, StepControl, SwitchOptions

    at = ()
    if args.at is not None:
        at = tuple(parse_expr(a, "at") for a in args.at.split(",") if a.strip())
    return ContinuationOptions(
        param=args.param, start=start, stop=parse_expr(args.to, "to"),
        r_max=parse_expr(args.r_max, "r_max"),
        step=StepControl(ds=parse_expr(args.ds, "ds"),
                         max_steps=_int("max_steps", args.max_steps)),
        events=EventOptions(at=at),
        switching=SwitchOptions(secondary=args.secondary, lattice=args.lattice),
        linear_algebra=args.linear_algebra,
    )


def _under_flag(err: ParameterError, args: argparse.Namespace) -> ParameterError:
    """``err`` named after its command-line flag.  ``amplitude0`` (no flag: the first point's
    amplitude) is reported on ``--r-max``, the value the command line gave."""
    if err.name == "amplitude0":
        return ParameterError("r_max", args.r_max, f"r_max > {err.value:g} (the amplitude "
                              "r of a bifurcating branch's first point)", "too small")
    flags = {**_FLAGS, "start": args.param}
    if err.name not in flags:
        return err
    return ParameterError(flags[err.name], err.value, err.allowed, err.reason)


def run(args: argparse.Namespace) -> int:
    try:
        return _run(args)
    except ParameterError as err:
        raise _under_flag(err, args) from None


def curve_options_from_args(args: argparse.Namespace, params) -> CurveOptions:
    """The :class:`~twistkit.continuation.curves.CurveOptions` of ``--curve``."""
    from twistkit.continuation.curves import SECOND_PARAMETERS, CurveOptions

    if args.param2 is None or args.to2 is None:
        raise CliError("--curve: needs --param2 and --to2")
    if args.param2 == args.param:
        raise ParameterError("param2", args.param2, f"a parameter other than --param "
                             f"({args.param})", "equal to --param")
    if args.param2 not in SECOND_PARAMETERS:
        raise ParameterError("param2", args.param2, "one of " + ", ".join(SECOND_PARAMETERS))
    start2 = (parse_expr(args.delay, "delay") if args.param2 == "delay"
              else float(params.to_dict()[args.param2]))
    at2 = ()
    if args.at2 is not None:
        at2 = tuple(parse_expr(a, "at2") for a in args.at2.split(",") if a.strip())
    return CurveOptions(kind=args.curve, param2=args.param2, start2=start2,
                        stop2=parse_expr(args.to2, "to2"), at2=at2, branches=True)


def _run(args: argparse.Namespace) -> int:
    from twistkit.continuation import (
        PseudoArclength,
        continuation,
        continuation_model,
        parameter_value,
    )
    from twistkit.continuation.branches import save_location
    from twistkit.io import atomic_path
    from twistkit.viz.continuation import open_overlay_sweep, plot_branches

    params = params_from_args(args)
    opts = options_from_args(args, parameter_value(params, args.param))
    if args.out is not None:
        save_location(args.out)
    plot = None
    if args.plot is not None:
        plot = Path(args.plot)
        if plot.suffix.lower() not in (".png", ".pdf", ".svg"):
            raise CliError(f"--plot: {args.plot!r} must end with .png, .pdf or .svg")
    model = continuation_model(model_spec_from_args(args))
    sweep = None
    if args.overlay_sweep is not None:
        if plot is None:
            raise CliError("--overlay-sweep: needs --plot FILE")
        spec = model.describe()
        sweep = open_overlay_sweep(args.overlay_sweep, parameter=args.param,
                                   params=params.to_dict(), model=model.model,
                                   graph=spec["graph"], kernel=spec.get("kernel"))
    if args.curve is not None:
        return _run_curves(args, model.build(params), opts, curve_options_from_args(args, params))
    with progress_bar(args, "continue", "points") as bar:
        result = continuation(model.build(params), PseudoArclength(), opts, progress=bar)
    saved = None
    if args.out is not None:
        saved = result.save(Path(args.out))
    if plot is not None:
        # the leading-order curve is the box kernel's normal form
        fig = plot_branches(result, sweep=sweep, theory=model.kernel is None or model.kernel.is_box)
        with atomic_path(plot, suffix=plot.suffix) as tmp:
            fig.savefig(tmp, dpi=150, format=plot.suffix[1:].lower())
    if args.json:
        print_json(result.to_dict())
        return 0
    _print_text(result, args.param)
    if saved is not None:
        print(f"saved: {saved}")
    if plot is not None:
        print(f"plot: {plot}")
    return 0


def _run_curves(args: argparse.Namespace, problem, opts, curve) -> int:
    """``--curve``: the curves, the one-parameter run at their start; ``--out DIR`` saves
    the run to DIR/branches.nc and the curves to DIR/curves/branches.nc."""
    from twistkit.continuation.curves import EventCurves, curve_continuation

    if args.plot is not None or args.overlay_sweep is not None:
        raise CliError("--curve: draw curves with twistkit map (--plot draws one-parameter runs)")
    res = curve_continuation(problem, EventCurves(), opts, curve)
    saved = []
    if args.out is not None:
        if res.base is not None:
            saved.append(res.base.save(Path(args.out)))
        saved.append(res.save(Path(args.out) / "curves"))
    if args.json:
        doc = res.base.to_dict() if res.base is not None else {}
        print_json({**doc, **res.to_dict()})
        return 0
    if res.base is not None:
        _print_text(res.base, args.param)
    for i, cv in enumerate(res.curves):
        print(f"curve {i}: {cv.kind}, mode {cv.mode}, {len(cv)} points, {cv.param2} in "
              f"[{min(cv.values2):.6g}, {max(cv.values2):.6g}], {cv.param} in "
              f"[{min(cv.values):.6g}, {max(cv.values):.6g}]")
    if res.codim2:
        from twistkit.continuation.curve_results import format_codim2

        print("codimension-two points:")
        print(format_codim2(res))
    for u in res.points2:
        print(f"curve {u.curve} at {curve.param2} = {u.value2:.10g}: {args.param} = "
              f"{u.value:.12g}")
    for m in res.messages:
        print(f"note: {m}")
    for path in saved:
        print(f"saved: {path}")
    return 0


def _print_text(result, param: str) -> None:
    """One line per branch, the table of special points, then the notes (each once)."""
    from twistkit.continuation.table import branch_ends, format_special_points

    for i, (br, end) in enumerate(zip(result.branches, branch_ends(result), strict=True)):
        how = "failed" if br.status != "success" else "ended"
        print(f"branch {i}: {br.kind}, {len(br)} points, {param} in [{br.values.min():.6g}, "
              f"{br.values.max():.6g}], r <= {br.r.max():.4g}"
              + (f"; {how}: {end}" if end else ""))
    print(format_special_points(result.special_points(), param))
    for m in result.diagnostics():
        print(f"note: {m}")
