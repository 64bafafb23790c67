"""``twistkit reproduce``: the whole paper (sections 3-6) into one browser-checked report."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from twistkit.cli.base import CliError, output_args, progress_args, progress_bar
from twistkit.cli.common import print_json
from twistkit.expressions import parse_int


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "reproduce",
        help="reproduce every figure, Table 1 and the claims of sections 3-6 (HTML report)",
        description="Compute Table 1, the theory figures, all simulation figures of sections "
        "5 and 6 and the text's numerical claims, and write DIR/index.html comparing every "
        "published number with ours.  The default mode takes a few minutes on 2 cores (fewer "
        "b1 values per bifurcation diagram, listed on the report); --full is the paper's "
        "resolution.  A rerun reuses the finished simulations cached in DIR.",
    )
    p.add_argument("--full", action="store_true",
                   help="the paper's resolution (21 b1 values per bifurcation panel)")
    p.add_argument("--out", default="reproduce-out",
                   help="output folder (default %(default)s); index.html is written there")
    p.add_argument("--scheduler", default=None,
                   help="address of a Dask scheduler (default: an embedded local cluster)")
    p.add_argument("--workers", default=None,
                   help="worker processes of the embedded cluster (default: CPU count, <= 8)")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    # Testing only: a tiny configuration that still draws every figure.
    p.add_argument("--smoke", action="store_true", help=argparse.SUPPRESS)
    progress_args(p)
    p.set_defaults(func=run)
    output_args(p, out="dir")


def run(args: argparse.Namespace) -> int:
    from twistkit.reproduce import reproduce
    from twistkit.reproduce.pipeline import MAX_REPRODUCE_WORKERS

    if args.full and args.smoke:
        raise CliError("--full and --smoke exclude each other")
    workers = None if args.workers is None else parse_int(
        args.workers, "workers", f"1 <= workers <= {MAX_REPRODUCE_WORKERS}")
    mode = "full" if args.full else "smoke" if args.smoke else "default"
    with progress_bar(args, f"reproduce ({mode})", "tasks") as bar:
        res = reproduce(Path(args.out), mode=mode, scheduler=args.scheduler, workers=workers,
                        progress=bar)
    summary = {
        "index": str(res["index"]),
        "mode": mode,
        "claims_agree": res["agree"],
        "claims_evaluated": res["evaluated"],
        "claims_total": res["total"],
        "claims_groups": res["info"]["claims"].get("groups", {}),
        "timings": res["timings"],
        "missing": res["info"]["missing"],
    }
    if args.json:
        print_json(summary)
    else:
        print(f"report: {os.fspath(res['index'])}")
        groups = res["info"]["claims"].get("groups", {})
        for name, label in (("simulation", "about the simulations (sections 5-6)"),
                            ("theory", "of the theory (sections 1-4)")):
            g = groups.get(name)
            if g and g["evaluated"]:
                print(f"claims {label}: {g['agree']} of {g['evaluated']} agree")
        print(f"claims in all: {res['agree']} of {res['evaluated']} evaluated agree "
              f"({res['total']} in all)")
        print(f"wall time: {res['timings']['total_s']:.1f} s")
        for m in res["info"]["missing"]:
            print(f"missing: {m}")
    return 0
