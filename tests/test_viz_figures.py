"""Every figure kind: a title naming the parameters, labelled axes, legends of at least 9 pt
and markers at the critical values where they are known (Figure objects, Agg)."""

from __future__ import annotations

import json
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402

import twistkit as tk  # noqa: E402
from twistkit.continuation import Branch, Branches, Event, UserPoint  # noqa: E402
from twistkit.experiments.basin import BasinGridResult, BasinOptions, BasinResult  # noqa: E402
from twistkit.theory.normal_form import coefficients  # noqa: E402
from twistkit.theory.spectrum import finite_n_critical_b1  # noqa: E402
from twistkit.viz import basin, bifurcation, continuation, convergence, simulation  # noqa: E402
from twistkit.viz import sweep as viz_sweep  # noqa: E402
from twistkit.viz import theory as viz_theory  # noqa: E402
from twistkit.viz.common import CRITICAL_GID  # noqa: E402

PARAMS = dict(n=40, q=1, kappa=0.3, sigma=0.0, b1=0.2, b3=0.5)


def _titles(fig) -> str:
    sup = fig._suptitle.get_text() if fig._suptitle is not None else ""
    return " | ".join([sup] + [ax.get_title() for ax in fig.axes])


def _check(fig, names=("q", "kappa", "sigma", "b3")) -> None:
    """Title with the parameters, labelled axes, every legend text >= 9 pt."""
    title = _titles(fig)
    for k in names:
        assert f"{k}=" in title or f"{k} =" in title, (k, title)
    plots = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    for ax in plots:
        assert ax.get_xlabel() and ax.get_ylabel(), ax
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert legends
    for leg in legends:
        assert min(t.get_fontsize() for t in leg.get_texts()) >= 9


def _critical(fig, name: str) -> list[float]:
    """x positions of the critical-value markers called ``name``."""
    out = []
    for ax in fig.axes:
        for line in ax.lines:
            if line.get_gid() == f"{CRITICAL_GID}:{name}":
                out.append(float(np.asarray(line.get_xdata())[0]))
    return out


def _trajectory() -> xr.Dataset:
    n = PARAMS["n"]
    t = np.linspace(0, 5, 6)
    k = np.arange(1, n + 1)
    u = 2 * np.pi * k / n + 0.01 * np.sin(2 * np.pi * k / n)[None, :] * np.ones((6, 1))
    attrs = {**PARAMS, "params": json.dumps(PARAMS)}
    return xr.Dataset({"u": (("time", "node"), u)}, coords={"time": t, "node": k},
                      attrs=attrs)


@pytest.mark.parametrize("fn", [simulation.time_history, simulation.final_state,
                                simulation.deviation])
def test_trajectory_figures(fn):
    fig = fn(_trajectory())
    _check(fig, ("n", "q", "kappa", "sigma", "b1", "b3"))


def test_space_time_has_a_title_and_axes():
    fig = simulation.space_time(_trajectory())
    assert "kappa=0.3" in _titles(fig) and fig.axes[0].get_xlabel() == "t"


def _b1_sweep() -> xr.Dataset:
    b1 = np.array([-0.1, 0.0, 0.1, 0.2])
    cfg = {"format": "twistkit-sweep/1", "grid": {"b1": b1.tolist()}, "model": "km",
           "base_params": {**PARAMS, "b1": 0.0}}
    return xr.Dataset(
        {"r": ("b1", [0.3, 0.1, 0.0, 0.0]), "status": ("b1", ["success"] * 3 + ["diverged"]),
         "converged": ("b1", [True, True, True, False])},
        coords={"b1": b1},
        attrs={"model": "km", "config": json.dumps(cfg),
               **{f"base_{k}": v for k, v in PARAMS.items() if k != "b1"}})


def test_bifurcation_diagram_marks_b1q_and_b1c():
    fig = bifurcation.plot_bifurcation(_b1_sweep())
    _check(fig, ("n", "q", "kappa", "sigma", "b3"))
    b1c, _ = finite_n_critical_b1(40, 1, 0.3, 0.0)
    assert _critical(fig, "b1c") == [pytest.approx(b1c)]
    assert _critical(fig, "b1q") == [pytest.approx(coefficients(1, 0.3, 0.0, 0.5).b1q)]


def test_sweep_along_delay_marks_tau_c():
    delay = np.array([0.5, 1.0, 1.5, 2.0])
    base = {**PARAMS, "b1": 0.8}
    cfg = {"format": "twistkit-sweep/1", "grid": {"delay": delay.tolist()}, "model": "km",
           "base_params": base}
    ds = xr.Dataset({"r": ("delay", [0.0, 0.0, 0.0, 0.4]),
                     "status": ("delay", ["success"] * 3 + ["diverged"])},
                    coords={"delay": delay}, attrs={"model": "km", "config": json.dumps(cfg)})
    fig = viz_sweep.plot_sweep(ds)
    _check(fig, ("n", "q", "kappa", "sigma", "b1", "b3"))
    tau = viz_sweep.critical_delay_of(base)
    assert tau is not None and _critical(fig, "tau_c") == [pytest.approx(tau)]
    assert fig.axes[0].get_xlabel() == "delay"


