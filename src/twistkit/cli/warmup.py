"""``twistkit warmup``: compile the kernels once after installing (no first-run compile)."""

from __future__ import annotations

import argparse
import sys

from twistkit.cli.base import progress_args, progress_bar
from twistkit.cli.common import print_json


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "warmup",
        help="compile the numba kernels into their disk cache once, after installing",
        description="A fresh checkout compiles its numba kernels on the first run (about ten "
        "seconds). This command does it now: the serial and (with more than one numba thread) "
        "the threaded compiled DOP853, and the ahead-of-time library of the serial integrator "
        "that later processes load without starting numba. Running it again only loads what "
        "is cached (well under a second). The cache lives next to the sources (or in "
        "NUMBA_CACHE_DIR when set).",
    )
    p.add_argument("--serial-only", action="store_true",
                   help="skip the threaded kernels (e.g. for machines running one thread "
                   "per process)")
    p.add_argument("--no-native", action="store_true",
                   help="do not build the ahead-of-time library (numba only)")
    p.add_argument("--json", action="store_true",
                   help="print the seconds per entry point as one JSON object")
    progress_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from twistkit.solve.kernels import coldstart, warm_up

    if coldstart.warmup_running():  # started by a first `twistkit simulate`: let it finish
        sys.stderr.write("twistkit: waiting for the background warm-up to finish\n")
        coldstart.wait_for_warmup()
    with progress_bar(args, "warmup", "steps") as bar:
        times = warm_up(parallel=False if args.serial_only else None,
                        native=not args.no_native, split=True, progress=bar)
    if args.json:
        print_json({k: round(v, 3) for k, v in times.items()})
        return 0
    total = sum(v for v in times.values())
    parts = ", ".join(f"{k} {v:.2f} s" for k, v in times.items())
    sys.stdout.write(f"twistkit kernels ready in {total:.1f} s ({parts})\n")
    return 0
