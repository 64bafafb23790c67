"""Bifurcation diagram of continued branches: r against the parameter, with an optional
sweep overlaid (checked to be a sweep of the same model along the same parameter)."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from twistkit.continuation.branches import Branches
from twistkit.errors import ParameterError
from twistkit.viz.common import pyplot, styled

__all__ = ["plot_branches", "open_overlay_sweep", "check_sweep_overlay", "SWEEP_FORMAT"]

#: The ``format`` of a sweep store's configuration (``twistkit sweep`` / ``bifurcation``).
SWEEP_FORMAT = "twistkit-sweep/1"
#: Store formats of other commands, named in the refusal.
_OTHER_STORES = {"twistkit-basin/1": "a basin store (twistkit basin), not a sweep store"}
_SWEEP_ALLOWED = "a sweep store (twistkit sweep / bifurcation --out DIR)"
#: Model parameters compared between a sweep and the branches drawn over (``n`` and
#: ``target`` only between two networks: the continuum has neither).
_FIXED = ("q", "kappa", "sigma", "omega", "b1", "b3")


def _store_format(path: Path) -> str | None:
    """The configuration's ``format`` of the store at ``path`` (``None`` if it has none)."""
    meta = path / "sweep.json"
    if not meta.is_file():
        return None
    try:
        cfg = json.loads(meta.read_text()).get("config", {})
    except (OSError, ValueError, AttributeError):
        return None
    return cfg.get("format") if isinstance(cfg, dict) else None


def _not_a_sweep(name: str, path: str, reason: str) -> ParameterError:
    return ParameterError(name, path, _SWEEP_ALLOWED, reason)


def open_overlay_sweep(path: str | os.PathLike, *, name: str = "sweep", **expected: Any):
    """Open the sweep store at ``path`` to be drawn over branches, after checking it.

    The store must be a sweep store (a basin store or any other folder is refused), and
    :func:`check_sweep_overlay` with ``expected`` (``parameter``, ``params``, ``model``,
    ``graph``, ``kernel``) must accept it.

    Raises
    ------
    ParameterError
        One line naming ``name``: not a sweep store, unreadable, or not a sweep of the same
        model along the same parameter.

    Examples
    --------
    >>> import tempfile
    >>> open_overlay_sweep(tempfile.mkdtemp(), parameter="b1", params={}, model="km")
    Traceback (most recent call last):
    ...
    twistkit.errors.ParameterError: sweep = '...' is not a sweep store (no sweep.json...
    """
    from twistkit.experiments.sweep import SweepStoreError, open_sweep

    given = str(path)
    store = Path(path)
    if not store.is_dir():
        raise _not_a_sweep(name, given, "missing" if not store.exists() else "not a folder")
    fmt = _store_format(store)
    if fmt in _OTHER_STORES:
        raise _not_a_sweep(name, given, _OTHER_STORES[fmt])
    if fmt != SWEEP_FORMAT and not (store / "zarr.json").exists():
        if not (store / "sweep.json").exists():
            why = "not a sweep store (no sweep.json)"
        elif fmt is None:
            why = "not a sweep store (its sweep.json names no format)"
        else:
            why = f"not a sweep store (its format is {str(fmt)[:40]!r}, not {SWEEP_FORMAT})"
        raise _not_a_sweep(name, given, why)
    try:
        ds = open_sweep(store)
    except (SweepStoreError, OSError) as err:
        raise _not_a_sweep(name, given, f"unreadable ({err})") from None
    except Exception as err:  # noqa: BLE001 - a damaged store raises anything
        raise _not_a_sweep(name, given, f"a damaged sweep store ({type(err).__name__}: "
                           f"{str(err)[:80]})") from None
    problem = check_sweep_overlay(ds, **expected)
    if problem is not None:
        raise ParameterError(name, given, "a sweep of the branches' model along their "
                             "parameter", problem)
    return ds


def _config(ds) -> dict[str, Any] | None:
    try:
        cfg = json.loads(ds.attrs.get("config", ""))
    except (TypeError, ValueError):
        return None
    return cfg if isinstance(cfg, dict) else None


def _graph_kind(graph: Any) -> str | None:
    if isinstance(graph, dict):
        return graph.get("kind")
    return None if graph is None else str(graph)


def _differs(a: Any, b: Any) -> bool:
    if isinstance(a, int | float) and isinstance(b, int | float):
        return not math.isclose(float(a), float(b), rel_tol=1e-12, abs_tol=1e-15)
    return a != b


