"""The README's CLI tour works when pasted into a fresh shell after the first set-up command.

The commands are checked without running them (``tools/readme_tour.py`` runs them): the tour
activates the virtual environment the set-up command made, every ``twistkit`` command parses
with the real parser, and every file a command reads is written by an earlier command.
"""

from __future__ import annotations

import importlib.util
import re
import shlex
import sys
from pathlib import Path

import pytest

from twistkit.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("readme_tour", ROOT / "tools" / "readme_tour.py")
assert _spec is not None and _spec.loader is not None
tour = importlib.util.module_from_spec(_spec)
sys.modules["readme_tour"] = tour
_spec.loader.exec_module(tour)

COMMANDS = tour.commands()
TWISTKIT = [c for c in COMMANDS if c.startswith("twistkit ")]

#: Flags whose value is a file a command writes, and flags whose value it reads.
WRITES = ("--out", "--plot")
READS = ("--adjacency",)


def test_tour_activates_the_environment_first() -> None:
    assert COMMANDS[0] == "source .venv/bin/activate"
    others = [c for c in COMMANDS[1:] if not c.startswith(("twistkit ", "python "))]
    assert others == []


def test_tour_is_long_enough_to_cover_every_subcommand() -> None:
    used = {shlex.split(c)[1] for c in TWISTKIT}
    expected = {"simulate", "plot", "theory", "table1", "sweep", "bifurcation", "continue",
                "ensemble", "basin", "convergence", "benchmark", "warmup", "reproduce"}
    assert expected <= used


@pytest.mark.parametrize("command", TWISTKIT)
def test_tour_command_parses(command: str) -> None:
    args = build_parser().parse_args(shlex.split(command)[1:])
    assert callable(args.func)


def _read_files(words: list[str]) -> list[str]:
    files = [words[i + 1] for i, w in enumerate(words[:-1]) if w in READS]
    files += [w.split("=", 1)[1] for w in words if w.startswith(tuple(f + "=" for f in READS))]
    files += [w.removeprefix("file:") for w in words if w.startswith("file:")]
    if words[1] == "plot":
        files.append(words[2])
    return files


def test_every_file_read_is_written_before() -> None:
    written: set[str] = set()
    for command in COMMANDS:
        words = shlex.split(command)
        if words[0] == "twistkit":
            for path in _read_files(words):
                assert path in written, f"{path!r} is read by {command!r} before it is written"
            written |= {words[i + 1] for i, w in enumerate(words[:-1]) if w in WRITES}
        elif words[0] == "python":  # python -c "...": the file names it writes, quoted
            written |= set(re.findall(r"write\w*\(['\"]([\w./-]+)['\"]", words[2]))


def test_reader_sees_continuation_lines_and_comments() -> None:
    text = ("## A tour of the CLI\n\n```bash\n# a comment\ntwistkit simulate --q 2 \\\n"
            "    --b1 0.5   # trailing\n\ntwistkit table1\n```\n")
    assert tour.commands(text) == ["twistkit simulate --q 2 --b1 0.5", "twistkit table1"]
