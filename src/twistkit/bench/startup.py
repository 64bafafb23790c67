"""The CLI's per-call cost: a tiny ``twistkit simulate`` against importing NumPy and numba.

:func:`bench_cli_cost` runs ``python -m twistkit simulate --n 10 --t-end 1 --json`` and
``python -c "import numpy, numba"`` in turn, ``repeats`` times each, in fresh interpreters,
and reports both medians and the median of their differences: what a call costs beyond
the imports the compiled path needs.  :func:`top_importers` reads ``python -X importtime``
of the tiny call: the modules whose imports (their own and those they trigger) took the
longest.
"""

from __future__ import annotations

import os
import re
import statistics
import subprocess
import sys
import time
from typing import Any

__all__ = ["bench_cli_cost", "top_importers", "TINY_ARGS"]

#: The tiny call.
TINY_ARGS = ("simulate", "--n", "10", "--t-end", "1", "--json")
_IMPORTS = "import numpy, numba"


def _wall(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd[1:])} failed: "
                           + (proc.stderr.strip().splitlines() or ["?"])[-1])
    return wall


def top_importers(args: tuple[str, ...] = TINY_ARGS, count: int = 10) -> list[dict[str, Any]]:
    """The ``count`` imports of ``twistkit ARGS`` with the largest cumulative time that
    are not inside another listed one's (``python -X importtime``; milliseconds)."""
    proc = subprocess.run([sys.executable, "-X", "importtime", "-m", "twistkit", *args],
                          capture_output=True, text=True, timeout=600)
    rows = []
    for line in proc.stderr.splitlines():
        m = re.match(r"import time:\s+(\d+) \|\s+(\d+) \|( *)(\S+)", line)
        if m:
            rows.append((int(m.group(2)), len(m.group(3)) // 2, m.group(4)))
    # each import's parent is the next row with a smaller depth (importtime lists children
    # first); report the imports whose parent is outside twistkit, or none
    out: list[dict[str, Any]] = []
    for i, (cum, depth, name) in enumerate(rows):
        parent = next((r for r in rows[i + 1:] if r[1] < depth), None)
        if name.startswith("twistkit") and parent is not None:
            continue
        if parent is not None and not parent[2].startswith("twistkit"):
            continue
        out.append({"module": name, "cumulative_ms": round(cum / 1000, 1),
                    "imported_by": parent[2] if parent else None})
    return sorted(out, key=lambda r: -float(r["cumulative_ms"]))[:count]


def bench_cli_cost(repeats: int = 5) -> dict[str, Any]:
    """Median wall times of the tiny call and of the imports, taken in turn (seconds)."""
    tiny = [sys.executable, "-m", "twistkit", *TINY_ARGS]
    base = [sys.executable, "-c", _IMPORTS]
    _wall(tiny)  # the kernels' cache filled, so every timed call is a warm one
    a, b = [], []
    for _ in range(max(3, repeats)):
        a.append(_wall(tiny))
        b.append(_wall(base))
    return {"args": " ".join(TINY_ARGS), "baseline": _IMPORTS, "repeats": len(a),
            "tiny_s": round(statistics.median(a), 3),
            "imports_s": round(statistics.median(b), 3),
            "beyond_imports_s": round(statistics.median([x - y for x, y in zip(a, b, strict=True)]),
                                     3),
            "tiny_runs_s": [round(x, 3) for x in a], "imports_runs_s": [round(x, 3) for x in b],
            "loadavg": [round(x, 2) for x in os.getloadavg()],
            "top_importers": top_importers()}
