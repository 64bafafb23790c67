"""Command-line interface: a thin layer of subcommands over the public API.

Each subcommand lives in its own module ``twistkit.cli.<name>`` with a function
``register(subparsers)`` that adds its parser and sets ``func``; :data:`SUBCOMMANDS` lists
them.  What they share is in :mod:`twistkit.cli.base` (errors, output checks) and
:mod:`twistkit.cli.common` (model and run flags); no subcommand imports this package.
Errors are reported on one line: bad input exits with status 2, a failed run with 1.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from typing import NoReturn

from twistkit.cli.base import CliError, check_outputs, clip, format_parameter_error
from twistkit.errors import InputError, ParameterError

__all__ = ["main", "build_parser", "SUBCOMMANDS"]

#: Subcommand modules, in the order ``--help`` lists them.
SUBCOMMANDS = [
    "reproduce",
    "simulate",
    "plot",
    "theory",
    "table1",
    "sweep",
    "bifurcation",
    "continue_",
    "ensemble",
    "basin",
    "convergence",
    "benchmark",
    "warmup",
]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, exit 2, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The `twistkit` parser with every subcommand of :data:`SUBCOMMANDS` registered."""
    from twistkit import __version__

    parser = _Parser(
        prog="twistkit",
        description="Feedback control of twisted states in Kuramoto oscillator networks.",
    )
    parser.add_argument("--version", action="version", version=f"twistkit {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in SUBCOMMANDS:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    return parser


def _showwarning(message, category, filename, lineno, file=None, line=None):
    print(f"twistkit: warning: {message}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``twistkit`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    # imported only once a command runs, so that ``twistkit --help`` stays fast
    from twistkit.experiments.simulate import SimulationError
    prog = f"twistkit {args.command}"
    warnings.showwarning = _showwarning
    try:
        check_outputs(args)
        return int(args.func(args) or 0)
    except ParameterError as err:
        line = format_parameter_error(err, getattr(args, "_flag_names", None))
        print(f"{prog}: error: {clip(line, 400)}", file=sys.stderr)
        return 2
    except (CliError, InputError) as err:
        print(f"{prog}: error: {clip(str(err), 400)}", file=sys.stderr)
        return 2
    except SimulationError as err:
        print(f"{prog}: error: {clip(str(err), 400)}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # e.g. `twistkit table1 | head`: the reader went away
        import os

        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except OSError as err:  # a write (or read) failure that the checks could not foresee
        where = f": {err.filename}" if getattr(err, "filename", None) else ""
        print(f"{prog}: error: {clip(err.strerror or str(err))}{clip(where)}",
              file=sys.stderr)
        return 1
    except MemoryError:
        print(f"{prog}: error: out of memory (use a smaller size)", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
