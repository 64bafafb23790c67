"""Bifurcation diagram of continued branches: r against the parameter."""

from __future__ import annotations

import numpy as np

from twistkit.continuation.branches import Branches

__all__ = ["plot_branches"]

_MARKERS = {"pitchfork": "o", "hopf": "s", "fold": "^", "branch-point": "D", "torus": "v",
            "period-doubling": "x"}


def _runs(mask: np.ndarray):
    """``(start, stop, value)`` slices of equal values in ``mask``; each run after the first
    starts at the last point of the previous one, so the curve has no gaps."""
    edges = np.flatnonzero(np.diff(mask.astype(int))) + 1
    bounds = np.concatenate([[0], edges, [mask.size]])
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        yield max(a - 1, 0), b, bool(mask[a])


def plot_branches(result: Branches, *, theory: bool = True, sweep=None, ax=None):
    """r against the parameter: stable solid, unstable dashed, events marked.

    ``sweep`` is an optional sweep dataset (:func:`twistkit.open_sweep`) with the variable
    ``r`` over the continuation parameter: its successful points are overlaid as dots.

    With ``theory`` and ``parameter == "b1"`` the leading-order curve
    ``r = sqrt(-(b1 - b1c)/beta)`` of :func:`twistkit.theory.normal_form.predicted_r` is
    drawn (``b1c`` the CL ``b1q``, or for the KM the finite-n critical gain).

    Examples
    --------
    >>> import numpy as np
    >>> from twistkit.continuation import Branch, Branches
    >>> from twistkit.viz.continuation import plot_branches
    >>> b = Branch("twisted", None, np.array([0.6, 0.5]), np.zeros((2, 4)), np.zeros(2),
    ...            np.array([True, False]), np.array([-0.1, 0.05]))
    >>> fig = plot_branches(Branches("b1", "cl", [b]), theory=False)
    """
    import matplotlib

    if ax is None:
        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4))
    else:
        fig = ax.figure
    colours = ["k", "tab:red", "tab:blue", "tab:green"]
    for i, br in enumerate(result.branches):
        col = colours[i % len(colours)]
        # later branches thinner, so that nearly coincident ones (the two lattice families)
        # both stay visible
        lw = 1.5 if i == 0 else max(1.0, 3.0 - 0.8 * i)
        for a, b, st in _runs(np.asarray(br.stable)):
            ax.plot(br.values[a:b], br.r[a:b], "-" if st else "--", color=col, lw=lw,
                    label=f"{br.kind} ({'stable' if st else 'unstable'})")
    for ev in result.events:
        ax.plot(ev.value, ev.r or 0.0, _MARKERS.get(ev.kind, "*"), color="tab:purple",
                mfc="none", ms=8, label=ev.kind)
    if sweep is not None and result.parameter in sweep.coords or (
            sweep is not None and result.parameter in sweep):
        x = np.broadcast_to(sweep[result.parameter], sweep["r"].shape).ravel()
        r = sweep["r"].values.ravel()
        ok = sweep["status"].values.ravel() == "success" if "status" in sweep else \
            np.isfinite(r)
        ax.plot(x[ok], r[ok], ".", color="tab:orange", ms=5, label="sweep (simulation)")
    p = result.params
    if theory and result.parameter == "b1" and p:
        from twistkit.theory.normal_form import coefficients, predicted_r
        from twistkit.theory.spectrum import finite_n_critical_b1

        nf = coefficients(p["q"], p["kappa"], p["sigma"], p["b3"])
        b1c = None
        if result.model == "km":
            b1c, _ = finite_n_critical_b1(p["n"], p["q"], p["kappa"], p["sigma"])
        ref = nf.b1q if b1c is None else b1c
        vals = np.concatenate([b.values for b in result.branches])
        grid = np.linspace(min(vals.min(), ref), ref, 200)
        if nf.beta > 0:
            ax.plot(grid, predicted_r(grid, p["q"], p["kappa"], p["sigma"], p["b3"], b1c),
                    ":", color="0.4", label="leading order (eq. rth)")
        else:
            hi = max(vals.max(), ref)
            g = np.linspace(ref, hi, 200)
            ax.plot(g, np.sqrt((g - ref) / -nf.beta), ":", color="0.4",
                    label="leading order (eq. rth)")
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles, strict=True))
    ax.legend(uniq.values(), uniq.keys(), fontsize=7)
    ax.set_xlabel(result.parameter)
    ax.set_ylabel("r (mode-q amplitude)")
    ax.set_title(f"continuation ({result.model})", fontsize=9)
    fig.tight_layout()
    return fig
