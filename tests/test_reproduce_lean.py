"""The lighter routes of the reproduction give what the direct ones give:
the run record without the phase history, the deferred native build, and the continued
branches computed in a task of their own."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
import xarray as xr

from _reproduce_smoke import smoke_report  # noqa: F401 (a fixture)
from twistkit.experiments.simulate import simulate
from twistkit.params import Params, RunSettings
from twistkit.reproduce.experiments import (
    MODES,
    POINT_SAVE_FROM,
    RunSpec,
    experiments,
    replace_b1,
    run_spec,
)
from twistkit.reproduce.runner import execute, sample_nodes
from twistkit.solve.kernels import integrator
from twistkit.solve.options import BuildPolicy


def _spec(store: str, sigma: float = 0.0) -> RunSpec:
    return RunSpec(q=2, kappa=0.4, sigma=sigma, b1=0.5, b3=0.5, n=60, t_end=20.0,
                   save_every=0.5, seed=0, store=store, frames=10)


@pytest.mark.parametrize("store, sigma", [("trajectory", 0.0), ("point", np.pi / 3)])
def test_run_record_has_the_bits_of_the_full_dataset(store, sigma):
    spec = _spec(store, sigma)
    ds = execute(spec)
    res = simulate(Params(n=60, q=2, kappa=0.4, sigma=sigma, b1=0.5, b3=0.5,
                          target="continuum"),
                   RunSettings(t_end=20.0, save_every=0.5, seed=0), raise_on_failure=False)
    full = res.dataset  # the direct route: u(time, node) and every estimator
    if store == "point":  # t = 0 and the last 20 % (POINT_SAVE_FROM): the same bits there
        t = full["time"].values
        full = full.isel(time=(t == 0) | (t >= POINT_SAVE_FROM * 20.0))
        assert ds.sizes["time"] == full.sizes["time"] == 1 + 8 + 1
    assert "u" not in ds and "order_parameter" not in ds
    for name in ("r", "psi", "Omega_t", "max_deviation", "time", "node"):
        assert ds[name].dtype == full[name].dtype and ds[name].dims == full[name].dims
        assert np.array_equal(ds[name].values, full[name].values), name  # bitwise
    u = full["u"].values
    np.testing.assert_array_equal(ds["u_final"].values, u[-1])
    # shape deviation recomputed from the stored phases: max_k |v_k - mean v|
    k = np.arange(1, 61)
    v = u - 2 * np.pi * 2 * k / 60
    np.testing.assert_array_equal(ds["shape_deviation"].values,
                                  np.abs(v - v.mean(axis=1, keepdims=True)).max(axis=1))
    if store == "trajectory":
        np.testing.assert_array_equal(ds["u_hist"].values, u[:, sample_nodes(60) - 1])
        assert ds["u_frames"].dtype == np.float32
    # the summary keeps the final order parameter that the time series no longer holds
    summary = json.loads(ds.attrs["summary"])
    assert summary["order_parameter"] == float(full["order_parameter"].values[-1])
    assert summary["order_parameter"] == pytest.approx(
        abs(np.mean(np.exp(1j * u[-1]))), abs=1e-14)
    direct = json.loads(full.attrs["summary"])
    # rms_deviation averages the saved times in [T/2, T]: a point run keeps [0.8 T, T]; and it
    # takes the same steps without the dense output's extra stages before 0.8 T
    skip = {"wall_s"} | ({"rms_deviation", "nfev"} if store == "point" else set())
    for key in set(direct) - skip:
        assert summary[key] == direct[key], key
    if store == "point":
        assert summary["nsteps"] == direct["nsteps"] and summary["nfev"] < direct["nfev"]


def test_to_dataset_leaves_out_only_what_is_asked():
    res = simulate(Params(n=50, q=1, kappa=0.3, b1=0.5, b3=0.5), RunSettings(t_end=5))
    full = res.dataset
    lean = res.to_dataset(phases=False, order_parameter=False)
    assert set(full.data_vars) - set(lean.data_vars) == {"u", "order_parameter"}
    no_u = res.to_dataset(phases=False)
    assert set(full.data_vars) - set(no_u.data_vars) == {"u"}
    xr.testing.assert_identical(full.drop_vars(["u", "order_parameter"]).drop_attrs(),
                                lean.drop_attrs())
    skip = {"created"}  # provenance time stamp
    assert {k: v for k, v in lean.attrs.items() if k not in skip} == {
        k: v for k, v in full.attrs.items() if k not in skip}


def test_native_build_is_deferred_by_the_build_policy_only(monkeypatch):
    calls = []
    monkeypatch.setattr(integrator, "load_native", lambda: None)  # no library: numba runs
    monkeypatch.setattr(integrator, "ensure_built", lambda: calls.append(1))
    p, s = Params(n=40, q=1, kappa=0.3, b1=0.5, b3=0.5), RunSettings(t_end=2, save_every=1)
    deferred = BuildPolicy(build_native=False)
    a = simulate(p, s, build=deferred)
    b = simulate(p, s, build=deferred)
    assert calls == []
    c = simulate(p, s)
    assert calls == [1]  # with the default policy a serial numba run builds it, as before
    assert not a.solution.extra["native"]
    np.testing.assert_array_equal(a.v, b.v)
    np.testing.assert_array_equal(a.v, c.v)


def _fake_runs(exp, mode):
    """Point runs with a known final r (the figure reads only r at the final time)."""
    runs, r = {}, {}
    for p in exp.panels:
        for i, b in enumerate(p.b1_values):
            key = run_spec(replace_b1(p, b), mode, "point").key()
            r[key] = 0.1 * i + 0.01 * p.q
            runs[key] = xr.Dataset({"r": ("time", [0.0, r[key]])})
    return runs, r


def test_precomputed_branches_draw_the_same_bifurcation_figure():
    import matplotlib.pyplot as plt

    from twistkit.reproduce.continued import panel_branches
    from twistkit.reproduce.figures import bifurcation_branches, bifurcation_figure

    mode = MODES["smoke"]
    exp = next(e for e in experiments(mode) if e.id == "fig:5b4")
    runs, r = _fake_runs(exp, mode)
    branches = bifurcation_branches(exp, mode)
    assert len(branches) == len(exp.panels)
    for br, p in zip(branches, exp.panels, strict=True):  # the panel's own continuation
        one = panel_branches(p.q, p.kappa, p.sigma, p.b3, list(p.b1_values), modes=32)
        assert br["kind"] == one["kind"]
        np.testing.assert_array_equal(br["r_at"], one["r_at"])
    out = []
    for given in (None, branches):
        fig, ds = bifurcation_figure(exp, runs, mode, given)
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
        plt.close(fig)
        out.append((buf.getvalue(), ds))
    xr.testing.assert_identical(out[0][1], out[1][1])
    assert out[0][0] == out[1][0]  # the same PNG, byte for byte
    np.testing.assert_array_equal(out[0][1]["r"].values.ravel(), list(r.values()))


def test_smoke_reproduction_draws_the_task_branches(smoke_report):  # noqa: F811
    """The bifurcation figures of the pipeline hold the branches of a direct continuation."""
    from twistkit.io import open_dataset
    from twistkit.reproduce.continued import panel_branches

    out, _ = smoke_report
    exp = next(e for e in experiments("smoke") if e.id == "fig:6a4")
    ds = open_dataset(out / "data" / "fig_6a4.nc")
    for i, p in enumerate(exp.panels):
        direct = panel_branches(p.q, p.kappa, p.sigma, p.b3, list(p.b1_values), modes=32)
        np.testing.assert_array_equal(ds["r_cont_at"].values[i], direct["r_at"])
        n = direct["b1"].size
        np.testing.assert_array_equal(ds["b1_cont"].values[i, :n], direct["b1"])


def _many_artists():
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(5, 4), dpi=60)
    x = np.linspace(0, 1, 200)
    for i, ax in enumerate(axes.ravel()):
        for j in range(10):
            ax.plot(x, np.sin(2 * np.pi * (j + 1) * x + i), ".", ms=1, label=f"k={j}")
        ax.legend(fontsize=5, ncol=5)
        ax.set_title(f"panel {i}")
    return fig, xr.Dataset({"x": ("p", x)})


def test_render_under_relaxed_gc_writes_the_same_png():
    import gc

    import matplotlib.pyplot as plt

    from twistkit.reproduce.pipeline import render

    before = gc.get_threshold()
    png, ds = render(_many_artists)
    assert gc.get_threshold() == before  # restored
    fig, _ = _many_artists()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    assert png == buf.getvalue() and png[:8] == b"\x89PNG\r\n\x1a\n"
    assert ds["x"].size == 200
