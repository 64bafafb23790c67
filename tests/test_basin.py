"""Tests of the basin experiment (twistkit.experiments.basin) and ``twistkit basin``."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.stats import binomtest

import twistkit as tk
from twistkit.cli import main
from twistkit.errors import ParameterError
from twistkit.experiments import basin as bs
from twistkit.experiments.basin import (
    BasinOptions,
    BasinResult,
    classify_state,
    initial_deviation,
    open_basin_store,
    run_basin,
    run_basin_grid,
    wilson_interval,
    winding_number,
)
from twistkit.experiments.basin import run as basin_run
from twistkit.experiments.cluster import Execution
from twistkit.experiments.ensemble import run_member
from twistkit.experiments.sweep import SweepStoreError
from twistkit.guards import MIN_S_PER_OSC_EVAL, RUNAWAY_S
from twistkit.theory import finite_n_critical_b1
from twistkit.viz import basin as viz_basin

OPT = BasinOptions(samples=1)


# --------------------------------------------------------------------------- statistics
@pytest.mark.parametrize("k, n", [(0, 10), (1, 10), (5, 10), (10, 10), (372, 2000), (3, 7)])
def test_wilson_matches_scipy(k, n):
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(ci.low, abs=1e-12) and hi == pytest.approx(ci.high, abs=1e-12)


def test_wilson_vectorised_and_bad_total():
    k = np.array([0, 3, 7])
    lo, hi = wilson_interval(k, 7)
    assert lo[0] == 0.0 and hi[2] == 1.0 and np.all(lo <= k / 7) and np.all(hi >= k / 7)
    assert lo[1] == pytest.approx(wilson_interval(3, 7)[0], abs=0)
    with pytest.raises(ParameterError):
        wilson_interval(0, 0)


# --------------------------------------------------------------------------- winding, classes
@pytest.mark.parametrize("q", [-3, -1, 0, 1, 2, 4])
def test_exact_twisted_states_classified(q):
    n = 40
    k = np.arange(1, n + 1)
    u = 2 * np.pi * q * k / n + 1.234 + 2 * np.pi * 5  # any rotation, unwrapped or not
    assert winding_number(u) == q and winding_number(np.mod(u, 2 * np.pi)) == q
    c = classify_state(u, np.full(n, 0.3), OPT)
    assert (c.winding, c.kind) == (q, "twisted") and c.deviation < 1e-12
    # reflection reverses the winding; a small perturbation keeps the class
    assert winding_number(-u) == -q
    rng = np.random.default_rng(1)
    c2 = classify_state(u + 1e-3 * rng.standard_normal(n), np.zeros(n), OPT)
    assert c2.kind == "twisted" and c2.winding == q and 1e-4 < c2.deviation < 1e-2


def _final(p, t_end, save_every):
    res = tk.simulate(p, tk.RunSettings(t_end=t_end, save_every=save_every, seed=3))
    u = res.u[-1]
    du = res.problem.phase_rhs(res.t[-1], u)
    return res, u, du


def test_modulated_state_from_a_run():
    n, q, kap = 50, 2, 0.4
    b1c = finite_n_critical_b1(n, q, kap, 0.0)[0]
    p = tk.Params(n=n, q=q, kappa=kap, sigma=0.0, b1=0.7 * b1c, b3=0.5)
    res, u, du = _final(p, 800.0, 200.0)
    c = classify_state(u, du, OPT)
    assert (c.winding, c.kind) == (q, "modulated")
    # r by an independent route: the leading-term fit of twistkit.estimators
    assert c.r == pytest.approx(res.summary()["r"], rel=1e-9)
    assert c.r > 0.1


def test_oscillating_state_from_a_run():
    n, q, kap, sig = 50, 2, 0.4, math.pi / 3
    b1c = finite_n_critical_b1(n, q, kap, sig)[0]
    p = tk.Params(n=n, q=q, kappa=kap, sigma=sig, b1=0.7 * b1c, b3=0.5)
    res, u, du = _final(p, 800.0, 0.25)
    c = classify_state(u, du, OPT)
    assert (c.winding, c.kind) == (q, "oscillating")
    s = res.summary()
    assert s["oscillating"] and c.r == pytest.approx(s["r"], rel=1e-6)
    # the instantaneous rotation rate agrees with the fitted one of the run's last window
    assert abs(c.psi_rate) == pytest.approx(abs(s["rotation_rate"]), rel=1e-3)


def test_random_state_is_other():
    n = 60
    rng = np.random.default_rng(0)
    u = rng.uniform(0, 2 * np.pi, n)
    p = tk.Params(n=n, q=1, kappa=0.1, b1=0.0, b3=0.0)
    du = tk.KuramotoProblem(p).phase_rhs(0.0, u)
    assert classify_state(u, du, OPT).kind == "other"


# --------------------------------------------------------------------------- sampling
def test_samples_reproducible_from_seed_and_index():
    th = 2 * np.pi * np.arange(1, 31) / 30
    a = BasinOptions(samples=5, init="paper", spread=0.5, seed=7)
    b = a.replace(samples=500)
    assert np.array_equal(initial_deviation(a, th, 3), initial_deviation(b, th, 3))
    assert not np.array_equal(initial_deviation(a, th, 3), initial_deviation(a, th, 4))
    v = initial_deviation(a, th, 0)
    assert np.all(np.abs(v) <= 0.5 * np.pi)
    u = initial_deviation(BasinOptions(samples=1), th, 0)
    assert np.all((u >= -np.pi) & (u < np.pi))
    g = np.concatenate([initial_deviation(BasinOptions(init="gaussian", spread=0.2), th, i)
                        for i in range(200)])
    assert g.std() == pytest.approx(0.2, rel=0.1)  # 6000 draws: sd of the estimate ~1 %


@pytest.mark.parametrize(
    "kw, name",
    [({"samples": 0}, "samples"), ({"spread": 0.0}, "spread"), ({"spread": -1.0}, "spread"),
     ({"init": "sphere"}, "init"), ({"t_max": 0.0}, "t_max"), ({"growth": 0.5}, "growth"),
     ({"seed": -1}, "seed"), ({"tol_twisted": float("nan")}, "tol_twisted"),
     ({"t_segment": 10.0, "segment_max": 5.0}, "segment_max")],
)
def test_options_validated(kw, name):
    with pytest.raises(ParameterError) as err:
        BasinOptions(**kw)
    assert err.value.name == name


# --------------------------------------------------------------------------- runs
RING = tk.Params(n=16, q=1, kappa=1 / 16, sigma=0.0, b1=0.0, b3=0.0)


def test_certificate_agrees_with_long_integration(monkeypatch):
    opt = BasinOptions(samples=12, seed=2)
    cert = run_basin(RING, opt)
    assert cert.certified.all() and cert.ok
    # independent route: the ensemble's member run to t = 3000 (relaxation time n^3/4pi^2
    # ~ 100) from the same initial states, classified at the end
    problem = tk.KuramotoProblem(RING)
    for i in range(opt.samples):
        v0 = initial_deviation(opt, problem.theta, i)
        _, res = run_member(RING, tk.RunSettings(t_end=3000, save_every=3000, rtol=1e-9,
                                                 atol=1e-11), v0=v0, keep="final")
        u = res.u[-1]
        c = classify_state(u, problem.phase_rhs(3000.0, u), opt)
        assert (c.winding, c.kind) == (cert.winding[i], "twisted")
    # and the general segment rule (no certificate) reaches the same classes
    monkeypatch.setattr(basin_run, "_certifiable", lambda *a: False)
    slow = run_basin(RING, opt.replace(t_max=2e4))
    assert slow.ok and not slow.certified.any()
    assert np.array_equal(slow.winding, cert.winding) and (slow.kind == "twisted").all()
    assert np.all(slow.t_class >= cert.t_class)


def test_threads_and_index_subsets_give_identical_records():
    opt = BasinOptions(samples=10, seed=5)
    a = run_basin(RING, opt, workers=1)
    b = run_basin(RING, opt, workers=2)
    c = run_basin(RING, opt, indices=[7, 8, 9])
    for f in ("winding", "kind", "t_class", "r", "deviation"):
        assert np.array_equal(getattr(a, f), getattr(b, f))
        assert np.array_equal(getattr(a, f)[7:], getattr(c, f))


def test_nothing_dropped_when_t_max_is_short():
    p = tk.Params(n=20, q=1, kappa=0.2, b1=0.0, b3=0.0)
    res = run_basin(p, BasinOptions(samples=6, t_max=1e-3, t_segment=1e-3))
    assert res.samples == 6 and res.unclassified == 6 and not res.settled.any()
    s = res.summary()
    assert s["fractions"] == [] and s["unclassified"] == 6 and res.messages
    assert np.all(res.t_final == pytest.approx(1e-3))


def test_strong_feedback_reaches_target_and_dataset_roundtrip(tmp_path):
    p = tk.Params(n=30, q=2, kappa=0.4, sigma=0.0, b1=1.2, b3=0.5)
    res = run_basin(p, BasinOptions(samples=15, init="paper", seed=1))
    tg = res.target()
    assert tg["count"] == 15 and tg["ci"][1] == 1.0
    path = res.save(tmp_path / "b.nc")
    import xarray as xr

    with xr.open_dataset(path) as ds:
        assert ds.sizes["sample"] == 15 and (ds.winding.values == 2).all()
        assert json.loads(ds.attrs["options"])["init"] == "paper"
    back = BasinResult.from_record(json.loads(json.dumps(res.to_record())))
    assert back.fractions() == res.fractions()


def test_sigma_lag_ring_needs_a_neighbour():
    with pytest.raises(ParameterError) as err:
        run_basin(tk.Params(n=20, q=1, kappa=0.04), OPT)
    assert err.value.name == "kappa"


# --------------------------------------------------------------------------- grid store
GP = tk.Params(n=24, q=1, kappa=0.25, sigma=0.0, b1=0.4, b3=0.5)
GO = BasinOptions(samples=6, init="paper", seed=0, t_max=2000)


def test_grid_store_resume_and_mismatch(tmp_path):
    store = tmp_path / "g"
    kw = dict(out=store, execution=Execution(processes=False, workers=1))
    a = run_basin_grid(GP, GO, {"spread": [0.5, 1.5]}, **kw)
    assert a.stats["computed"] == 2 and len(list((store / "points").glob("*.json"))) == 2
    # a killed run leaves some points; the rerun computes only the missing one
    (store / "points" / "p0000001.json").unlink()
    b = run_basin_grid(GP, GO, {"spread": [0.5, 1.5]}, **kw)
    assert b.stats["computed"] == 1 and b.stats["reused"] == 1
    for ra, rb in zip(a.results, b.results, strict=True):
        assert ra.fractions() == rb.fractions()
    assert open_basin_store(store).results[1].fractions() == a.results[1].fractions()
    ds = b.to_dataset()
    assert ds.target_fraction.dims == ("spread",)
    viz_basin.plot_target_fraction(b, tmp_path / "t.png", reference=0.3)
    assert (tmp_path / "t.png").stat().st_size > 0
    with pytest.raises(SweepStoreError, match="different configuration"):
        run_basin_grid(GP, GO.replace(samples=7), {"spread": [0.5, 1.5]}, **kw)


# --------------------------------------------------------------------------- CLI
CLI = ["basin", "--n", "16", "--kappa", "1/16", "--samples", "8"]


@pytest.mark.parametrize(
    "extra, needle",
    [(["--samples", "0"], "--samples"), (["--init", "paper", "--spread", "0"], "--spread"),
     (["--init", "sphere"], "--init"), (["--t-max", "0"], "--t-max"),
     (["--samples", "two"], "--samples"), (["--kappa", "1/20"], "--kappa"),
     (["--grid", "omega=1,2"], "unknown parameter"),
     # out of all proportion: a TiB of records; days even if every sample settled at once
     (["--samples", "1e12"], "--samples"), (["--n", "1e7", "--samples", "1e6"], "days"),
     (["--grid", "spread=0.5,1", "--samples", "1e9"], "--samples")],
)
def test_cli_bad_input_exit_2_one_line_no_file(tmp_path, capsys, extra, needle):
    out = tmp_path / "o"
    rc = main([*CLI, *extra, "--out", str(out), "--plot", str(tmp_path / "f.png")])
    err = capsys.readouterr().err
    assert rc == 2 and needle in err and len(err.strip().splitlines()) == 1
    assert err.startswith("twistkit basin: error:")
    assert not out.exists() and not (tmp_path / "f.png").exists()


def test_cli_json_out_plot(tmp_path, capsys):
    rc = main([*CLI, "--json", "--out", str(tmp_path / "o"), "--plot", str(tmp_path / "w.png"),
               "--workers", "1"])
    assert rc == 0
    s = json.loads(capsys.readouterr().out)
    assert s["samples"] == 8 and s["unclassified"] == 0
    assert sum(f["count"] for f in s["fractions"]) == 8
    assert all(f["ci"][0] <= f["fraction"] <= f["ci"][1] for f in s["fractions"])
    assert {"winding", "kind", "count", "fraction", "ci"} <= set(s["fractions"][0])
    assert (tmp_path / "o" / "basin.nc").exists() and (tmp_path / "w.png").stat().st_size
    assert isinstance(s["wall_s"], float)


def test_cli_grid_mismatch_exit_2(tmp_path, capsys, monkeypatch):
    real = bs.run_basin_grid
    monkeypatch.setattr(bs, "run_basin_grid",
                        lambda *a, **k: real(*a, **{**k, "execution": dataclasses.replace(
                            k["execution"], processes=False)}))
    args = [*CLI, "--init", "paper", "--b1", "0.4", "--b3", "0.5", "--kappa", "0.25",
            "--grid", "b1=0.3,0.6", "--out", str(tmp_path / "g"), "--workers", "1"]
    assert main([*args, "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert len(s["grid"]) == 2 and s["computed"] == 2 and s["grid"][0]["b1"] == 0.3
    rc = main([*args, "--samples", "9"])
    err = capsys.readouterr().err
    assert rc == 2 and "different configuration" in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow
def test_cli_grid_sigkill_then_rerun_computes_only_missing(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    src = Path(__file__).resolve().parents[1] / "src"
    env = {**os.environ, "PYTHONPATH": str(src)}
    store = tmp_path / "killed"
    cmd = [sys.executable, "-m", "twistkit", "basin", "--n", "24", "--kappa", "0.25", "--q",
           "1", "--b1", "0.4", "--b3", "0.5", "--init", "paper", "--samples", "300",
           "--grid", "spread=0.5:3:8", "--workers", "1", "--json", "--out", str(store)]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)
    points = store / "points"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if points.exists() and len(list(points.glob("*.json"))) >= 2:
            break
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(10)
    before = {p.name: p.stat().st_mtime_ns for p in points.glob("*.json")}
    # about 0.25 s a point: the kill lands with several of the 8 points still to do
    assert 2 <= len(before) < 8 and not (store / "basin.nc").exists()
    rerun = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    s = json.loads(rerun.stdout)
    assert s["reused"] == len(before) and s["computed"] == 8 - len(before)
    after = {p.name: p.stat().st_mtime_ns for p in points.glob("*.json")}
    assert all(after[k] == v for k, v in before.items())
    ref = open_basin_store(store)
    assert [r.samples for r in ref.results] == [300] * 8
    assert all(r.ok for r in ref.results)


def test_check_basin_bounds_memory_and_time_from_below():
    from twistkit.experiments import basin as bs

    bs.check_basin(tk.Params(n=100, kappa=0.4), bs.BasinOptions())  # the defaults
    big = tk.Params(n=10**7, kappa=0.4)
    opts = bs.BasinOptions(samples=1000)
    least = 1000 * 10**7 * opts.t_segment * MIN_S_PER_OSC_EVAL  # 2e3 s: allowed
    assert least < RUNAWAY_S
    bs.check_basin(big, opts)
    # the bound scales with samples and n and divides by the workers
    with pytest.raises(ParameterError, match=r"on 1 worker.*at least 2.3 days"):
        bs.check_basin(big, opts.replace(samples=100_000))
    bs.check_basin(big, opts.replace(samples=40_000), workers=4)
    with pytest.raises(ParameterError, match="kappa"):
        bs.check_basin(tk.Params(n=10, kappa=0.05), opts)


def test_tolerance_below_double_precision_is_refused():
    with pytest.raises(ParameterError) as e:
        BasinOptions(rtol=1e-300, atol=1e-300)
    assert e.value.name == "rtol"
    with pytest.raises(ParameterError) as e:
        tk.RunSettings(t_end=10, rtol=1e-15)
    assert e.value.name == "rtol"
    assert BasinOptions(rtol=1e-14).step.rtol == 1e-14


def test_basin_whose_every_sample_failed_exits_1(monkeypatch, capsys):
    def failed(problem, stepper, options, index, certify):
        return (0, "other", False, False, 1.0, 1.0, 0.0, 1.0, "solver_failed")

    monkeypatch.setattr(basin_run, "_run_sample", failed)
    rc = main(["basin", "--n", "30", "--kappa", "1/30", "--samples", "3", "--workers", "1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and len(err) == 1
    assert "every one of the 3 samples failed" in err[0]
    assert tk.Status.SOLVER_FAILED.message in err[0]


def test_non_empty_out_refused_before_any_sample(monkeypatch, tmp_path, capsys):
    def never(*args):
        raise AssertionError("a sample ran")

    monkeypatch.setattr(basin_run, "_run_sample", never)
    (tmp_path / "other.txt").write_text("x")
    rc = main(["basin", "--samples", "3000", "--out", str(tmp_path)])
    assert rc == 2 and "non-empty directory" in capsys.readouterr().err


def test_an_unreachable_scheduler_leaves_no_new_basin_store(tmp_path, monkeypatch):
    from twistkit.experiments.basin import grid as basin_grid
    from twistkit.experiments.cluster import ClusterError

    def unreachable(*args, **kwargs):
        raise ClusterError("scheduler 'tcp://127.0.0.1:1': cannot connect (test)")

    monkeypatch.setattr(basin_grid, "dask_client", unreachable)
    ex = Execution(scheduler="tcp://127.0.0.1:1")
    out = tmp_path / "bs"
    with pytest.raises(ClusterError, match="cannot connect"):
        run_basin_grid(GP, GO, {"spread": [0.5, 1.5]}, out=out, execution=ex)
    assert not out.exists()
    mine = tmp_path / "mine"  # a folder that was there before is the user's: kept
    mine.mkdir()
    with pytest.raises(ClusterError):
        run_basin_grid(GP, GO, {"spread": [0.5, 1.5]}, out=mine, execution=ex)
    assert (mine / "sweep.json").exists()


def test_a_first_segment_longer_than_the_default_longest_is_named_as_such(capsys):
    """The longest segment has no flag: a too long first segment names ``t_segment``."""
    from twistkit.experiments.basin import Schedule

    with pytest.raises(ParameterError) as err:
        Schedule(t_segment=2000.0)
    assert err.value.name == "t_segment"
    assert main(["basin", "--n", "30", "--kappa", "0.2", "--samples", "2",
                 "--t-segment", "2000"]) == 2
    line = capsys.readouterr().err.strip().splitlines()
    assert len(line) == 1 and "--t-segment:" in line[0] and "--segment-max" not in line[0]
