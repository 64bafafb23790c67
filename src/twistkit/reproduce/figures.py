"""Multi-panel figures of the reproduction and the data behind each one.

Trajectory figures are drawn with the single-panel functions of :mod:`twistkit.viz.simulation`
(``time_history``, ``space_time``, ``final_state``, ``deviation``) on a 4 x 2 grid (4 x 2 or
2 x 2 as in the paper), from the cached runs.  Each builder returns ``(Figure, Dataset)``; the
dataset holds exactly what is drawn.
"""

from __future__ import annotations

import math
import textwrap

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from twistkit.reproduce.experiments import Experiment, Mode, RunSpec, replace_b1, run_spec  # noqa: E402
from twistkit.viz import simulation as plots  # noqa: E402
from twistkit.viz.common import LEGEND_FONTSIZE, styled  # noqa: E402

__all__ = ["trajectory_figure", "bifurcation_figure", "bifurcation_branches", "fig_4a",
           "panel_grid"]


def panel_grid(npanels: int, *, wide: bool = False):
    """Figure and axes for 8 (4 x 2) or 4 (2 x 2) panels."""
    rows = math.ceil(npanels / 2)
    w, h = (12, 3.1 * rows) if not wide else (12, 3.4 * rows)
    fig, axes = plt.subplots(rows, 2, figsize=(w, h), dpi=90)
    fig.subplots_adjust(left=0.06, right=0.97, top=1 - 0.8 / h, bottom=0.45 / h, hspace=0.5,
                        wspace=0.22)
    return fig, np.atleast_1d(axes).ravel()


def _run_view(ds, kind: str):
    """A run Dataset in the layout :mod:`twistkit.viz.simulation` expects, for one figure kind."""
    attrs = {k: ds.attrs[k] for k in ("q", "n", "kappa", "sigma", "b1", "b3")}
    if kind == "time_history":
        return xr.Dataset({"u": (("time", "node"), ds["u_hist"].values)},
                          coords={"time": ds["time"].values, "node": ds["hist_node"].values},
                          attrs=attrs)
    if kind == "space_time":
        return xr.Dataset({"u": (("time", "node"), ds["u_frames"].values.astype(float))},
                          coords={"time": ds["frame_time"].values, "node": ds["node"].values},
                          attrs=attrs)
    return xr.Dataset({"u": (("time", "node"), ds["u_final"].values[None, :])},
                      coords={"time": [float(ds["time"].values[-1])], "node": ds["node"].values},
                      attrs=attrs)


_DRAW = {
    "time_history": plots.time_history,
    "space_time": plots.space_time,
    "steady_state": plots.final_state,
    "deviation": plots.deviation,
}


@styled
def trajectory_figure(exp: Experiment, runs: dict, mode: Mode):
    """The figure ``exp`` (a trajectory kind) from the cached runs ``{key: Dataset}``."""
    fig, axes = panel_grid(len(exp.panels))
    views = []
    for ax, p in zip(axes, exp.panels, strict=True):
        ds = runs[run_spec(p, mode, "trajectory").key()]
        view = _run_view(ds, exp.kind)
        _DRAW[exp.kind](view, ax=ax)
        ax.set_title(f"({p.label}) q={p.q}, b1={p.b1:g}, b3={p.b3:g}", fontsize=9)
        views.append(view.expand_dims(panel=[p.label]))
    fig.suptitle(f"{exp.id}: {exp.caption}", fontsize=10)
    data = _figure_data(exp, views)
    return fig, data


def _figure_data(exp: Experiment, views):
    ds = xr.concat(views, dim="panel", combine_attrs="drop")
    for name in ("q", "kappa", "sigma", "b1", "b3"):
        ds[name] = ("panel", [getattr(p, name) for p in exp.panels])
    if exp.kind in ("steady_state", "deviation"):
        from twistkit.estimators import leading_term

        fits = [leading_term(v["u"].values.reshape(-1, v["u"].shape[-1])[-1], int(p.q),
                             offset=1)
                for v, p in zip(views, exp.panels, strict=True)]
        ds["fit_r"] = ("panel", [float(f.r) for f in fits])
        ds["fit_psi"] = ("panel", [float(f.psi) for f in fits])
        ds["fit_Omega_t"] = ("panel", [float(f.Omega_t) for f in fits])
    ds.attrs.update(figure=exp.id, kind=exp.kind, caption=exp.caption)
    return ds


