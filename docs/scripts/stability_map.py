"""The figure of docs/howto/stability-map.md: the (b1, b3) stability map of the continuum
limit (q = 1, kappa = 0.4, 32 modes), drawn from the continued curves.

Run ``python docs/scripts/stability_map.py OUT.png``; the site build calls
:func:`stability_map_figure` through ``tools/docs_figures.py``.
"""

from __future__ import annotations

import sys

import twistkit as tk
from twistkit.continuation.maps import MapOptions, stability_map
from twistkit.viz.maps import plot_map


def stability_map_figure():
    """The map's figure (matplotlib)."""
    prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4), modes=32)
    smap = stability_map(prob, MapOptions(("b1", 0.0, 0.5), ("b3", 0.0, 1.0), 201))
    return plot_map(smap)


if __name__ == "__main__":
    stability_map_figure().savefig(sys.argv[1], dpi=110, bbox_inches="tight")
