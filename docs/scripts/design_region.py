"""The figure of docs/howto/design.md: the feasible region of ``twistkit design`` in
(b1, b3) for a 2-twisted state (n = 40, kappa = 0.4) that may settle on a modulated state of
amplitude r <= 0.2 below the critical gain, with a margin on the twisted state's side.

Usage::

    python docs/scripts/design_region.py [--force]

The PNG (``docs/assets/design-region.png``) is cached: it is redrawn only when missing, older
than this script or than ``src/twistkit/design``, or with ``--force``.  A small run: about
200 model evaluations, a few seconds.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "docs" / "assets" / "design-region.png"


def _stale() -> bool:
    if not OUT.exists():
        return True
    sources = [Path(__file__), *(ROOT / "src" / "twistkit" / "design").glob("*.py"),
               ROOT / "src" / "twistkit" / "viz" / "design.py"]
    return any(p.stat().st_mtime > OUT.stat().st_mtime for p in sources)


def main() -> None:
    if "--force" not in sys.argv and not _stale():
        print(f"{OUT.relative_to(ROOT)} is up to date")
        return
    import twistkit as tk
    from twistkit.design import DesignProblem, Objective, Requirements, design
    from twistkit.viz.design import plot_design

    prob = DesignProblem(tk.Params(n=40, q=2, kappa=0.4))
    res = design(prob, Requirements(r_max=0.2, b3_max=2.0), Objective(w=0.02))
    OUT.parent.mkdir(parents=True, exist_ok=True)
    plot_design(res, OUT)
    print(f"wrote {OUT.relative_to(ROOT)}: b1 = {res.b1:.6g}, b3 = {res.b3:.6g}, "
          f"{res.n_evaluations} evaluations")


if __name__ == "__main__":
    main()
