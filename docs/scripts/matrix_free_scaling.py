"""The figure of docs/explanation/matrix-free-continuation.md: the cost of matrix-free
continuation against n, from the cached benchmark run docs/data/continuation-scaling.json
(``twistkit benchmark --only continuation-scaling --json``).

Drawn by the docs build (``tools/docs_figures.py``) through :func:`scaling_figure`;
``python docs/scripts/matrix_free_scaling.py [JSON] [PNG]`` draws it alone.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

DOCS = Path(__file__).resolve().parents[1]


def main(src: Path, dst: Path) -> None:
    scaling_figure(src).savefig(dst, dpi=120)


def scaling_figure(src: Path = DOCS / "data" / "continuation-scaling.json") -> plt.Figure:
    """Cost per Newton iteration and per step against n, with the fitted exponents."""
    res = json.loads(src.read_text())
    rows = res["rows"]
    n = np.array([r["n"] for r in rows], dtype=float)
    newton = np.array([r["newton_cpu_s_per_iteration"] for r in rows])
    step = np.array([r["step_cpu_s"] for r in rows])
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for y, label, key in ((newton, "Newton iteration", "exponent_newton"),
                          (step, "continuation step (with eigenvalues)", "exponent_step")):
        ax.loglog(n, y, "o-", label=f"{label}: $n^{{{res[key]:.2f}}}$")
    ref = step[0] * n / n[0]
    ax.loglog(n, ref, "k:", lw=1, label="$\\propto n$")
    ax.set_xlabel("$n$ (nodes)")
    ax.set_ylabel("CPU seconds")
    ax.set_title("Matrix-free continuation, the KM branch of fig. 5 (a4)", fontsize=10)
    ax.legend(fontsize=9)
    fig.tight_layout()
    return fig


if __name__ == "__main__":
    args = sys.argv[1:]
    main(Path(args[0]) if args else DOCS / "data" / "continuation-scaling.json",
         Path(args[1]) if len(args) > 1 else Path("matrix-free-scaling.png"))
