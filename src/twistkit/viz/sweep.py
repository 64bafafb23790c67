"""Figures of a sweep store (``twistkit sweep`` / ``bifurcation --out``): what fits its grid.

A grid along ``b1`` alone is the bifurcation diagram of :mod:`twistkit.viz.bifurcation`; a
grid along one other parameter draws ``r`` against it (a delay sweep marked at the critical
delay ``tau_c`` of theory); a grid of two or more parameters a heat map of ``r`` over the
first two (the others at their first value, said in the title).
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from twistkit.solve.solution import Status
from twistkit.viz.common import mark_critical, param_title, pyplot, styled

__all__ = ["plot_sweep", "sweep_axes", "critical_delay_of", "critical_curve"]


def _config(ds: Any) -> dict[str, Any]:
    try:
        cfg = json.loads(ds.attrs.get("config", "{}"))
    except (TypeError, ValueError):
        return {}
    return cfg if isinstance(cfg, dict) else {}


def sweep_axes(ds: Any) -> list[str]:
    """The swept names of a sweep dataset that take more than one value, in grid order.

    Examples
    --------
    >>> import xarray as xr
    >>> sweep_axes(xr.Dataset({"r": (("b1", "seed"), [[0.1], [0.2]])},
    ...                       coords={"b1": [0.1, 0.2], "seed": [0]}))
    ['b1']
    """
    return [d for d in ds["r"].dims if ds.sizes[d] > 1]


def critical_delay_of(base: dict[str, Any]) -> float | None:
    """The critical delay ``tau_c`` of theory at the sweep's base parameters (``None`` where
    theory gives none: no gain, a state unstable without delay, another model).

    Examples
    --------
    >>> round(critical_delay_of({"n": 50, "q": 1, "kappa": 0.3, "sigma": 0.0, "b1": 0.8,
    ...                          "b3": 0.5}), 6)
    1.963495
    """
    try:
        from twistkit.theory.report import TheoryPoint, theory_report

        point = TheoryPoint(q=int(base["q"]), kappa=float(base["kappa"]),
                            sigma=float(base.get("sigma", 0.0)), b3=float(base.get("b3", 0.0)),
                            b1=float(base["b1"]), n=base.get("n"))
        tau = theory_report(point, perturbations={"delay": 1.0}).get("critical_delay")
    except Exception:  # noqa: BLE001 - no marker where the theory does not apply
        return None
    return float(tau) if tau is not None and np.isfinite(tau) and tau > 0 else None


#: Parameters along which theory's critical gain or delay is drawn on a heat map.
_CURVE_ALONG = ("b1", "b3", "sigma", "kappa")
#: Points of a heat map's critical curve.
CURVE_POINTS = 81


def _critical_at(base: dict[str, Any], what: str) -> float | None:
    """Theory's critical gain (``what = "b1"``: the finite-n one where ``n`` is given) or
    critical delay (``"delay"``) at the parameters ``base``; ``None`` where there is none."""
    if what == "delay":
        return critical_delay_of(base)
    try:
        from twistkit.theory.report import TheoryPoint, theory_report

        point = TheoryPoint(q=int(base["q"]), kappa=float(base["kappa"]),
                            sigma=float(base.get("sigma", 0.0)), b3=float(base.get("b3", 0.0)),
                            b1=float(base.get("b1", 0.0)),
                            n=int(base["n"]) if base.get("n") else None)
        rep = theory_report(point)
    except Exception:  # noqa: BLE001 - no curve where the theory does not apply
        return None
    value = rep.get("finite_n_critical_b1") if base.get("n") else rep.get("critical_b1")
    return float(value) if value is not None and np.isfinite(value) else None


def critical_curve(base: dict[str, Any], xname: str, yname: str, x: np.ndarray,
                   y: np.ndarray) -> tuple[np.ndarray, np.ndarray, str] | None:
    """Theory's stability boundary of the twisted state over a heat map's axes.

    The critical delay ``tau_c`` as a function of the other axis where one axis is
    ``delay``, else the critical gain ``b1c`` where one is ``b1`` (the finite-n gain where
    ``base`` has ``n``); the other axis must be one of ``b1``, ``b3``, ``sigma``, ``kappa``.

    Parameters
    ----------
    base : dict
        The sweep's base parameters (``q``, ``kappa``, ...).
    xname, yname : str
        The names of the horizontal and vertical axes.
    x, y : numpy.ndarray
        Their grid values (the curve spans their range).

    Returns
    -------
    tuple or None
        ``(xs, ys, name)``: the curve's points in axis coordinates (``NaN`` where theory
        gives no value) and ``"b1c"`` or ``"tau_c"``; ``None`` for other axes.

    Examples
    --------
    >>> import numpy as np
    >>> base = {"q": 1, "kappa": 0.3, "sigma": 0.0, "b3": 0.5, "b1": 0.3}
    >>> xs, ys, name = critical_curve(base, "b3", "b1", np.array([0.0, 1.0]),
    ...                               np.array([-0.2, 0.2]))
    >>> name, bool(np.allclose(ys, ys[0]))   # b1c does not depend on b3
    ('b1c', True)
    """
    names = (xname, yname)
    what = "delay" if "delay" in names else "b1" if "b1" in names else None
    if what is None:
        return None
    along = yname if xname == what else xname
    if along not in _CURVE_ALONG or along == what:
        return None
    grid = x if along == xname else y
    values = np.linspace(float(np.min(grid)), float(np.max(grid)), CURVE_POINTS)
    crit = np.array([c if (c := _critical_at({**base, along: float(v)}, what)) is not None
                     else np.nan for v in values])
    name = "b1c" if what == "b1" else "tau_c"
    return (values, crit, name) if along == xname else (crit, values, name)


def _base(ds: Any) -> dict[str, Any]:
    base = dict(_config(ds).get("base_params") or {})
    for k, v in ds.attrs.items():
        if k.startswith("base_"):
            base.setdefault(k[5:], v)
    return base


def _status_ok(ds: Any) -> np.ndarray:
    return np.asarray(ds["status"].values == Status.SUCCESS.value) if "status" in ds else \
        np.isfinite(ds["r"].values)


def _first_values(ds: Any, keep: list[str]) -> tuple[Any, str]:
    """``ds`` at the first value of every swept name not in ``keep``, and what was fixed."""
    fixed = {d: ds[d].values[0] for d in ds["r"].dims if d not in keep}
    sel = ds.isel({d: 0 for d in fixed})
    text = ", ".join(f"{d}={v:.4g}" if isinstance(v, float | np.floating) else f"{d}={v}"
                     for d, v in fixed.items() if ds.sizes[d] > 1)
    return sel, text


@styled
def plot_sweep(ds: Any) -> Any:
    """The figure that fits the sweep dataset ``ds`` (:func:`twistkit.open_sweep`).

    Returns
    -------
    matplotlib.figure.Figure
        The bifurcation diagram for a grid along ``b1`` alone; ``r`` against the parameter
        for a grid along another one (failed points as crosses at ``r = 0``; a delay grid
        marked at ``tau_c``); a heat map of ``r`` over the first two swept names otherwise.
    """
    axes = sweep_axes(ds)
    if axes == ["b1"] or (not axes and "b1" in ds["r"].dims):
        from twistkit.viz.bifurcation import plot_bifurcation

        return plot_bifurcation(ds)
    base = _base(ds)
    model = str(ds.attrs.get("model", _config(ds).get("model", "km"))).upper()
    if model != "KM":
        base.pop("n", None)
    if len(axes) <= 1:
        return _line(ds, axes[0] if axes else ds["r"].dims[0], base, model)
    return _heat_map(ds, axes, base, model)


def _line(ds: Any, name: str, base: dict[str, Any], model: str) -> Any:
    sel, fixed = _first_values(ds, [name])
    fig, ax = pyplot().subplots(figsize=(6.5, 4.2), constrained_layout=True)
    x = np.asarray(sel[name].values, float)
    r = np.asarray(sel["r"].values, float)
    ok = _status_ok(sel)
    ax.plot(x[ok], r[ok], "o-", color="tab:red", ms=4, label="simulation")
    if (~ok).any():
        ax.plot(x[~ok], np.zeros(int((~ok).sum())), "x", color="gray", ms=7,
                label="not a success (status)")
    if name == "delay":
        tau = critical_delay_of(base)
        mark_critical(ax, tau, "tau_c", label=None if tau is None else
                      f"critical delay tau_c = {tau:.5g} (theory)")
    ax.set_xlabel(name)
    ax.set_ylabel("r (mode-q amplitude)")
    ax.set_ylim(bottom=0)
    ax.set_title(param_title(base, skip=(name,), prefix=f"sweep ({model}): ",
                             extra=f"; {fixed}" if fixed else ""))
    ax.legend()
    return fig


def _heat_map(ds: Any, axes: list[str], base: dict[str, Any], model: str) -> Any:
    xname, yname = axes[1], axes[0]
    sel, fixed = _first_values(ds, [xname, yname])
    sel = sel.transpose(yname, xname)
    r = np.asarray(sel["r"].values, float)
    ok = _status_ok(sel)
    fig, ax = pyplot().subplots(figsize=(6.5, 4.6), constrained_layout=True)
    x = np.asarray(sel[xname].values, float)
    y = np.asarray(sel[yname].values, float)
    mesh = ax.pcolormesh(x, y, np.where(ok, r, np.nan), shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="r (mode-q amplitude)")
    fixed_here = {k: float(sel[k].values) for k in sel.coords if sel[k].ndim == 0
                  and np.issubdtype(sel[k].dtype, np.number)}
    curve = critical_curve({**base, **fixed_here}, xname, yname, x, y)
    legend = False
    if curve is not None and np.isfinite(curve[0]).any() and np.isfinite(curve[1]).any():
        xs, ys, name = curve
        what = "critical gain b1c" if name == "b1c" else "critical delay tau_c"
        xlim, ylim = ax.get_xlim(), ax.get_ylim()  # the curve may leave the grid
        ax.plot(xs, ys, color="white", ls="-.", lw=1.4, label=f"{what} (theory)",
                gid=f"critical:{name}")
        ax.set_xlim(xlim)
        ax.set_ylim(ylim)
        legend = True
    if (~ok).any():
        yy, xx = np.nonzero(~ok)
        ax.plot(x[xx], y[yy], "x", color="red", ms=7, label="not a success (status)")
        legend = True
    if legend:
        ax.legend(loc="upper right")
    ax.set_xlabel(xname)
    ax.set_ylabel(yname)
    ax.set_title(param_title(base, skip=(xname, yname), prefix=f"sweep ({model}): ",
                             extra=f"; {fixed}" if fixed else ""))
    return fig
