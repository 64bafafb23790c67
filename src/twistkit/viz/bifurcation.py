"""Bifurcation diagrams: simulated ``r`` against ``b1`` with the prediction eq. (29)."""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from twistkit.experiments.bifurcation import theory
from twistkit.solve.solution import Status
from twistkit.viz.common import mark_critical, param_title, pyplot, styled

__all__ = ["plot_bifurcation"]


def _base(ds: Any, name: str) -> Any:
    if f"base_{name}" in ds.attrs:
        return ds.attrs[f"base_{name}"]
    return json.loads(ds.attrs["config"])["base_params"][name]


@styled
def plot_bifurcation(ds: Any, ax: Any = None, *, finite_n: bool = True) -> Any:
    r"""Draw $r$ against $b_1$ (red dots) with $r = \sqrt{-(b_1 - b_{1c})/\beta}$ (black lines).

    Solid: the prediction of the continuum limit about its bifurcation point $b_{1q}$;
    dashed: that of $n$ nodes about their critical gain $b_{1c}(n)$; both critical gains are
    marked by vertical dash-dotted lines. Open red circles mark points that did not become
    stationary before ``t_max``; crosses mark failed points (at $r = 0$). The title names the
    model and its parameters.

    Parameters
    ----------
    ds : xarray.Dataset
        The dataset of :func:`bifurcation_diagram` (``.dataset``) or of a ``b1`` sweep.
    ax : matplotlib.axes.Axes, optional
        The axes to draw on.
    finite_n : bool
        Draw the finite-n prediction too.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.experiments.cluster import Execution
    >>> res = tk.bifurcation_diagram(tk.Params(n=64, q=1, kappa=0.5, b3=0.5), [0.40, 0.46],
    ...                              tk.RunSettings(t_end=50),
    ...                              model=tk.ModelSpec("cl", modes=16),
    ...                              execution=Execution(processes=False, workers=1,
    ...                                                  progress=False))
    >>> plot_bifurcation(res.dataset).axes[0].get_xlabel()
    '$b_1$'
    """
    if ax is None:
        fig, ax = pyplot().subplots(figsize=(6.0, 4.2), constrained_layout=True)
    else:
        fig = ax.figure
    q, kappa, sigma, b3 = (_base(ds, k) for k in ("q", "kappa", "sigma", "b3"))
    model = ds.attrs.get("model", "km")
    n = int(_base(ds, "n")) if model == "km" else None
    th = theory(int(q), float(kappa), float(sigma), float(b3), n)
    b1 = np.broadcast_to(ds["b1"], ds["r"].shape).ravel()
    r = ds["r"].values.ravel()
    ok = ds["status"].values.ravel() == Status.SUCCESS.value
    conv = ds["converged"].values.ravel() & ok
    lo, hi = float(np.min(b1)), float(np.max(b1))
    span = hi - lo or 1.0
    crit = [th.b1q] + ([th.b1c_n] if finite_n and n is not None else [])
    # the critical gains are shown when they lie within one span of the data
    near = [c for c in crit if c is not None and np.isfinite(c) and lo - span <= c <= hi + span]
    lo, hi = min([lo, *near]), max([hi, *near])
    pad = 0.02 * (hi - lo or 1.0)
    grid = np.linspace(lo - pad, hi + pad, 400)
    ax.plot(grid, th.r(grid), "k-", lw=1.2, label="theory eq. (29), CL")
    mark_critical(ax, th.b1q, "b1q", label=f"CL critical gain b1q = {th.b1q:.5g}")
    if finite_n and n is not None:
        ax.plot(grid, th.r(grid, finite_n=True), "k--", lw=1.0,
                label=f"theory eq. (29), n = {n}")
        mark_critical(ax, th.b1c_n, "b1c", label=f"n = {n} critical gain b1c = {th.b1c_n:.5g}",
                      color="tab:red")
    ax.plot(b1[conv], r[conv], "o", color="red", ms=3.5, label="simulation")
    unconv = ok & ~conv
    if unconv.any():
        ax.plot(b1[unconv], r[unconv], "o", mfc="none", mec="red", ms=5,
                label="not stationary at $t_{max}$")
    if (~ok).any():
        ax.plot(b1[~ok], np.zeros((~ok).sum()), "x", color="gray", label="failed")
    base = {"n": n, "q": int(q), "kappa": float(kappa), "sigma": float(sigma),
            "b3": float(b3)}
    ax.set_title(param_title(base, prefix="KM: " if n else "CL: "))
    ax.set_xlabel("$b_1$")
    ax.set_ylabel("$r$")
    ax.set_xlim(lo - pad, hi + pad)
    ax.set_ylim(bottom=0)
    ax.legend(frameon=False)
    return fig
