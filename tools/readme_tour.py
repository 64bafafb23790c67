"""The README's CLI tour as data, and a runner that pastes it into a fresh shell.

``commands()`` returns the tour's commands (continuation lines joined, comments dropped) in
the order the README lists them; ``tests/test_readme_tour.py`` checks them without running
them (every ``twistkit`` command parses, every file a command reads is shipped or written by
an earlier command).  Run as a script, it executes the tour in a temporary directory with the
repository's ``.venv`` activated, one command at a time, and prints each command's exit
status and wall time::

    .venv/bin/python tools/readme_tour.py [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
HEADING = "## A tour of the CLI"


def tour_block(text: str | None = None) -> str:
    """The first ``bash`` code block after the tour's heading."""
    text = README.read_text() if text is None else text
    start = text.index(HEADING)
    match = re.search(r"```bash\n(.*?)```", text[start:], flags=re.S)
    if match is None:
        raise ValueError("README: the tour has no bash block")
    return match.group(1)


def commands(text: str | None = None) -> list[str]:
    """The tour's shell commands, continuation lines joined and comments removed."""
    out: list[str] = []
    pending = ""
    for raw in tour_block(text).splitlines():
        line = raw.rstrip()
        if not pending and (not line.strip() or line.lstrip().startswith("#")):
            continue
        if line.endswith("\\"):
            pending += line[:-1].strip() + " "
            continue
        full = (pending + line.strip()).strip()
        pending = ""
        words = shlex.split(full, comments=True)
        if words:
            out.append(shlex.join(words))
    return out


def run(repo: Path = ROOT) -> list[dict[str, object]]:
    """Run every tour command in a fresh temporary directory; stop at the first failure."""
    rows: list[dict[str, object]] = []
    activate = f"source {shlex.quote(str(repo / '.venv/bin/activate'))}"
    env = {k: v for k, v in os.environ.items() if k != "VIRTUAL_ENV"}
    with tempfile.TemporaryDirectory(prefix="twistkit-tour-") as tmp:
        for cmd in commands():
            if cmd.startswith("source "):
                continue
            t0 = time.perf_counter()
            proc = subprocess.run(
                ["bash", "-c", f"{activate} && {cmd}"],
                cwd=tmp, env=env, capture_output=True, text=True,
            )
            wall = time.perf_counter() - t0
            rows.append({"command": cmd, "rc": proc.returncode, "wall_s": round(wall, 2),
                         "stderr_tail": proc.stderr.strip().splitlines()[-3:]})
            print(f"{proc.returncode:3d} {wall:7.1f} s  {cmd}", file=sys.stderr, flush=True)
            if proc.returncode != 0:
                break
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = parser.parse_args()
    rows = run()
    if args.json:
        print(json.dumps(rows, indent=1))
    return 0 if rows and all(r["rc"] == 0 for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
