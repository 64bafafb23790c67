"""Basins of attraction as figures: the winding-number distribution and the target's fraction
against a swept parameter, with Wilson 95 % intervals."""

from __future__ import annotations

import itertools
import os
from typing import Any

import numpy as np

from twistkit.experiments.basin import BasinGridResult, BasinResult
from twistkit.graphs import ring_radius
from twistkit.viz.common import mark_critical, param_title, pyplot, save_figure, styled

__all__ = ["plot_winding_distribution", "plot_target_fraction"]


@styled
def plot_winding_distribution(result: BasinResult,
                              path: str | os.PathLike[str] | None = None) -> Any:
    """Bar chart of the fraction of samples per winding number, with Wilson 95 % intervals.

    All settled kinds count; unsettled samples are stated in the title.

    Parameters
    ----------
    result : BasinResult
        The samples (:func:`run_basin`).
    path : str or os.PathLike, optional
        Where to save the figure (atomically, with provenance).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import twistkit as tk
    >>> p = tk.Params(n=20, q=1, kappa=1 / 20, sigma=0.0, b1=0.0, b3=0.0)
    >>> fig = plot_winding_distribution(tk.run_basin(p, tk.BasinOptions(samples=8, seed=1)))
    >>> fig.axes[0].get_xlabel()
    'winding number of the final state'
    """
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
    ax.set_title(param_title(p.to_dict(), extra=f" (p={ring_radius(p.n, p.kappa)})\n"
                             f"{result.samples} samples, {result.unclassified} unsettled"))
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def _critical_b1(params: Any) -> float | None:
    """The finite-n critical gain of the twisted state (``None`` where theory has none)."""
    try:
        from twistkit.theory.spectrum import finite_n_critical_b1

        b1c, _ = finite_n_critical_b1(params.n, params.q, params.kappa, params.sigma)
    except Exception:  # noqa: BLE001 - no marker where the theory does not apply
        return None
    return None if b1c is None else float(b1c)


def _full_grid(grid: BasinGridResult) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The target's fraction and interval at every grid point (C order), NaN where a point
    of an unfinished store has no result."""
    combos = list(itertools.product(*(grid.values[k] for k in grid.names)))
    out = np.full((3, len(combos)), np.nan)
    if grid.results:
        f, lo, hi = grid.target_fraction()
        where = {tuple(float(v) for v in c): i for i, c in enumerate(combos)}
        for j, pt in enumerate(grid.points):
            i = where.get(tuple(float(pt[k]) for k in grid.names))
            if i is not None:
                out[:, i] = f[j], lo[j], hi[j]
    return out[0], out[1], out[2]


@styled
def plot_target_fraction(grid: BasinGridResult, path: str | os.PathLike[str] | None = None,
                         *, reference: float | None = None, xlabel: str | None = None) -> Any:
    """The target's basin fraction against the first swept parameter, with Wilson 95 % bands.

    One line per value of the other swept parameters. ``reference`` draws a vertical line
    (e.g. at $b_{1q}$); without it, a grid along ``b1`` is marked at the twisted state's
    finite-n critical gain $b_{1c}$. The title names the parameters held fixed.

    Parameters
    ----------
    grid : BasinGridResult
        The grid (:func:`run_basin_grid`, :func:`open_basin_store`).
    path : str or os.PathLike, optional
        Where to save the figure.
    reference : float, optional
        Position of a vertical reference line.
    xlabel : str, optional
        Label of the horizontal axis (default: the parameter's name).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> from twistkit.experiments.basin import BasinGridResult
    >>> g = BasinGridResult(("b1",), {"b1": np.array([0.1, 0.2])}, [], [])
    >>> plot_target_fraction(g).axes[0].get_xlabel()
    'b1'
    """
    plt = pyplot()

    f, lo, hi = _full_grid(grid)
    shape = tuple(len(grid.values[k]) for k in grid.names)
    x = grid.values[grid.names[0]]
    f, lo, hi = (a.reshape(shape[0], -1) for a in (f, lo, hi))
    rest = list(itertools.product(*(grid.values[k] for k in grid.names[1:])))
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for j in range(f.shape[1]):
        label = ", ".join(f"{k}={v:.4g}" for k, v in zip(grid.names[1:], rest[j], strict=True))
        ax.plot(x, f[:, j], "o-", ms=3, label=label or None)
        ax.fill_between(x, lo[:, j], hi[:, j], alpha=0.2)
    base = grid.results[0].params.to_dict() if grid.results else {}
    if reference is not None:
        mark_critical(ax, reference, "reference")
    elif grid.names[0] == "b1" and grid.results:
        p0 = grid.results[0].params
        b1c = _critical_b1(p0) if set(grid.names[1:]) <= {"b3", "spread"} else None
        mark_critical(ax, b1c, "b1c", label=None if b1c is None else
                      f"critical gain b1c = {b1c:.5g} (theory)")
    ax.set_xlabel(xlabel or grid.names[0])
    ax.set_ylabel("target's basin fraction")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(param_title(base, skip=grid.names, prefix="basin of the target: ",
                             extra=f"; swept: {', '.join(grid.names)}"))
    if ax.get_legend_handles_labels()[0]:
        ax.legend()
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig
