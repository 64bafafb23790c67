"""Run the benchmark suite and write docs/performance.md's tables and docs/img/perf_rhs.png.

``python benchmarks/run_benchmarks.py [--quick] [--json] [...]`` is ``twistkit benchmark``
with ``--markdown docs/benchmark-results.md --plot docs/img/perf_rhs.png`` as defaults
(paths relative to the repository root); every other flag is passed through.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from twistkit.cli import main  # noqa: E402

if __name__ == "__main__":
    argv = sys.argv[1:]
    if "--markdown" not in argv:
        argv += ["--markdown", str(ROOT / "docs" / "benchmark-results.md")]
    if "--plot" not in argv:
        argv += ["--plot", str(ROOT / "docs" / "img" / "perf_rhs.png")]
    sys.exit(main(["benchmark", *argv]))
