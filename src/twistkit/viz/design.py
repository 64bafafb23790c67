"""A control design as a figure: the feasible region in ``(b1, b3)``, each requirement's
boundary and the optimum."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from twistkit.design import DesignResult
from twistkit.viz.common import pyplot, save_figure, styled

__all__ = ["plot_design", "feasible_mask"]


def feasible_mask(result: DesignResult, b1: np.ndarray, b3: np.ndarray) -> np.ndarray:
    """Whether each ``(b1[i], b3[j])`` of the lattice meets the requirements the design
    evaluated (the linear requirements' admitted ``b1`` set, and with ``r_max`` the gains
    between the branch boundary ``b1_r(b3)`` and the critical gain).

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.design import DesignProblem, Requirements, design
    >>> res = design(DesignProblem(tk.Params(n=40, q=2, kappa=0.4)), Requirements(margin=0.1))
    >>> feasible_mask(res, np.array([0.5, 0.7]), np.array([0.0, 1.0])).tolist()
    [[False, False], [True, True]]
    """
    bd = result.boundaries
    ok1 = np.zeros(b1.size, bool)
    for lo, hi in bd.get("admitted", []):
        ok1 |= (b1 >= lo) & (b1 <= hi)
    mask = np.repeat(ok1[:, None], b3.size, axis=1)
    curve = [(c, v) for c, v in bd.get("r_max", []) if v is not None]
    if curve and bd.get("critical_gain") is not None:
        c3 = np.array([c for c, _ in curve])
        c1 = np.array([v for _, v in curve])
        edge = np.interp(b3, c3, c1, left=np.nan, right=np.nan)
        below = (b1[:, None] >= edge[None, :]) & (b1[:, None] < bd["critical_gain"])
        mask |= below & np.isfinite(edge)[None, :]
    return mask


@styled
def plot_design(result: DesignResult, path: str | os.PathLike[str] | None = None) -> Any:
    """The feasible region (shaded), each requirement's boundary (vertical lines for the
    linear requirements of the twisted state, the branch curve of ``r_max``) and the
    optimum (a star).  Returns the figure (saved atomically to ``path`` if given)."""
    plt = pyplot()
    bd = result.boundaries
    b1_top = float(bd.get("b1_range", [0, 1])[1])
    b3_top = float(bd.get("b3_range", [0, 1])[1]) or 1.0
    opt = bd.get("optimum")
    span = b1_top
    if opt is not None:
        span = min(b1_top, max(3.0 * opt[0], opt[0] + 0.5))
    b1 = np.linspace(0.0, span, 400)
    b3 = np.linspace(0.0, b3_top, 200)
    mask = feasible_mask(result, b1, b3)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    from matplotlib.colors import ListedColormap

    ax.imshow(mask.T.astype(float), origin="lower", extent=(0.0, span, 0.0, b3_top),
              aspect="auto", cmap=ListedColormap([(1, 1, 1, 0), (0.17, 0.63, 0.17, 0.3)]),
              vmin=0, vmax=1, interpolation="nearest")
    ax.fill_between([], [], color=(0.17, 0.63, 0.17, 0.3), label="feasible")
    styles = iter(["-", "--", "-.", ":"] * 4)
    for k, (label, intervals) in enumerate(bd.get("sets", {}).items()):
        ls = next(styles)
        ends = sorted({e for iv in intervals for e in iv if 0 < e < b1_top})
        for i, e in enumerate(ends):
            ax.axvline(e, color=f"C{k}", ls=ls, lw=1.4, label=label if i == 0 else None)
    curve = [(c, v) for c, v in bd.get("r_max", []) if v is not None]
    if curve:
        ax.plot([v for _, v in curve], [c for c, _ in curve], "o-", color="C5", ms=3,
                label="r-max boundary (continued branches)")
    if bd.get("critical_gain") is not None:
        ax.axvline(bd["critical_gain"], color="0.4", ls=":", lw=1, label="critical gain")
    if opt is not None:
        ax.plot([opt[0]], [opt[1]], "*", color="k", ms=14, label="optimum")
    ax.set_xlim(0, span)
    ax.set_ylim(0, b3_top)
    ax.set_xlabel("linear gain b1")
    ax.set_ylabel("cubic gain b3")
    title = result.problem + f", controlled {result.controlled}"
    if not result.feasible:
        title += " (infeasible)"
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper right")
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig
