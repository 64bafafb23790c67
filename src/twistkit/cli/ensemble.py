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
    model_spec_from_args,
    params_from_args,
    print_json,
    settings_from_args,
)
from twistkit.expressions import parse_expr, parse_int


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "ensemble",
        help="run many parameter points and seeds in parallel (compiled DOP853)",
        description="Run the cartesian product of the --vary values and the --seeds with the "
        "compiled DOP853, members spread over threads, and report one summary per member.",
    )
    add_kernel_args(p)
    add_model_args(p)
    add_run_args(p)
    add_perturbation_args(p)
    p.add_argument("--vary", action="append", default=[], metavar="NAME=V1,V2,...",
                   help="a model parameter and its values (repeatable; cartesian product)")
    p.add_argument("--seeds", default=None,
                   help="seeds: a list 0,1,5 or a range 0:8 (default: --seed)")
    p.add_argument("--workers", default=None, help="threads (default: CPU count)")
    p.add_argument("--out", default=None, help="write the summaries to FILE.nc")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    progress_args(p)
    p.set_defaults(func=run)
    output_args(p, out="file")


def parse_seeds(text: str | None) -> Sequence[int] | None:
    """``"0:4"`` -> ``range(0, 4)``; ``"1,5"`` -> ``[1, 5]`` (checked by the ensemble)."""
    if text is None:
        return None
    allowed = "a list 0,1,5 or a range 0:8 of integers"
    if ":" in text:
        a, b = (parse_int(x, "seeds", allowed) for x in text.split(":", 1))
        return range(a, b)
    return [parse_int(x, "seeds", allowed) for x in text.split(",") if x.strip()]


def parse_vary(items: list[str]) -> dict[str, list[float]]:
    """``["b1=0.1,0.2"]`` -> ``{"b1": [0.1, 0.2]}`` (checked by the ensemble)."""
    out: dict[str, list[float]] = {}
    for item in items:
        if "=" not in item:
            raise CliError(f"--vary: {item!r} must look like NAME=V1,V2,...")
        name, values = item.split("=", 1)
        name = name.strip()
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
    return 0
