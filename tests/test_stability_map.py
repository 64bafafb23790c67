"""Stability maps from curves of events (continuation.maps, viz.maps, twistkit map)."""

from __future__ import annotations

import json

import jsonschema
import numpy as np
import pytest

import twistkit as tk
from twistkit.cli import main
from twistkit.cli.schemas import load_schema
from twistkit.continuation import open_branches
from twistkit.continuation.curve_results import Curves
from twistkit.continuation.maps import (
    MapOptions,
    brute_force_regions,
    stability_map,
    sweep_agreement,
)
from twistkit.errors import ParameterError
from twistkit.theory import spectrum as sp

CL = ["--model", "cl", "--modes", "16", "--q", "1", "--kappa", "0.4"]


def _cl(**kw) -> tk.ContinuumProblem:
    return tk.ContinuumProblem(tk.Params(**(dict(q=1, kappa=0.4) | kw)), modes=16)


def test_map_regions_follow_the_exact_boundary_and_the_fold_curve():
    m = stability_map(_cl(), MapOptions(("b1", 0.0, 0.5), ("b3", 0.0, 1.0), 51))
    b1c = sp.critical_b1(1, 0.4, 0.0)[0]
    twisted = (m.regions & 1).astype(bool)
    assert np.array_equal(twisted, np.broadcast_to(m.xs[None, :] > b1c, m.regions.shape))
    (dp,) = [p for p in m.curves.codim2 if p.kind == "degenerate-pitchfork"]
    both = m.regions == 3
    rows = np.flatnonzero(both.any(axis=1))
    # hysteresis only on the subcritical side of the degenerate point, widest at b3 = 0
    assert rows.size and m.ys[rows].max() < dp.value2 and rows.min() == 0
    widths = both.sum(axis=1)
    assert np.all(np.diff(widths[rows]) <= 0)
    assert not (m.regions == 0).any()
    assert (m.regions[:, m.xs < b1c] == 2).all()


def test_map_agrees_with_simulations_on_a_small_grid():
    """A 5 x 5 version of the brute-force comparison (benchmarks/bench_curves.py
    --agreement runs the 21 x 21 one): every mismatch lies within one grid cell of a curve
    (where the dynamics slow down)."""
    m = stability_map(_cl(), MapOptions(("b1", 0.0, 0.5), ("b3", 0.0, 1.0), 5))
    bf = brute_force_regions(_cl(), m.xs, "b3", m.ys, t_end=600.0)
    got = sweep_agreement(m, bf)
    assert got["cells"] == 25 and got["agreement"] >= 0.92
    assert all(mm["distance"] <= 1.0 for mm in got["mismatches"])
    # the branch's stable states at b3 = 0 reach max |v| > 2.5 (and wind 0 times) below
    # b1 = 0.15: the simulations land there, as the map says
    assert (bf[0, m.xs < 0.13] == 2).all() and (m.regions[0, m.xs < 0.13] == 2).all()


@pytest.mark.slow
def test_map_agrees_with_simulations_on_the_21_by_21_grid():
    """The acceptance comparison: the CL's (32 modes) map against simulations at all 441
    points, at least 98 % equal, every mismatch within one grid cell of a curve."""
    prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4), modes=32)
    m = stability_map(prob, MapOptions(("b1", 0.0, 0.5), ("b3", 0.0, 1.0), 21))
    got = sweep_agreement(m, brute_force_regions(prob, m.xs, "b3", m.ys))
    assert got["cells"] == 441 and got["agreement"] >= 0.98
    assert all(mm["distance"] <= 1.0 for mm in got["mismatches"])


def test_sweep_agreement_measures_the_distance_to_the_nearest_curve():
    m = stability_map(_cl(), MapOptions(("b1", 0.0, 0.5), ("b3", 0.0, 1.0), 11))
    b1c = sp.critical_b1(1, 0.4, 0.0)[0]
    sweep = m.regions.copy()
    i = int(np.argmin(np.abs(m.xs - b1c)))
    sweep[9, i] ^= 1  # b3 = 0.9: above the degenerate point, only the pitchfork curve
    sweep[9, 0] ^= 2
    got = sweep_agreement(m, sweep)
    assert got["agreement"] == 1 - 2 / 121
    near, far = sorted(got["mismatches"], key=lambda mm: mm["distance"])
    assert near["distance"] == pytest.approx(abs(m.xs[i] - b1c) / (m.xs[1] - m.xs[0]))
    assert far["x"] == 0.0 and far["distance"] == pytest.approx(b1c / (m.xs[1] - m.xs[0]))
    with pytest.raises(ParameterError):
        sweep_agreement(m, sweep[:5])


def test_delay_map_is_stable_below_the_critical_delay():
    from twistkit.continuation import twisted_spectrum
    from twistkit.theory.robustness.delay import critical_delay

    prob = _cl(b3=0.5)
    m = stability_map(prob, MapOptions(("b1", 0.0, 1.0), ("delay", 0.0, 5.0), 21))
    lam, _ = twisted_spectrum(prob, "b1", 0.0)
    for i in (8, 12, 20):
        tau_c = critical_delay(lam, m.xs[i]).tau_c
        col = m.regions[:, i]
        assert np.array_equal(col == 1, m.ys < tau_c)