def check_sweep_overlay(ds, *, parameter: str, params: dict[str, Any], model: str,
                        graph: Any = None, kernel: str | None = None) -> str | None:
    """What makes the sweep dataset ``ds`` unfit to be drawn over branches continued in
    ``parameter`` at ``params`` (``None`` if nothing).

    The sweep must be a sweep (its configuration's format), vary ``parameter``, vary
    nothing else but run settings (``seed``, ``t_end``, ... of
    :data:`twistkit.experiments.sweep.RUN_NAMES`), hold every other model parameter
    (``q``, ``kappa``, ``sigma``, ``omega``, ``b1``, ``b3``; ``n``, ``target`` and the graph
    when both are networks) at the branches' values, have the same coupling kernel, and no
    perturbation (the branches are those of the deterministic model).  A network sweep may
    be drawn over continuum branches (the network against its continuum limit).
    ``omega`` is not compared when ``parameter`` is ``sigma`` or ``kappa``, where its
    default (eq. (26)) follows the parameter.

    Examples
    --------
    >>> import json, xarray as xr
    >>> cfg = {"format": SWEEP_FORMAT, "grid": {"b1": [0.1, 0.2]}, "model": "km",
    ...        "graph": "ring", "base_params": {"n": 50, "q": 2, "kappa": 0.4,
    ...        "sigma": 0.0, "omega": 0.0, "b1": 0.0, "b3": 0.5, "target": "network"}}
    >>> ds = xr.Dataset(attrs={"config": json.dumps(cfg)})
    >>> base = dict(n=50, q=1, kappa=0.4, sigma=0.0, omega=0.0, b1=0.3, b3=0.5,
    ...             target="network")
    >>> print(check_sweep_overlay(ds, parameter="b1", params=base, model="km"))
    a sweep at q = 2, not the branches' q = 1
    """
    from twistkit.experiments.sweep import RUN_NAMES

    cfg = _config(ds)
    if cfg is None or cfg.get("format") != SWEEP_FORMAT:
        fmt = None if cfg is None else cfg.get("format")
        return _OTHER_STORES.get(str(fmt), "not a sweep (no sweep configuration)")
    grid = cfg.get("grid") or {}
    if parameter not in grid:
        axes = ", ".join(grid) or "none"
        return f"a sweep along {axes}, not along the continuation parameter {parameter}"
    others = [k for k in grid if k != parameter and k not in RUN_NAMES]
    if others:
        return (f"a sweep that also varies {', '.join(others)}, which the branches hold "
                f"fixed (only run settings such as seed may vary besides {parameter})")
    base = cfg.get("base_params") or {}
    names = [k for k in _FIXED if k != parameter
             and not (k == "omega" and parameter in ("sigma", "kappa"))]
    networks = model == "km" and cfg.get("model") == "km"
    if networks:
        names += ["n", "target"]
    for k in names:
        if k in params and _differs(base.get(k), params[k]):
            return f"a sweep at {k} = {base.get(k)!r}, not the branches' {k} = {params[k]!r}"
    if networks and graph is not None and _graph_kind(cfg.get("graph")) != _graph_kind(graph):
        return (f"a sweep on the graph {_graph_kind(cfg.get('graph'))!r}, not the "
                f"branches' {_graph_kind(graph)!r}")
    if cfg.get("kernel") != kernel:
        return (f"a sweep with the coupling kernel {cfg.get('kernel')!r}, not the "
                f"branches' {kernel!r}")
    if cfg.get("perturbations") is not None:
        return ("a sweep of a perturbed model (noise, delay, frequency spread or partial "
                "control), not the deterministic one of the branches")
    return None

#: Marker of each label of the table of special points
#: (:func:`twistkit.continuation.table.special_points`).
_MARKERS = {"BP": "o", "LP": "^", "HB": "s", "PD": "x", "TR": "v", "UZ": "*"}


def _runs(mask: np.ndarray):
    """``(start, stop, value)`` slices of equal values in ``mask``; each run after the first
    starts at the last point of the previous one, so the curve has no gaps."""
    edges = np.flatnonzero(np.diff(mask.astype(int))) + 1
    bounds = np.concatenate([[0], edges, [mask.size]])
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        yield max(a - 1, 0), b, bool(mask[a])


def _draw_special_points(ax: Any, result: Branches) -> None:
    """The special points (BP, LP, HB, PD, TR, UZ) marked and labelled with their label
    and number (``LP5``); the critical values of the twisted state (its BP / HB) as
    vertical lines (:func:`~twistkit.viz.common.mark_critical`)."""
    from twistkit.continuation.table import LABEL_WORDS
    from twistkit.viz.common import mark_critical

    for row in result.special_points():
        user = row.label == "UZ"
        ax.plot(row.value, row.r, _MARKERS.get(row.label, "o"),
                color="tab:orange" if user else "tab:purple", mfc="none" if not user else None,
                ms=9 if user else 8, label=f"{row.label}: {LABEL_WORDS[row.label]}",
                gid=f"special:{row.label}{row.lab}")
        ax.annotate(f"{row.label}{row.lab}", (row.value, row.r), xytext=(4, 4),
                    textcoords="offset points", fontsize=9,
                    color="tab:orange" if user else "tab:purple")
    name = result.parameter
    for ev in result.events:
        if ev.branch == 0 and ev.kind in ("pitchfork", "hopf"):
            mark_critical(ax, ev.value, f"{name}c", label=f"critical {name} = {ev.value:.5g} "
                          f"({ev.kind}{'' if ev.mode is None else f', mode {ev.mode}'})")
            break


def _title(result: Branches) -> str:
    from twistkit.viz.common import param_title

    p = result.params
    size = p.get("modes_or_n")
    model = result.model.upper() if result.model else "continuation"
    where = f"{model}, {'n' if result.model == 'km' else 'modes'}={size}: " if size else \
        f"{model}: "
    return param_title({k: v for k, v in p.items() if k != "n"}, skip=(result.parameter,),
                       prefix=f"continuation in {result.parameter}, {where}")


@styled
def plot_branches(result: Branches, *, theory: bool = True, sweep=None, ax=None):
    r"""Amplitude $r$ against the parameter: stable solid, unstable dashed, special points marked.

    The events and user points (:meth:`Branches.special_points`) are marked and labelled as in
    the table of ``twistkit continue`` (``BP3``, ``LP5``, ``UZ2``, ...), the first instability
    of the twisted state by a vertical line at its critical value; the title names the model
    and the fixed parameters. With ``theory`` and ``parameter == "b1"`` the leading-order
    curve $r = \sqrt{-(b_1 - b_{1c})/\beta}$ (:func:`predicted_r`) is drawn ($b_{1c}$ the
    continuum-limit $b_{1q}$, or for the network the finite-n critical gain).

    Parameters
    ----------
    result : Branches
        The branches (:func:`continuation`, :func:`open_branches`).
    theory : bool
        Draw the centre-manifold prediction.
    sweep : xarray.Dataset, optional
        A sweep (:func:`open_sweep`) along the continuation parameter: its successful points
        are overlaid as dots. A sweep of another model, another parameter or other fixed
        parameters is refused (a ``ParameterError`` naming ``sweep``).
    ax : matplotlib.axes.Axes, optional
        The axes to draw on.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np
    >>> from twistkit.continuation import Branch, Branches
    >>> b = Branch("twisted", None, np.array([0.6, 0.5]), np.zeros((2, 4)), np.zeros(2),
    ...            np.array([True, False]), np.array([-0.1, 0.05]))
    >>> fig = plot_branches(Branches("b1", "cl", [b]), theory=False)
    >>> fig.axes[0].get_xlabel()
    'b1'
    """
    if sweep is not None:
        problem = check_sweep_overlay(sweep, parameter=result.parameter, params=result.params,
                                      model=result.model)
        if problem is not None:
            raise ParameterError("sweep", "<Dataset>", "a sweep of the branches' model along "
                                 "their parameter", problem)
    if ax is None:
        fig, ax = pyplot().subplots(figsize=(9.5, 4.8), layout="constrained")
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
    _draw_special_points(ax, result)
    if sweep is not None:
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
                    ":", color="0.4", label="leading order (eq. (29) of the paper)")
        else:
            hi = max(vals.max(), ref)
            g = np.linspace(ref, hi, 200)
            ax.plot(g, np.sqrt((g - ref) / -nf.beta), ":", color="0.4",
                    label="leading order (eq. (29) of the paper)")
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles, strict=True))
    ax.legend(uniq.values(), uniq.keys(), loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_xlabel(result.parameter)
    ax.set_ylabel("r (mode-q amplitude)")
    ax.set_title(_title(result))
    return fig