def test_sweep_over_two_parameters_is_a_heat_map():
    b1, b3 = np.array([0.1, 0.2, 0.3]), np.array([0.2, 0.5])
    cfg = {"format": "twistkit-sweep/1", "grid": {"b1": b1.tolist(), "b3": b3.tolist()},
           "model": "km", "base_params": PARAMS}
    status = np.full((3, 2), "success", dtype=object)
    status[0, 0] = "solver_failed"
    ds = xr.Dataset({"r": (("b1", "b3"), np.arange(6.0).reshape(3, 2) / 10),
                     "status": (("b1", "b3"), status)},
                    coords={"b1": b1, "b3": b3}, attrs={"model": "km", "config": json.dumps(cfg)})
    fig = viz_sweep.plot_sweep(ds)
    _check(fig, ("n", "q", "kappa", "sigma"))
    ax = fig.axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("b3", "b1")
    assert ax.collections and ax.collections[0].get_array().size == 6


def _critical_line(fig, name):
    (line,) = [ln for ln in fig.axes[0].lines if ln.get_gid() == f"critical:{name}"]
    return np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)


def test_heat_map_over_b1_and_b3_draws_the_critical_gain():
    b1, b3 = np.array([0.0, 0.1, 0.2]), np.array([0.2, 0.5])
    cfg = {"format": "twistkit-sweep/1", "grid": {"b1": b1.tolist(), "b3": b3.tolist()},
           "model": "km", "base_params": PARAMS}
    ds = xr.Dataset({"r": (("b1", "b3"), np.zeros((3, 2))),
                     "status": (("b1", "b3"), np.full((3, 2), "success", dtype=object))},
                    coords={"b1": b1, "b3": b3}, attrs={"model": "km", "config": json.dumps(cfg)})
    xs, ys = _critical_line(viz_sweep.plot_sweep(ds), "b1c")
    b1c, _ = finite_n_critical_b1(PARAMS["n"], PARAMS["q"], PARAMS["kappa"], PARAMS["sigma"])
    assert xs[0] == pytest.approx(0.2) and xs[-1] == pytest.approx(0.5)  # along b3 (x)
    assert ys == pytest.approx(np.full(xs.size, b1c), abs=1e-12)  # b1c is free of b3