@pytest.mark.parametrize("bad, name", [
    (dict(x=("b3", 0.0, 1.0)), "x"), (dict(x=("b1", 0.5, 0.1)), "x"),
    (dict(y=("omega", 0.0, 1.0)), "y"), (dict(y=("kappa", 0.1, 0.9)), "y"),
    (dict(resolution=1), "resolution"),
])
def test_map_options_refuse_bad_axes(bad, name):
    with pytest.raises(ParameterError) as err:
        MapOptions(**bad)
    assert err.value.name == name


def test_cli_map_json_plot_and_saved_curves(capsys, tmp_path):
    out, png = tmp_path / "m", tmp_path / "map.png"
    code = main(["map", *CL, "--x", "b1=0:0.5", "--y", "b3=0:1", "--resolution", "21",
                 "--json", "--out", str(out), "--plot", str(png)])
    doc = json.loads(capsys.readouterr().out)
    jsonschema.Draft202012Validator(load_schema("map")).validate(doc)
    assert code == 0 and png.stat().st_size > 0
    assert abs(sum(doc["regions"].values()) - 1) < 1e-12 and doc["regions"]["both"] > 0
    assert [p["kind"] for p in doc["codim2"]] == ["degenerate-pitchfork"]
    saved = Curves.from_branches(open_branches(out))
    assert saved.to_dict()["curves"] == doc["curves"]


@pytest.mark.parametrize("argv, flag", [
    (["--x", "b1=0:0.5", "--y", "kappa=0.1:0.4", "--model", "km", "--n", "30"], "--y"),
    (["--x", "b1=0.5:0.1", "--y", "b3=0:1", *CL], "--x"),
    (["--x", "b1=0:0.5", "--y", "b3", *CL], "--y"),
    (["--x", "b1=0:0.5", "--y", "b3=0:1", "--resolution", "1", *CL], "--resolution"),
])
def test_cli_map_bad_input_exits_2_with_one_line(capsys, tmp_path, argv, flag):
    out = tmp_path / "m"
    code = main(["map", *argv, "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and flag in err
    assert not out.exists()


def test_cli_map_overlay_needs_a_sweep_store(capsys, tmp_path):
    code = main(["map", *CL, "--x", "b1=0:0.5", "--y", "b3=0:1", "--plot",
                 str(tmp_path / "m.png"), "--overlay-sweep", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "--overlay-sweep" in err and "sweep store" in err
    assert not (tmp_path / "m.png").exists()


def _km(**kw) -> tk.KuramotoProblem:
    p = dict(n=40, q=1, kappa=0.4, b1=0.0, b3=0.0) | kw
    return tk.KuramotoProblem(tk.Params(**p), backend="numpy")


def _at(res, b1: float, stable: bool) -> list[tuple[float, np.ndarray]]:
    """``(r, state)`` of the bifurcating branches' points round ``b1`` (interpolated
    linearly), of the stable or the unstable parts."""
    out = []
    for br in res.branches[1:]:
        v = np.asarray(br.values)
        for k in range(len(v) - 1):
            if (v[k] - b1) * (v[k + 1] - b1) <= 0 and v[k] != v[k + 1] and bool(
                    br.stable[k]) == bool(br.stable[k + 1]) == stable:
                t = (b1 - v[k]) / (v[k + 1] - v[k])
                out.append(((1 - t) * br.r[k] + t * br.r[k + 1],
                            (1 - t) * br.states[k] + t * br.states[k + 1]))
    return out


def test_km_hysteresis_simulations_land_on_the_branch_the_map_predicts():
    """At three points between the pitchfork and the fold (both stable), runs started just
    below the unstable branch end on the twisted state, runs started just above it on the
    stable bifurcating branch."""
    import scipy.integrate as sint

    from twistkit.continuation import ContinuationOptions, PseudoArclength, continuation
    from twistkit.continuation.options import SwitchOptions

    m = stability_map(_km(), MapOptions(("b1", 0.0, 0.5), ("b3", 0.0, 0.4), 41))
    x = np.asarray(_km().x)
    wave = np.exp(-2j * np.pi * x)
    opts = ContinuationOptions(start=0.0, stop=0.5, switching=SwitchOptions(lattice="both"))
    for b3 in (0.0, 0.08, 0.16):
        j = int(np.argmin(np.abs(m.ys - b3)))
        inside = np.flatnonzero(m.regions[j] == 3)
        assert inside.size >= 2
        b1 = float(m.xs[(inside[0] + inside[-1]) // 2])
        res = continuation(_km(b3=b3), PseudoArclength(), opts)
        r_saddle, saddle = min(_at(res, b1, False), key=lambda c: c[0])
        r_stable = max(c[0] for c in _at(res, b1, True))
        assert 0 < r_saddle < r_stable
        prob = _km(b3=b3, b1=b1)
        ends = [sint.solve_ivp(prob.rhs, (0.0, 800.0), f * saddle, method="LSODA",
                               rtol=1e-8, atol=1e-10).y[:, -1] for f in (0.8, 1.2)]
        assert float(np.max(np.abs(ends[0]))) < 1e-3
        assert abs(2 * abs(np.mean(ends[1] * wave)) - r_stable) < 0.01
