"""The measured convergence of networks to the continuum limit, as a figure."""

from __future__ import annotations

from typing import Any

import numpy as np

from twistkit.viz.common import param_title, pyplot, save_figure, styled

__all__ = ["plot_convergence"]


@styled
def plot_convergence(res: Any, path: Any = None, ax: Any = None) -> Any:
    """Log-log error against $n$, and the critical gain against $n$, of a convergence study.

    Parameters
    ----------
    res : ConvergenceResult
        The study (:func:`convergence_study`).
    path : str or os.PathLike, optional
        Where to save the figure (atomically, provenance in the PNG/PDF metadata).
    ax : matplotlib.axes.Axes, optional
        Draw only the error panel, on these axes.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import math, twistkit as tk
    >>> from twistkit.experiments.convergence_options import StudyNetworks, StudyRuns
    >>> p = tk.Params(q=1, kappa=0.4, sigma=math.pi / 6, b1=0.3, b3=0.5)
    >>> opts = tk.ConvergenceOptions(StudyNetworks(ns=[32, 64]), StudyRuns(t_end=2))
    >>> fig = plot_convergence(tk.convergence_study(p, "ring", opts))
    >>> len(fig.axes)
    2
    """
    plt = pyplot()

    n = np.asarray(res.n, dtype=float)
    if ax is None:
        fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 4.2))
    else:
        fig, ax2 = ax.figure, None
    err = np.asarray(res.error)
    ax.errorbar(n, err, yerr=np.asarray(res.error_std) if res.seeds > 1 else None,
                fmt="o-", color="C0", capsize=3,
                label=rf"$\max_t\|u_n-u\|_{{L^2}}$ (rate {res.rate:.2f})")
    ax.errorbar(n, res.error_nodal,
                yerr=np.asarray(res.error_nodal_std) if res.seeds > 1 else None,
                fmt="s--", color="C1", capsize=3,
                label=f"nodal distance (rate {res.rate_nodal:.2f})")
    ax.plot(n, res.error_projection, ":", color="0.5",
            label="step-function floor of the CL")
    ref = res.prefactor * n ** (-res.rate)
    ax.plot(n, ref, "-", color="C0", alpha=0.3, lw=4)
    ax.plot(n, err[0] * (n / n[0]) ** -1.0, "k-", lw=0.8, alpha=0.6, label=r"$\propto n^{-1}$")
    _n_axis(ax, n)
    ax.set_yscale("log")
    ax.set_ylabel(f"max over t in [0, {res.t_end:g}]")
    p = res.params
    extra = f", {res.seeds} seeds" if res.seeds > 1 else ""
    ax.set_title(param_title(p.to_dict(), skip=("n",), prefix=f"{res.graph}: ", extra=extra))
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    if ax2 is not None:
        cb = [np.nan if c is None else c for c in res.critical_b1]
        ax2.plot(n, cb, "o-", label="finite-n critical b1")
        ax2.axhline(res.critical_b1_cl, color="k", lw=0.8, gid="critical:b1q",
                    label=f"CL: b1q = {res.critical_b1_cl:.4g} (l={res.critical_mode_cl})")
        _n_axis(ax2, n)
        ax2.set_ylabel("critical b1")
        ax2.set_title("critical gain against n")
        ax2.legend()
        ax2.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, graph=res.graph, params=res.params.to_dict(), rate=res.rate)
    return fig


def _n_axis(ax: Any, n: np.ndarray) -> None:
    """Log axis in ``n`` labelled at the sizes themselves."""
    from matplotlib.ticker import FixedLocator, NullLocator

    ax.set_xscale("log")
    ax.xaxis.set_major_locator(FixedLocator(list(n)))
    ax.xaxis.set_minor_locator(NullLocator())
    ax.set_xticklabels([str(int(v)) for v in n], rotation=45 if len(n) > 5 else 0)
    ax.set_xlabel("n")