def bifurcation_points(exp: Experiment, runs: dict, mode: Mode):
    """``(b1, r)`` arrays per panel: the fitted amplitude at the final time."""
    out = []
    for p in exp.panels:
        b1 = np.array(p.b1_values, dtype=float)
        r = np.array([float(runs[run_spec(replace_b1(p, b), mode, "point").key()]["r"].values[-1])
                      for b in p.b1_values])
        out.append((b1, r))
    return out


def theory_line(p, b1: np.ndarray) -> tuple[np.ndarray, float, float | None]:
    """Predicted ``r`` of eq. (29) on ``b1``, ``b_{1q}`` and the finite-n ``b1c``."""
    from twistkit.theory import normal_form, spectrum

    b1q = float(spectrum.b1q(p.q, p.kappa, p.sigma))
    r = np.array([float(normal_form.predicted_r(b, p.q, p.kappa, p.sigma, p.b3)) for b in b1])
    return r, b1q, None


def bifurcation_branches(exp: Experiment, mode: Mode) -> list[dict]:
    """The continued branches of every panel of the bifurcation figure ``exp``
    (:func:`twistkit.reproduce.continued.panel_branches` at the panel's ``b1`` values).

    They need no simulation, so the reproduction computes them in a task of their own
    while the runs wait (for the kernels to compile, with an empty cache) and hands them to
    :func:`bifurcation_figure`, which otherwise computes them itself.

    Examples
    --------
    >>> from twistkit.reproduce.experiments import MODES, experiments
    >>> exp = next(e for e in experiments("smoke") if e.id == "fig:5a4")
    >>> [br["kind"] for br in bifurcation_branches(exp, MODES["smoke"])]
    ['modulated', 'modulated', 'modulated', 'modulated']
    """
    from twistkit.reproduce.continued import continuation_modes, panel_branches

    modes = continuation_modes(mode)
    return [panel_branches(p.q, p.kappa, p.sigma, p.b3, np.array(p.b1_values, dtype=float),
                           modes=modes) for p in exp.panels]


