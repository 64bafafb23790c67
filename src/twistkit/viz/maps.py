"""Drawing a stability map: its regions, the curves bounding them, the codimension-two
points labelled, and optionally a sweep's final states over it."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from twistkit.continuation.maps import REGIONS, StabilityMap
from twistkit.errors import ParameterError

__all__ = ["plot_map", "open_map_sweep", "CODIM2_LABELS"]

#: Short labels of the codimension-two points on a map.
CODIM2_LABELS = {"degenerate-pitchfork": "DP", "bautin": "GH", "mode-interaction": "MI",
                 "zero-hopf": "ZH", "hopf-hopf": "HH", "bogdanov-takens": "BT", "cusp": "CP"}
_COLOURS = {0: "#f2f2f2", 1: "#9ecae1", 2: "#fdd49e", 3: "#c7e9c0"}
_TEXT = {0: "none stable", 1: "twisted stable", 2: "branch stable",
         3: "both stable (hysteresis)"}


def open_map_sweep(path: str | os.PathLike, x: str, y: str, *, name: str = "overlay_sweep"):
    """The sweep store at ``path`` (``twistkit sweep --out``) as a Dataset over ``x`` and
    ``y``; one-line :class:`~twistkit.errors.ParameterError` naming ``name`` otherwise.

    Examples
    --------
    >>> import tempfile
    >>> open_map_sweep(tempfile.mkdtemp(), "b1", "b3")
    Traceback (most recent call last):
    ...
    twistkit.errors.ParameterError: overlay_sweep = '...' is not a sweep store...
    """
    from twistkit.experiments.sweep import open_sweep

    store = Path(path)
    allowed = f"a sweep store over {x} and {y} (twistkit sweep --grid {x}=... --grid {y}=...)"
    if not (store / "sweep.json").exists():
        raise ParameterError(name, str(path), allowed, "not a sweep store")
    try:
        ds = open_sweep(store)
    except Exception as err:  # noqa: BLE001 - a damaged store raises anything
        raise ParameterError(name, str(path), allowed,
                             f"unreadable ({type(err).__name__})") from None
    if x not in ds.dims or y not in ds.dims or "r" not in ds:
        raise ParameterError(name, str(path), allowed,
                             f"a sweep over {', '.join(map(str, ds.dims)) or 'nothing'}")
    return ds


def plot_map(smap: StabilityMap, *, sweep: Any = None, ax: Any = None, threshold: float = 0.05):
    """The regions of ``smap`` (colours), its curves (lines) and codimension-two points
    (labelled dots); ``sweep`` (:func:`open_map_sweep`) adds its final states: circles
    where ``r < threshold`` (the twisted state), crosses elsewhere.  Returns the figure.

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.continuation.maps import MapOptions, stability_map
    >>> m = stability_map(tk.ContinuumProblem(tk.Params(q=1, kappa=0.4), modes=16),
    ...                   MapOptions(("b1", 0.0, 0.5), ("b3", 0.0, 1.0), 11))
    >>> len(plot_map(m).axes)
    1
    """
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    fig = None
    if ax is None:
        fig, ax = plt.subplots(figsize=(6.4, 4.8))
    else:
        fig = ax.figure
    cmap = ListedColormap([_COLOURS[k] for k in sorted(REGIONS)])
    ax.pcolormesh(smap.xs, smap.ys, smap.regions, cmap=cmap,
                  norm=BoundaryNorm([-0.5, 0.5, 1.5, 2.5, 3.5], cmap.N), shading="nearest")
    styles = {"pitchfork": ("k", "-"), "hopf": ("tab:purple", "-"), "fold": ("tab:red", "--"),
              "branch-point": ("tab:green", ":")}
    drawn: set[str] = set()
    for cv in smap.curves.curves:
        colour, style = styles.get(cv.kind, ("k", "-"))
        label = None if cv.kind in drawn else f"{cv.kind} curve"
        drawn.add(cv.kind)
        ax.plot(cv.values, cv.values2, color=colour, ls=style, lw=1.5, label=label)
    for pt in smap.curves.codim2:
        ax.plot(pt.value, pt.value2, "o", color="k", ms=5)
        ax.annotate(CODIM2_LABELS.get(pt.kind, pt.kind), (pt.value, pt.value2),
                    textcoords="offset points", xytext=(5, 4), fontsize=9)
    if sweep is not None:
        r = np.asarray(sweep["r"].transpose("b1", smap.y).values, float)
        bx, by = np.meshgrid(sweep["b1"].values, sweep[smap.y].values, indexing="ij")
        low = r < threshold
        ax.plot(bx[low], by[low], "o", mfc="none", mec="tab:blue", ms=4, label="sweep: r < "
                f"{threshold:g}")
        ax.plot(bx[~low], by[~low], "x", color="tab:orange", ms=4,
                label=f"sweep: r >= {threshold:g}")
    handles = [Patch(color=_COLOURS[k], label=_TEXT[k]) for k in sorted(REGIONS)
               if np.any(smap.regions == k)]
    lines, _ = ax.get_legend_handles_labels()
    ax.legend(handles=handles + lines, loc="best")
    ax.set_xlabel("$b_1$")
    ylabel = {"b3": "$b_3$", "sigma": r"$\sigma$", "kappa": r"$\kappa$",
              "delay": r"$\tau$"}[smap.y]
    ax.set_ylabel(ylabel)
    ax.set_xlim(smap.xs[0], smap.xs[-1])
    ax.set_ylim(smap.ys[0], smap.ys[-1])
    ax.set_title(f"stability map in ($b_1$, {ylabel}), {smap.curves.model}")
    return fig
