"""Basins of attraction as figures: the winding-number distribution and the target's fraction
against a swept parameter, with Wilson 95 % intervals."""

from __future__ import annotations

import itertools
import os
from typing import Any

import numpy as np

from twistkit.experiments.basin import BasinGridResult, BasinResult
from twistkit.graphs import ring_radius
from twistkit.viz.common import pyplot, save_figure

__all__ = ["plot_winding_distribution", "plot_target_fraction"]


def plot_winding_distribution(result: BasinResult,
                              path: str | os.PathLike[str] | None = None) -> Any:
    """Bar chart of the fraction of samples per winding number (all settled kinds) with
    Wilson 95 % intervals; unsettled samples are stated in the title.  Returns the figure
    (saved atomically to ``path`` if given)."""
    plt = pyplot()

    ws = np.unique(result.winding[result.settled]) if result.settled.any() else np.array([0])
    frs = [result.fraction(int(w), None) for w in ws]
    f = np.array([x["fraction"] for x in frs])
    lo = np.array([x["ci"][0] for x in frs])
    hi = np.array([x["ci"][1] for x in frs])
    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.bar(ws, f, color="C0", alpha=0.7)
    ax.errorbar(ws, f, yerr=[f - lo, hi - f], fmt="none", ecolor="k", capsize=3)
    p = result.params
    ax.set_xlabel("winding number of the final state")
    ax.set_ylabel("fraction of samples")
    ax.set_title(f"n={p.n}, p={ring_radius(p.n, p.kappa)}, sigma={p.sigma:.3g}, "
                 f"b1={p.b1:g}, b3={p.b3:g}; {result.samples} samples, "
                 f"{result.unclassified} unsettled", fontsize=8)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_target_fraction(grid: BasinGridResult, path: str | os.PathLike[str] | None = None,
                         *, reference: float | None = None, xlabel: str | None = None) -> Any:
    """The target's basin fraction against the first swept parameter (one line per value
    of the others) with Wilson 95 % bands; ``reference`` draws a vertical line (e.g. b1q)."""
    plt = pyplot()

    f, lo, hi = grid.target_fraction()
    shape = tuple(len(grid.values[k]) for k in grid.names)
    x = grid.values[grid.names[0]]
    f, lo, hi = (a.reshape(shape[0], -1) for a in (f, lo, hi))
    rest = list(itertools.product(*(grid.values[k] for k in grid.names[1:])))
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for j in range(f.shape[1]):
        label = ", ".join(f"{k}={v:.4g}" for k, v in zip(grid.names[1:], rest[j], strict=True))
        ax.plot(x, f[:, j], "o-", ms=3, label=label or None)
        ax.fill_between(x, lo[:, j], hi[:, j], alpha=0.2)
    if reference is not None:
        ax.axvline(reference, color="k", ls="--", lw=0.8)
    ax.set_xlabel(xlabel or grid.names[0])
    ax.set_ylabel("target's basin fraction")
    ax.set_ylim(-0.02, 1.02)
    if f.shape[1] > 1:
        ax.legend(fontsize=7)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig
