"""What every subcommand shares with :func:`twistkit.cli.main`: the one-line errors and the
declared output locations, and the ``--progress`` flag of the long commands.

:class:`CliError` is bad command-line input that is not a
:class:`~twistkit.errors.ParameterError`; :func:`format_parameter_error` turns a library
error, which names a parameter, into the flag that set it; :func:`output_args` declares a
subcommand's output flags and :func:`check_outputs` checks them before the command runs;
:func:`progress_args` adds ``--progress/--no-progress`` and :func:`progress_bar` builds the
bar it asks for.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from twistkit.errors import ParameterError

if TYPE_CHECKING:
    from twistkit.progress import Progress

__all__ = ["CliError", "format_parameter_error", "output_args", "check_outputs", "clip",
           "flag_name", "flag_names", "figure_path", "FIGURE_SUFFIXES", "progress_args",
           "progress_bar"]

#: Formats of the figures the subcommands write.
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


class CliError(Exception):
    """Bad command-line input that is not a :class:`ParameterError` (exit status 2)."""


def flag_name(name: str, renamed: Mapping[str, str] | None = None) -> str:
    """The flag of a library parameter name: ``"t_end"`` -> ``"--t-end"``, unless the
    subcommand names it otherwise (``renamed``, :func:`flag_names`); a name that is not an
    identifier is kept as it is.

    Examples
    --------
    >>> flag_name("t_end"), flag_name("kernel.ell"), flag_name("threads", {"threads": "--tt"})
    ('--t-end', 'kernel.ell', '--tt')
    """
    if renamed and name in renamed:
        return renamed[name]
    return "--" + name.replace("_", "-") if name.replace("_", "").isalnum() else name


def flag_names(parser: argparse.ArgumentParser, **renamed: str) -> None:
    """Declare the flags of a subcommand whose names differ from the library's parameter
    names (``threads="--task-threads"``): its error lines name those flags."""
    parser.set_defaults(_flag_names={**(parser.get_default("_flag_names") or {}), **renamed})


def format_parameter_error(err: ParameterError, renamed: Mapping[str, str] | None = None) -> str:
    """``--kappa: 0.7 is out of range; allowed: 0 < kappa <= 1/2`` (a huge value is cut);
    ``renamed`` as for :func:`flag_name`.

    Examples
    --------
    >>> format_parameter_error(ParameterError("t_end", -1.0, "t_end > 0"))
    '--t-end: -1.0 is out of range; allowed: t_end > 0'
    """
    reason = getattr(err, "reason", None) or "invalid"
    return (f"{flag_name(err.name, renamed)}: {clip(repr(err.value), 120)} is {reason}; "
            f"allowed: {err.allowed}")


def output_args(parser: argparse.ArgumentParser, **kinds: str) -> None:
    """Declare a subcommand's output flags (``dest="file"`` or ``"dir"``): :func:`main`
    checks every one with :func:`twistkit.io.output_path_problem` before the command runs."""
    parser.set_defaults(_outputs=dict(kinds))


def check_outputs(args: argparse.Namespace) -> None:
    """Check the declared output locations of ``args`` (exit status 2 on a bad one)."""
    from twistkit.io import output_path_problem

    for dest, kind in getattr(args, "_outputs", {}).items():
        value = getattr(args, dest, None)
        if value is None:
            continue
        problem = output_path_problem(value, kind)
        if problem is not None:
            allowed = ("a file path in a writable folder" if kind == "file"
                       else "a writable directory (existing or to be created)")
            raise ParameterError(dest, str(value), allowed, problem)


def clip(text: str, limit: int = 200) -> str:
    """``text`` cut to ``limit`` characters (error lines never echo huge inputs in full).

    Examples
    --------
    >>> clip("x" * 300, 40)
    'xxxxxxxxxxxxxxxxxxxx... (300 chars)'
    """
    text = str(text).replace("\n", " ")
    return text if len(text) <= limit else text[: limit - 20] + f"... ({len(text)} chars)"


def figure_path(value: str | None, flag: str = "--plot") -> Path | None:
    """The figure file of ``flag`` (``None`` when not given): a ``.png``, ``.pdf`` or
    ``.svg`` path that is not a directory (:class:`CliError` otherwise).

    Examples
    --------
    >>> figure_path("fig.svg"), figure_path(None)
    (PosixPath('fig.svg'), None)
    """
    if value is None:
        return None
    path = Path(value)
    if path.suffix.lower() not in FIGURE_SUFFIXES:
        raise CliError(f"{flag}: {value!r} must end with .png, .pdf or .svg")
    if path.is_dir():
        raise CliError(f"{flag}: {value!r} is a directory")
    return path


def progress_args(parser: argparse.ArgumentParser) -> None:
    """``--progress/--no-progress``: a progress bar on stderr (default: only when stderr is
    a terminal); the same flag on every long command, read by :func:`progress_bar`."""
    parser.add_argument(
        "--progress", action=argparse.BooleanOptionalAction, default=None,
        help="draw a progress bar with counts and time left on stderr (default: when stderr "
        "is a terminal; stdout is never touched); --no-progress: never")


def progress_bar(args: argparse.Namespace, desc: str, unit: str = "",
                 total: float | None = None, auto_delay: float = 0.0) -> Progress:
    """The :class:`~twistkit.progress.Progress` that ``--progress`` asks for, on stderr:
    forced on or off by the flag, else drawn when stderr is a terminal, and then only once
    the work has taken ``auto_delay`` seconds (a quick run leaves no bar behind).

    Examples
    --------
    >>> bar = progress_bar(argparse.Namespace(progress=False), "sweep", "points")
    >>> bar.enabled, bar.desc, bar.unit
    (False, 'sweep', 'points')
    """
    from twistkit.progress import Progress

    forced = getattr(args, "progress", None)
    return Progress(total, desc=desc, enabled=forced, unit=unit,
                    delay=auto_delay if forced is None else 0.0)
