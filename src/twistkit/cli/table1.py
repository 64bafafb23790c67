"""``twistkit table1``: the paper's Table 1 recomputed, beside the published values."""

from __future__ import annotations

import argparse
import sys

from twistkit.cli.common import print_json
from twistkit.expressions import parse_int


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "table1",
        help="the paper's Table 1 recomputed beside the published values",
        description="Every entry of Table 1 (the constants of the normal form at kappa = 0.4, 0.5) "
        "as published and as computed by twistkit; entries differing by more than half a unit "
        "of the last printed digit are flagged.",
    )
    fmt = p.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true", help="JSON list of rows on stdout")
    fmt.add_argument("--csv", action="store_true", help="CSV on stdout")
    p.add_argument("--precision", default="5", help="decimals shown for our values (default 5)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from twistkit.theory.table1 import format_table1_csv, format_table1_text, table1

    rows = table1(precision=parse_int(args.precision, "precision", "an integer 0..15"))
    if args.json:
        print_json(rows)
    elif args.csv:
        sys.stdout.write(format_table1_csv(rows))
    else:
        sys.stdout.write(format_table1_text(rows))
    return 0