@styled
def bifurcation_figure(exp: Experiment, runs: dict, mode: Mode,
                       branches: list[dict] | None = None):
    """4-panel bifurcation diagram: red disks (simulation), black line (eq. (29)) and
    the continued branches in blue (CL, stable solid, unstable dashed:
    :func:`twistkit.reproduce.continued.panel_branches`), where the normal form's
    accuracy can be read off.  ``branches``: those of :func:`bifurcation_branches`
    (computed here if not given)."""
    from twistkit.reproduce.continued import continuation_modes

    fig, axes = panel_grid(len(exp.panels))
    pts = bifurcation_points(exp, runs, mode)
    nfine = 200
    modes = continuation_modes(mode)
    if branches is None:
        branches = bifurcation_branches(exp, mode)
    arrays: dict = {}
    rows_b1, rows_r, rows_fine, rows_th, b1qs = [], [], [], [], []
    conts = []
    for ax, p, (b1, r), cont in zip(axes, exp.panels, pts, branches, strict=True):
        fine = np.linspace(b1.min(), b1.max(), nfine)
        rth, b1q, _ = theory_line(p, fine)
        ax.plot(fine, rth, "-", color="black", lw=1.2, label="theory eq. (29)")
        conts.append(cont)
        if cont["b1"].size:
            _draw_branch(ax, cont["b1"], cont["r"], cont["stable"], "tab:blue",
                         f"continuation (CL, M={modes})")
        ax.plot(b1, r, "o", color="red", ms=4, label=f"KM n={mode.n}, t={mode.t_end:g}")
        ax.axvline(b1q, color="gray", ls=":", lw=1, label=f"b1q={b1q:.5f}")
        ax.set_xlabel("b1")
        ax.set_ylabel("r")
        ax.set_title(f"({p.label}) q={p.q}, κ={p.kappa:g}, σ={p.sigma:.4g}, b3={p.b3:g}",
                     fontsize=9)
        ax.legend(fontsize=LEGEND_FONTSIZE)
        rows_b1.append(b1)
        rows_r.append(r)
        rows_fine.append(fine)
        rows_th.append(rth)
        b1qs.append(b1q)
    fig.suptitle(textwrap.fill(f"{exp.id}: {exp.caption}", 150), fontsize=10)
    labels = [p.label for p in exp.panels]
    arrays["b1"] = (("panel", "point"), np.array(rows_b1))
    arrays["r"] = (("panel", "point"), np.array(rows_r))
    arrays["b1_theory"] = (("panel", "fine"), np.array(rows_fine))
    arrays["r_theory"] = (("panel", "fine"), np.array(rows_th))
    arrays["b1q"] = (("panel",), np.array(b1qs))
    width = max([c["b1"].size for c in conts] + [1])

    def pad(key, fill):
        out = np.full((len(conts), width), fill, dtype=float)
        for i, c in enumerate(conts):
            out[i, : c[key].size] = c[key]
        return out

    arrays["b1_cont"] = (("panel", "cpoint"), pad("b1", np.nan))
    arrays["r_cont"] = (("panel", "cpoint"), pad("r", np.nan))
    arrays["stable_cont"] = (("panel", "cpoint"), pad("stable", -1).astype(np.int8))
    arrays["r_cont_at"] = (("panel", "point"), np.array([c["r_at"] for c in conts]))
    arrays["stable_cont_at"] = (("panel", "point"),
                                np.array([c["stable_at"] for c in conts]).astype(np.int8))
    arrays["b1_event_cont"] = (("panel",), np.array([c["b1_event"] for c in conts]))
    arrays["kind_cont"] = (("panel",), np.array([c["kind"] or "none" for c in conts], dtype=str))
    for name in ("q", "kappa", "sigma", "b3"):
        arrays[name] = (("panel",), np.array([getattr(p, name) for p in exp.panels]))
    ds = xr.Dataset(arrays, coords={"panel": labels},
                    attrs=dict(figure=exp.id, kind=exp.kind, caption=exp.caption,
                               t_end=mode.t_end, n=mode.n, cont_modes=modes))
    return fig, ds


def _runs_of(mask: np.ndarray):
    """``(start, stop, value)`` of the maximal runs of equal values in a boolean mask."""
    out, i = [], 0
    while i < mask.size:
        j = i
        while j + 1 < mask.size and mask[j + 1] == mask[i]:
            j += 1
        out.append((i, j + 1, bool(mask[i])))
        i = j + 1
    return out


def _draw_branch(ax, x, r, stable, color, label):
    """``r`` against ``x``: stable solid, unstable dashed (runs joined at their ends)."""
    for a, b, st in _runs_of(np.asarray(stable, dtype=bool)):
        sl = slice(max(a - 1, 0), b) if a else slice(a, b)
        ax.plot(x[sl], r[sl], "-" if st else "--", color=color, lw=1.3,
                label=f"{label} ({'stable' if st else 'unstable'})")


