"""Command-line interface: a thin layer of subcommands over the public API.

Each subcommand lives in its own module ``twistkit.cli.<name>`` with a function
``register(subparsers)`` that adds its parser and sets ``func``; :data:`SUBCOMMANDS` lists
them.  What they share is in :mod:`twistkit.cli.base` (errors, output checks) and
:mod:`twistkit.cli.common` (model and run flags); no subcommand imports this package.
Errors are reported on one line: bad input exits with status 2, a failed run with 1, an
interrupted one (SIGINT) with 130 and a terminated one (SIGTERM) with 143, and nothing else
is printed on stderr then (:func:`main`).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import signal
import sys
import threading
import warnings
from collections.abc import Iterator
from typing import Any, NoReturn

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
    "map",
    "ensemble",
    "basin",
    "design",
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


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread like SIGINT's ``KeyboardInterrupt``, so that a
    terminated command cleans up (its cluster, its temporaries) as an interrupted one does."""


@contextlib.contextmanager
def _terminate_as_interrupt() -> Iterator[None]:
    """Raise :class:`Terminated` on SIGTERM while the block runs (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        raise Terminated()

    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


class _Warnings:
    """How a command's warnings reach stderr, one ``twistkit: warning:`` line each.

    Warnings that twistkit's own code issues (a damaged store record) are printed at once.
    ``RuntimeWarning``s (numerical: NumPy's ``overflow encountered in exp``; a parameter
    outside the theory's range) and the warnings of other libraries (``loadtxt``'s empty
    input) are held until the command ends: printed once each when it succeeds, dropped
    when it fails, since its one error line says what went wrong.
    """

    def __init__(self) -> None:
        self.held: list[str] = []

    def show(self, message: Any, category: type[Warning], filename: str, lineno: int,
             file: Any = None, line: str | None = None) -> None:
        text = f"twistkit: warning: {message}"
        if _issued_by_twistkit() and not issubclass(category, RuntimeWarning):
            print(text, file=sys.stderr)
        elif text not in self.held:
            self.held.append(text)

    def release(self) -> None:
        for text in self.held:
            print(text, file=sys.stderr)
        self.held.clear()


def _issued_by_twistkit() -> bool:
    """Whether the ``warnings.warn`` being shown was called from a twistkit module."""
    frame = sys._getframe(2)
    while frame is not None and frame.f_globals.get("__name__") == "warnings":
        frame = frame.f_back  # type: ignore[assignment]
    return frame is not None and str(frame.f_globals.get("__name__", "")).startswith(
        "twistkit.")


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``twistkit`` console script.

    Exit status: 0 on success, 2 for bad input (one line naming the flag), 1 for a run that
    failed (one line), 130 when interrupted (SIGINT: ``twistkit CMD: interrupted``) and 143
    when terminated (SIGTERM, the same line).  On failure, interruption or termination
    nothing else is printed on stderr (the held warnings of :class:`_Warnings` are dropped).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    # imported only once a command runs, so that ``twistkit --help`` stays fast
    from twistkit.experiments.simulate import SimulationError
    prog = f"twistkit {args.command}"
    shown = _Warnings()
    with warnings.catch_warnings(), _terminate_as_interrupt():
        warnings.showwarning = shown.show
        try:
            check_outputs(args)
            rc = int(args.func(args) or 0)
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
        except KeyboardInterrupt as err:
            print(f"{prog}: interrupted", file=sys.stderr)
            return 143 if isinstance(err, Terminated) else 130
        if rc == 0:
            shown.release()
        return rc