def test_heat_map_over_sigma_and_b1_follows_the_critical_gain_in_sigma():
    b1, sigma = np.array([0.1, 0.3]), np.array([0.0, 0.5, 1.0])
    cfg = {"format": "twistkit-sweep/1", "grid": {"sigma": sigma.tolist(), "b1": b1.tolist()},
           "model": "km", "base_params": PARAMS}
    ds = xr.Dataset({"r": (("sigma", "b1"), np.zeros((3, 2))),
                     "status": (("sigma", "b1"), np.full((3, 2), "success", dtype=object))},
                    coords={"sigma": sigma, "b1": b1},
                    attrs={"model": "km", "config": json.dumps(cfg)})
    xs, ys = _critical_line(viz_sweep.plot_sweep(ds), "b1c")   # b1 on x, sigma on y
    for i in (0, len(ys) // 2, len(ys) - 1):
        expected, _ = finite_n_critical_b1(PARAMS["n"], PARAMS["q"], PARAMS["kappa"], ys[i])
        assert xs[i] == pytest.approx(expected, abs=1e-12)
    assert ys[0] == 0.0 and ys[-1] == 1.0


def test_heat_map_over_delay_and_b1_draws_the_critical_delay():
    b1, delay = np.array([0.6, 0.8, 1.0]), np.array([0.5, 2.5])
    cfg = {"format": "twistkit-sweep/1", "grid": {"b1": b1.tolist(), "delay": delay.tolist()},
           "model": "km", "base_params": PARAMS}
    ds = xr.Dataset({"r": (("b1", "delay"), np.zeros((3, 2))),
                     "status": (("b1", "delay"), np.full((3, 2), "success", dtype=object))},
                    coords={"b1": b1, "delay": delay},
                    attrs={"model": "km", "config": json.dumps(cfg)})
    xs, ys = _critical_line(viz_sweep.plot_sweep(ds), "tau_c")   # delay on x, b1 on y
    for i in (0, len(ys) - 1):
        assert xs[i] == pytest.approx(viz_sweep.critical_delay_of({**PARAMS, "b1": ys[i]}))
    assert np.all(np.diff(xs) < 0)  # a larger gain tolerates a shorter delay


def _basin_result(params: tk.Params, frac: float, samples: int = 10) -> BasinResult:
    hit = int(round(frac * samples))
    w = np.array([params.q] * hit + [0] * (samples - hit))
    z = np.zeros(samples)
    return BasinResult(params, BasinOptions(samples=samples), w,
                       np.array(["twisted"] * samples, dtype=object), np.ones(samples, bool),
                       np.zeros(samples, bool), z, z + 10, z, z,
                       np.array(["success"] * samples, dtype=object))


def test_basin_fraction_against_b1_marks_b1c():
    base = tk.Params(n=40, q=2, kappa=0.4, b3=0.5)
    b1 = np.array([0.3, 0.5, 0.7])
    results = [_basin_result(base.replace(b1=float(b)), f)
               for b, f in zip(b1, (0, .5, 1), strict=True)]
    grid = BasinGridResult(("b1",), {"b1": b1}, [{"b1": float(b)} for b in b1], results)
    fig = basin.plot_target_fraction(grid)
    _check(fig, ("n", "q", "kappa", "sigma", "b3"))
    b1c, _ = finite_n_critical_b1(40, 2, 0.4, 0.0)
    assert 0.3 < b1c < 0.7 and _critical(fig, "b1c") == [pytest.approx(b1c)]
    assert "b1=" not in fig.axes[0].get_title()  # the swept parameter is not fixed


def test_winding_distribution_title_names_the_parameters():
    res = _basin_result(tk.Params(n=40, q=1, kappa=0.3, b1=0.3, b3=0.5), 0.7)
    fig = basin.plot_winding_distribution(res)
    title = _titles(fig)
    assert all(f"{k}=" in title for k in ("n", "q", "kappa", "sigma", "b1", "b3"))
    assert fig.axes[0].get_xlabel() and fig.axes[0].get_ylabel()


def _branches() -> Branches:
    tw = Branch("twisted", None, np.linspace(0.6, 0.3, 7), np.zeros((7, 4)), np.zeros(7),
                np.array([True] * 3 + [False] * 4), np.linspace(-0.1, 0.1, 7))
    mod = Branch("modulated", 2, np.array([0.45, 0.4, 0.42, 0.5]), np.zeros((4, 4)),
                 np.array([0.0, 0.3, 0.6, 0.9]), np.array([False, False, True, True]),
                 np.array([0.1, 0.05, -0.05, -0.1]))
    return Branches("b1", "cl", [tw, mod],
                    events=[Event("pitchfork", 0.45, 0, 2, 0.0), Event("fold", 0.4, 1, None, 0.4)],
                    points=[UserPoint(1, 0.42, 0.6, True, None, None, -0.05)],
                    params={"q": 2, "kappa": 0.4, "sigma": 0.0, "b1": 0.6, "b3": 0.5,
                            "modes_or_n": 32})


def test_branch_diagram_labels_special_points_and_marks_the_critical_value():
    fig = continuation.plot_branches(_branches(), theory=False)
    _check(fig, ("q", "kappa", "sigma", "b3"))
    assert "b1=" not in fig.axes[0].get_title()  # the continued parameter is not fixed
    assert _critical(fig, "b1c") == [pytest.approx(0.45)]
    ax = fig.axes[0]
    gids = {line.get_gid() for line in ax.lines}
    assert {"special:BP1", "special:LP2", "special:UZ3"} <= gids
    texts = {t.get_text() for t in ax.texts}
    assert {"BP1", "LP2", "UZ3"} <= texts
    assert min(t.get_fontsize() for t in ax.texts) >= 9
    lp = next(line for line in ax.lines if line.get_gid() == "special:LP2")
    assert (lp.get_xdata()[0], lp.get_ydata()[0]) == (0.4, 0.4)  # the fold, where it is


def test_convergence_figure():
    p = tk.Params(q=1, kappa=0.4, b1=0.3, b3=0.5)
    res = SimpleNamespace(n=[64, 128, 256], error=[1e-2, 5e-3, 2.5e-3], error_std=[0] * 3,
                          seeds=1, rate=1.0, error_nodal=[2e-2, 1e-2, 5e-3],
                          error_nodal_std=[0] * 3, rate_nodal=1.0,
                          error_projection=[1e-3] * 3, prefactor=0.64, t_end=2.0, params=p,
                          graph="ring", critical_b1=[0.1, 0.11, 0.115], critical_b1_cl=0.12,
                          critical_mode_cl=1)
    fig = convergence.plot_convergence(res)
    _check(fig, ("q", "kappa", "sigma", "b1", "b3"))
    hlines = [line for line in fig.axes[1].lines if line.get_gid() == f"{CRITICAL_GID}:b1q"]
    assert hlines and float(np.asarray(hlines[0].get_ydata())[0]) == 0.12


def test_theory_figures_have_titles_and_readable_legends():
    fig, _ = viz_theory.fig_4b(num=20)
    assert "sigma = 0" in _titles(fig) and _critical(fig, "kappa_q")
    leg = fig.axes[0].get_legend()
    assert min(t.get_fontsize() for t in leg.get_texts()) >= 9
    fig, _ = viz_theory.fig_4c(num=21)
    assert "kappa = 0.4" in _titles(fig)
    assert min(t.get_fontsize() for t in fig.axes[0].get_legend().get_texts()) >= 9