@styled
def fig_4a(modes: int | None = None):
    """fig:4a from computed branches: r against ``mu = b1 - b1q``, stable solid, unstable
    dashed, with the cubic normal form of eq. (18) (``r = sqrt(-mu / beta0)``, dotted).

    Panel (a) is the supercritical case ``q = 2, kappa = 0.4, sigma = 0, b3 = 0.5``
    (``beta0 > 0``, Theorem 4.1), panel (b) the subcritical case ``q = 1, kappa = 0.4,
    sigma = 0, b3 = 0`` (``beta0 < 0``, Remark 4.2(i)); both by pseudo-arclength
    continuation of the CL (:func:`twistkit.reproduce.continued.case_branches`): the
    subcritical branch is followed through its fold.  Panels (c) and (d) are the two
    cases' stability maps in ``(b1, b3)`` from continued curves
    (:func:`twistkit.reproduce.maps.case_map`), with the degenerate pitchfork where the
    bifurcation turns subcritical.
    """
    from twistkit.reproduce.continued import CONT_MODES, case_branches, fig4a_cases
    from twistkit.reproduce.maps import MAP_MODES, case_map
    from twistkit.viz.maps import plot_map

    modes = CONT_MODES if modes is None else int(modes)
    fig, grid = plt.subplots(2, 2, figsize=(10, 7.6), dpi=90, layout="constrained")
    axes = grid[0]
    arrays: dict = {}
    attrs: dict = {"figure": "fig:4a", "modes": modes}
    for ax, case, lab in zip(axes, fig4a_cases(), "ab", strict=True):
        d = case_branches(case, modes=modes)
        _draw_branch(ax, d["mu_twisted"], np.zeros(d["mu_twisted"].size), d["stable_twisted"],
                     "black", "twisted")
        if d["mu"].size:
            _draw_branch(ax, d["mu"], d["r"], d["stable"], "tab:blue", "continued")
        beta = d["beta"]
        side = np.linspace(-0.25, 0.0, 100) if beta > 0 else np.linspace(0.0, 0.25, 100)
        rnf = np.sqrt(np.maximum(-side / beta, 0.0))
        ax.plot(side, rnf, ":", color="0.4", label="cubic normal form eq. (18)")
        for f in d["folds"]:
            ax.axvline(f, color="tab:purple", lw=0.8, ls="-.", label="fold")
        ax.set_xlabel("μ = b1 − b1q")
        ax.set_ylabel("r")
        ax.set_ylim(-0.05, 1.6)
        kind = "supercritical, β0 > 0" if beta > 0 else "subcritical, β0 < 0"
        ax.set_title(f"({lab}) {kind}: q={case['q']}, κ={case['kappa']:g}, "
                     f"σ={case['sigma']:g}, b3={case['b3']:g} (CL, M={modes})", fontsize=9)
        handles, labels = ax.get_legend_handles_labels()
        uniq = dict(zip(labels, handles, strict=True))
        ax.legend(uniq.values(), uniq.keys(), fontsize=LEGEND_FONTSIZE)
        arrays[f"mu_twisted_{lab}"] = (f"tpoint_{lab}", d["mu_twisted"])
        arrays[f"stable_twisted_{lab}"] = (f"tpoint_{lab}", d["stable_twisted"].astype(np.int8))
        arrays[f"mu_{lab}"] = (f"cpoint_{lab}", d["mu"])
        arrays[f"r_{lab}"] = (f"cpoint_{lab}", d["r"])
        arrays[f"stable_{lab}"] = (f"cpoint_{lab}", d["stable"].astype(np.int8))
        arrays[f"folds_{lab}"] = (f"fold_{lab}", d["folds"])
        attrs.update({f"beta0_{lab}": beta, f"b1q_{lab}": d["b1q"],
                      **{f"{k}_{lab}": float(v) for k, v in case.items()}})
    map_modes = min(MAP_MODES, modes)
    attrs["map_modes"] = map_modes
    for ax, case, lab in zip(grid[1], fig4a_cases(), "cd", strict=True):
        smap, checks = case_map(case, modes=map_modes)
        plot_map(smap, ax=ax)
        ax.axhline(case["b3"], color="0.3", lw=0.8, ls=":")
        ax.set_title(f"({lab}) stability map, q={case['q']}, κ={case['kappa']:g}, σ=0 "
                     f"(CL, M={map_modes}); dotted: b3 of panel ({'ab'[lab == 'd']})",
                     fontsize=9)
        attrs.update({f"{k}_{lab}": float(v) for k, v in checks.items()})
        attrs[f"map_regions_{lab}"] = ",".join(f"{k}={v:.4f}"
                                               for k, v in smap.fractions().items())
    fig.suptitle("fig:4a: bifurcation diagrams from computed branches (pseudo-arclength "
                 "continuation of the CL) and stability maps from continued curves",
                 fontsize=10)
    return fig, xr.Dataset(arrays, attrs=attrs)


def spec_for(p, mode: Mode, store: str) -> RunSpec:
    return run_spec(p, mode, store)
