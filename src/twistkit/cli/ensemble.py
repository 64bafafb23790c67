"""``twistkit ensemble``: many parameter points and seeds in one parallel call."""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from twistkit.cli.base import CliError, output_args, progress_args, progress_bar
from twistkit.cli.common import (
    MODEL_FLAGS,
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
from twistkit.cli.schemas import fields_epilog
from twistkit.cli.simulate import SUMMARY_FIELDS
from twistkit.errors import ParameterError
from twistkit.expressions import parse_expr, parse_int


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "ensemble",
        help="run many parameter points and seeds in parallel (compiled DOP853)",
        description="Run the cartesian product of the --vary values and the --seeds with the "
        "compiled DOP853, members spread over threads, and report one summary per member.",
        epilog=fields_epilog("simulate", SUMMARY_FIELDS),
    )
    add_kernel_args(p)
    add_model_args(p)
    add_run_args(p)
    add_strict_arg(p)
    add_perturbation_args(p)
    p.add_argument("--vary", action="append", default=[], metavar="NAME=SPEC",
                   help="a model parameter and its values, NAME=V1,V2,... or "
                   "NAME=START:STOP:COUNT (both ends included; repeatable; cartesian product)")
    p.add_argument("--seeds", default=None,
                   help="seeds: a list 0,1,5 or START:STOP:COUNT with both ends included, "
                   "as every range of twistkit (0:4:5 is 0,1,2,3,4; default: --seed)")
    p.add_argument("--workers", default=None, help="threads (default: CPU count)")
    p.add_argument("--out", default=None, help="write the summaries to FILE.nc")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    progress_args(p)
    p.set_defaults(func=run)
    output_args(p, out="file")


def parse_seeds(text: str | None) -> Sequence[int] | None:
    """``"0:4:5"`` -> ``[0, 1, 2, 3, 4]`` (``START:STOP:COUNT``, both ends included, as the
    grids of :func:`twistkit.experiments.sweep.grid.parse_values`); ``"1,5"`` -> ``[1, 5]``
    (checked by the ensemble).

    Examples
    --------
    >>> parse_seeds("0:4:5"), parse_seeds("1,5")
    ([0, 1, 2, 3, 4], [1, 5])
    """
    if text is None:
        return None
    if ":" in text:
        from twistkit.experiments.sweep.grid import parse_values

        if text.count(":") != 2:
            raise ParameterError("seeds", text, "a list 0,1,5 or START:STOP:COUNT with both "
                                 "ends included (0:4:5 is 0,1,2,3,4)", "malformed")
        try:
            return [int(v) for v in parse_values("seed", text)]
        except ParameterError as err:
            raise ParameterError("seeds", text, err.allowed, err.reason) from None
    allowed = "a list 0,1,5 or START:STOP:COUNT of integers"
    return [parse_int(x, "seeds", allowed) for x in text.split(",") if x.strip()]


def parse_vary(items: list[str]) -> dict[str, list[float]]:
    """``["b1=0.1,0.2"]`` -> ``{"b1": [0.1, 0.2]}``; ``"b1=0:0.2:3"`` -> ``[0.0, 0.1, 0.2]``
    (checked by the ensemble)."""
    out: dict[str, list[float]] = {}
    for item in items:
        if "=" not in item:
            raise CliError(f"--vary: {item!r} must look like NAME=V1,V2,...")
        name, values = item.split("=", 1)
        name = name.strip()
        if ":" in values:
            from twistkit.experiments.sweep.grid import parse_values

            vals = [float(v) for v in parse_values(name, values)]
        else:
            vals = [parse_expr(v, name) for v in values.split(",") if v.strip()]
        if not vals:
            raise CliError(f"--vary: no values for {name}")
        out[name] = vals
    return out


def run(args: argparse.Namespace) -> int:
    from twistkit.experiments.ensemble import product_members, simulate_ensemble
    from twistkit.io import write_netcdf

    base = params_from_args(args)
    settings = settings_from_args(args)
    model = model_spec_from_args(args)
    if args.out is not None and not args.out.endswith(".nc"):
        raise CliError(f"--out: {args.out!r} must end with .nc")
    workers = None
    if args.workers is not None:
        from twistkit.guards import MAX_WORKERS

        workers = parse_int(args.workers, "workers", f"an integer 1 <= workers <= {MAX_WORKERS}")
    vary = parse_vary(args.vary)
    seeds = parse_seeds(args.seeds)
    points, member_seeds = product_members(base, vary, [settings.seed] if seeds is None
                                           else seeds)
    names = list(vary)
    with progress_bar(args, "ensemble", "members") as bar:
        ens = simulate_ensemble(points, settings, seeds=member_seeds, model=model,
                                workers=workers, progress=bar)
    if args.out is not None:
        write_netcdf(ens.to_dataset(), args.out)
    rows = [{**{k: getattr(p, k) for k in MODEL_FLAGS}, **s}
            for p, s in zip(ens.params, ens.summaries, strict=True)]
    if args.json:
        print_json({"members": rows, "wall_s": round(ens.wall_s, 4), "workers": ens.workers,
                    **({"path": args.out} if args.out else {})})
    else:
        cols = names + ["seed", "status", "max_deviation", "r", "oscillating", "nfev", "wall_s"]
        print(" ".join(f"{c:>14}" for c in cols))
        for r in rows:
            print(" ".join(f"{r.get(c):>14.6g}" if isinstance(r.get(c), float)
                           else f"{str(r.get(c)):>14}" for c in cols))
        print(f"{len(rows)} members in {ens.wall_s:.3f} s on {ens.workers} threads")
    return finish_statuses(args, [r["status"] for r in rows], "members")
