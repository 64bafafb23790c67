"""The figure of docs/howto/design.md: the feasible region of ``twistkit design`` in
(b1, b3) for a 2-twisted state (n = 40, kappa = 0.4) that may settle on a modulated state of
amplitude r <= 0.2 below the critical gain, with a margin on the twisted state's side.

Drawn by the docs build (``tools/docs_figures.py``, cached with the other figures) through
:func:`design_region_figure`; ``python docs/scripts/design_region.py OUT.png`` draws it alone.
A small run: about 200 model evaluations, a few seconds.
"""

from __future__ import annotations

import sys


def design_region_figure():
    """The feasible region and the optimum (a matplotlib Figure)."""
    import twistkit as tk
    from twistkit.design import DesignProblem, Objective, Requirements, design
    from twistkit.viz.design import plot_design

    prob = DesignProblem(tk.Params(n=40, q=2, kappa=0.4))
    res = design(prob, Requirements(r_max=0.2, b3_max=2.0), Objective(w=0.02))
    return plot_design(res)


if __name__ == "__main__":
    design_region_figure().savefig(sys.argv[1] if len(sys.argv) > 1 else "design-region.png",
                                   dpi=120)
