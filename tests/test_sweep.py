"""Tests of twistkit.experiments.sweep: grids, the store, resumption, failures, clusters."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from twistkit import ModelSpec, Params, RunSettings, open_sweep, run_sweep, simulate
from twistkit.errors import ParameterError
from twistkit.experiments.cluster import Execution
from twistkit.experiments.steady import SteadyOptions, run_to_steady_state
from twistkit.experiments.sweep import SweepStoreError, parse_grid, plan_sweep
from twistkit.solve.integrate import METHODS, Solution, Status, register_method

SRC = Path(__file__).resolve().parents[1] / "src"
BASE = Params(n=64, q=1, kappa=0.4, b1=0.1, b3=1.0)
SET = RunSettings(t_end=40, save_every=1)
OPTS = dict(t_max=200, processes=False, workers=2, progress=False)


def sweep(base, settings, grid, *, out, t_max=None, save_final=False, stats=None, model=None,
          **execution):
    """run_sweep with its option objects given as keywords; returns the dataset."""
    res = run_sweep(base, settings, grid, out, model=model, steady=SteadyOptions(t_max=t_max),
                    execution=Execution(**execution), save_final=save_final)
    if stats is not None:
        stats.update(res.stats)
    return res.dataset


# ------------------------------------------------------------------ grids
def test_parse_grid_forms():
    name, v = parse_grid("b1=0.1:0.3:3")
    assert name == "b1" and np.allclose(v, [0.1, 0.2, 0.3])
    name, v = parse_grid("sigma=0,pi/3")
    assert name == "sigma" and np.allclose(v, [0, math.pi / 3])
    name, v = parse_grid("seed=0:4:5")
    assert v.dtype.kind == "i" and v.tolist() == [0, 1, 2, 3, 4]
    assert parse_grid("b3=0.5")[1].tolist() == [0.5]


@pytest.mark.parametrize(
    "spec, name",
    [("b1=0:1:0", "grid b1 COUNT"), ("bogus=1,2", "grid"), ("b1", "grid"),
     ("b1=0:1", "grid b1"), ("n=10.5,20", "grid n"), ("b1=0.1,0.1", "grid b1"),
     ("b1=0:1:x", "grid b1 COUNT"), ("b1=0:1:1", "grid b1"), ("b1=__import__", "grid b1")],
)
def test_parse_grid_errors(spec, name):
    with pytest.raises(ParameterError) as err:
        parse_grid(spec)
    assert err.value.name == name


def test_plan_validates_every_point():
    with pytest.raises(ParameterError) as err:
        plan_sweep(BASE, SET, {"kappa": [0.3, 0.6]})
    assert err.value.name == "kappa"
    with pytest.raises(ParameterError) as err:
        plan_sweep(BASE, SET, {"t_end": [40, 400]}, steady=SteadyOptions(t_max=200))
    assert err.value.name == "t_max"
    with pytest.raises(ParameterError):
        plan_sweep(BASE, SET, {"n": [64, 80]}, save_final=True)
    plan = plan_sweep(BASE, SET, {"b1": [0.1, 0.2], "sigma": [0, 0.5]})
    assert plan.shape == (2, 2) and plan.size == 4
    # omega follows eq. (26) along a sigma axis when the base used the default
    assert plan.params[1].omega == pytest.approx(
        -math.sin(2 * math.pi * 0.4) * math.sin(0.5) / math.pi
    )


# ------------------------------------------------------------------ results
def test_sweep_matches_direct_runs(tmp_path):
    st: dict = {}
    grid = {"b1": [0.05, 0.3], "seed": [0, 1]}
    ds = sweep(BASE, SET, grid, out=tmp_path / "s", save_final=True, stats=st, **OPTS)
    assert dict(ds.sizes) == {"b1": 2, "seed": 2, "node": 64}
    assert st["points"] == 4 and st["computed"] == 4 and st["reused"] == 0
    for b1 in grid["b1"]:
        for seed in grid["seed"]:
            ss = run_to_steady_state(BASE.replace(b1=b1), SET.replace(seed=seed),
                                     SteadyOptions(t_max=200))
            pt = ds.sel(b1=b1, seed=seed)
            assert float(pt.r) == ss.r and float(pt.t_reached) == ss.t_reached
            assert bool(pt.converged) == ss.converged and int(pt.nfev) == ss.nfev
            np.testing.assert_array_equal(pt.v_final.values, ss.v)
    assert (ds.r.sel(b1=0.3) < 1e-5).all() and (ds.r.sel(b1=0.05) > 0.1).all()
    again = open_sweep(tmp_path / "s")
    xr.testing.assert_identical(ds, again)
    assert json.loads(again.attrs["config"])["grid"] == {"b1": [0.05, 0.3], "seed": [0, 1]}
    assert "git_commit" in again.attrs and again.attrs["complete"] == 1


def test_interrupted_sweep_resumes_and_equals_uninterrupted(tmp_path):
    grid = {"b1": [0.05, 0.1, 0.2, 0.3]}

    def stop_after_two(done, total):
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep(BASE, SET, grid, out=tmp_path / "a",
                  **{**OPTS, "workers": 1, "progress": stop_after_two})
    done = sorted((tmp_path / "a" / "points").glob("*.json"))
    assert len(done) == 2
    partial = open_sweep(tmp_path / "a")
    assert (partial.status == "missing").sum() == 2 and partial.attrs["complete"] == 0
    st: dict = {}
    ds = sweep(BASE, SET, grid, out=tmp_path / "a", stats=st, **OPTS)
    assert st["reused"] == 2 and st["computed"] == 2
    ref = sweep(BASE, SET, grid, out=tmp_path / "b", **OPTS)
    xr.testing.assert_equal(ds.drop_vars("wall_s"), ref.drop_vars("wall_s"))


def test_store_of_other_configuration_is_refused(tmp_path):
    sweep(BASE, SET, {"b1": [0.1]}, out=tmp_path / "s", **OPTS)
    with pytest.raises(SweepStoreError, match="different configuration"):
        sweep(BASE, SET, {"b1": [0.1, 0.2]}, out=tmp_path / "s", **OPTS)
    with pytest.raises(SweepStoreError, match="different configuration"):
        sweep(BASE.replace(b3=2.0), SET, {"b1": [0.1]}, out=tmp_path / "s", **OPTS)
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "x").write_text("x")
    with pytest.raises(SweepStoreError, match="not a twistkit sweep store"):
        sweep(BASE, SET, {"b1": [0.1]}, out=tmp_path / "junk", **OPTS)


def _fail_when_rtol_is_2e_9(problem, y0, t_eval, settings, progress=None):
    if settings.rtol == 2e-9:
        return Solution(t_eval[:1], np.asarray(y0)[None, :], Status.NONFINITE,
                        "the state became non-finite (test)")
    return METHODS["DOP853"](problem, y0, t_eval, settings, progress)


def test_failed_point_is_recorded_and_sweep_goes_on(tmp_path):
    register_method("test-fail", _fail_when_rtol_is_2e_9)
    st: dict = {}
    ds = sweep(BASE, SET.replace(method="test-fail"), {"rtol": [1e-9, 2e-9, 3e-9]},
                   out=tmp_path / "s", stats=st, **OPTS)
    assert ds.status.values.tolist() == ["success", "nonfinite", "success"]
    assert "non-finite (test)" in str(ds.message.sel(rtol=2e-9).values)
    assert not bool(ds.converged.sel(rtol=2e-9)) and st["failed"] == 1
    assert np.isfinite(ds.r.sel(rtol=1e-9)) and np.isfinite(ds.r.sel(rtol=3e-9))
    st2: dict = {}
    sweep(BASE, SET.replace(method="test-fail"), {"rtol": [1e-9, 2e-9, 3e-9]},
              out=tmp_path / "s", stats=st2, **OPTS)
    assert st2["computed"] == 0  # failures are results too; --retry-failed recomputes
    sweep(BASE, SET.replace(method="test-fail"), {"rtol": [1e-9, 2e-9, 3e-9]},
              out=tmp_path / "s", stats=st2, retry_failed=True, **OPTS)
    assert st2["computed"] == 1


# ------------------------------------------------------------------ a real cluster
def _spawn(args, log):
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    return subprocess.Popen([sys.executable, "-m", *args], env=env, stdout=log,
                            stderr=subprocess.STDOUT, start_new_session=True)


@pytest.mark.slow
def test_real_cluster_survives_worker_death(tmp_path):
    from distributed import Client

    sched_file = tmp_path / "scheduler.json"
    log = open(tmp_path / "cluster.log", "w")  # noqa: SIM115
    procs = [_spawn(["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
                     "--no-dashboard", "--scheduler-file", str(sched_file)], log)]
    try:
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        workers = [
            _spawn(["distributed.cli.dask_worker", "--scheduler-file", str(sched_file),
                    "--nthreads", "1", "--no-nanny", "--no-dashboard", "--host", "127.0.0.1"],
                   log)
            for _ in range(2)
        ]
        procs += workers
        watcher = Client(address, timeout=30)
        watcher.wait_for_workers(2, timeout=60)
        pid_of = watcher.run(os.getpid)
        killed = {}

        def kill_busy_worker(done, total):
            if killed or not 0 < done < total:  # after a first point, while points remain
                return
            # points remain, so a worker gets one soon; between two tasks (scheduler-side
            # queuing) no worker may hold one at this very instant: poll briefly
            busy: list = []
            deadline = time.monotonic() + 10
            while not busy and time.monotonic() < deadline:
                processing = watcher.processing()
                busy = [a for a, tasks in processing.items() if tasks]
                if not busy:
                    time.sleep(0.005)
            if not busy:
                return  # try after the next point
            target = next(w for w in workers if w.pid == pid_of[busy[0]])
            killed["tasks"] = processing[busy[0]]
            target.send_signal(signal.SIGKILL)
            target.wait(10)

        # the oscillating branch (sigma != 0) keeps the adaptive steps small: each point takes
        # a few tenths of a second warm, so a worker is still busy when the first point ends
        # (a converging point finishes in milliseconds once the kernels are cached)
        base = Params(n=1000, q=2, kappa=0.4, sigma=math.pi / 3, b1=0.2, b3=0.5)
        grid = {"b1": [0.2, 0.21, 0.22, 0.23, 0.24, 0.255]}
        settings = RunSettings(t_end=1500, save_every=50)
        st: dict = {}
        ds = sweep(base, settings, grid, out=tmp_path / "s", scheduler=address,
                       t_max=1500, progress=kill_busy_worker, stats=st)
        watcher.close()
        assert killed["tasks"]  # the worker was killed with work assigned to it
        assert workers[0].poll() is not None or workers[1].poll() is not None
        assert st["computed"] == 6 and st["failed"] == 0, [
            str(m) for m, s in zip(ds["message"].values, ds["status"].values, strict=True)
            if s != "success"]
        assert (ds.status == "success").all()
        for b1 in grid["b1"]:
            pt = ds.sel(b1=b1)
            ref = simulate(base.replace(b1=b1), settings.replace(t_end=float(pt.t_reached)))
            assert float(pt.r) == pytest.approx(ref.summary()["r"], rel=1e-6, abs=1e-9)
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait(10)
        log.close()


def test_batched_tasks_through_the_ensemble_equal_single_point_tasks(tmp_path):
    """batch > 1: each Dask task runs several points via
    twistkit.experiments.ensemble.steady_ensemble (threads); the dataset is the same as with
    one task per point."""
    grid = {"b1": [0.1, 0.15, 0.2, 0.3, 0.4]}
    settings = RunSettings(t_end=40, save_every=1)
    one = sweep(BASE, settings, grid, out=tmp_path / "one", processes=False, workers=1,
                    t_max=200, progress=False)
    st: dict = {}
    many = sweep(BASE, settings, grid, out=tmp_path / "many", processes=False, workers=1,
                     t_max=200, batch=3, threads=2, progress=False, stats=st)
    assert st["computed"] == 5 and st["failed"] == 0
    for name in ("r", "psi", "max_deviation", "t_reached", "nfev", "converged"):
        np.testing.assert_array_equal(one[name].values, many[name].values)
    with pytest.raises(ParameterError):
        sweep(BASE, settings, grid, out=tmp_path / "bad", batch=0)
    assert not (tmp_path / "bad").exists()


def test_kernel_parameter_axis_equals_direct_runs(tmp_path):
    """--grid kernel.ell: each point runs the model with its own exp:ell kernel."""
    model = ModelSpec("cl", modes=32, kernel="exp:0.2")
    base = Params(n=64, q=1, kappa=0.4, b1=0.2, b3=0.5)
    st = RunSettings(t_end=40)
    ds = run_sweep(base, st, {"kernel.ell": [0.1, 0.3]}, tmp_path / "k", model=model,
                   steady=SteadyOptions(t_max=200),
                   execution=Execution(processes=False, workers=1, progress=False)).dataset
    for ell in (0.1, 0.3):
        ss = run_to_steady_state(base, st, SteadyOptions(t_max=200),
                                 ModelSpec("cl", modes=32, kernel=f"exp:{ell!r}"))
        assert float(ds.r.sel({"kernel.ell": ell})) == ss.r
    assert json.loads(ds.attrs["config"])["kernel"] == "exp:0.2"
    with pytest.raises(ParameterError, match="kernel"):
        plan_sweep(base, st, {"kernel.A": [0.1]}, model)  # a cos parameter on an exp kernel
    with pytest.raises(ParameterError):
        plan_sweep(base, st, {"kernel.ell": [0.1]})  # no kernel in the model


def test_a_point_whose_stored_states_cannot_fit_is_refused_before_the_store(tmp_path, capsys):
    import twistkit as tk
    from twistkit.cli import main
    from twistkit.errors import ParameterError
    from twistkit.experiments.steady import SteadyOptions, check_steady_memory
    from twistkit.experiments.sweep import plan_sweep
    from twistkit.params import Params, RunSettings

    big = Params(n=10_000_000, q=1, kappa=0.4, b3=0.5)  # the problem fits, 1002 states do not
    check_steady_memory(big.replace(n=1000), RunSettings(), tk.ModelSpec(), SteadyOptions())
    with pytest.raises(ParameterError, match="save_every.*1002 states of 10000000"):
        check_steady_memory(big, RunSettings(), tk.ModelSpec(), SteadyOptions())
    with pytest.raises(ParameterError, match="save_every"):
        plan_sweep(big, RunSettings(), {"b1": [0.3, 0.4]})
    with pytest.raises(ParameterError, match="save_every"):
        tk.run_to_steady_state(big.replace(b1=0.3), RunSettings())
    out = tmp_path / "b"
    assert main(["bifurcation", "--b1", "0.3:0.6:5", "--n", "1e7", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--save-every" in err and len(err.strip().splitlines()) == 1 and not out.exists()


def test_a_sweep_out_of_all_proportion_is_refused_before_it_is_planned(tmp_path):
    import twistkit as tk
    from twistkit.errors import ParameterError
    from twistkit.experiments.cluster import Execution
    from twistkit.experiments.sweep.run import check_sweep_time
    from twistkit.guards import MIN_S_PER_OSC_EVAL, RUNAWAY_S

    base, st = tk.Params(n=100_000, q=1, kappa=0.4), tk.RunSettings(t_end=1000)
    grid = {"b1": np.linspace(0, 1, 1000), "b3": np.linspace(0, 1, 1000)}
    # sum of n * t_end = 1e14: 4.6 days even at MIN_S_PER_OSC_EVAL on one worker
    assert 1e6 * 1e5 * 1e3 * MIN_S_PER_OSC_EVAL > RUNAWAY_S
    with pytest.raises(ParameterError, match="grid.*1000000 points"):
        check_sweep_time(base, st, grid, None, Execution(workers=1))
    # n and t_end axes are summed over the product grid: 2 x (1e3 + 1e4) x (10 + 20) fits
    check_sweep_time(base, st, {"n": [1000, 10000], "t_end": [10.0, 20.0], "b1": [0.1, 0.2]},
                     None, Execution(workers=1))
    # an external cluster of unknown size: not refused (its capacity is not known)
    check_sweep_time(base, st, grid, None, Execution(scheduler="tcp://x:1"))
    out = tmp_path / "s"
    with pytest.raises(ParameterError, match="grid"):
        tk.run_sweep(base, st, grid, out, execution=Execution(workers=1, progress=False))
    assert not out.exists()


def test_an_unreachable_scheduler_leaves_no_new_store(tmp_path, monkeypatch):
    import twistkit.experiments.sweep.run as sweep_run
    from twistkit.experiments.cluster import ClusterError

    def unreachable(*args, **kwargs):
        raise ClusterError("scheduler 'tcp://127.0.0.1:1': cannot connect (test)")

    monkeypatch.setattr(sweep_run, "_run_on_dask", unreachable)
    grid = {"b1": [0.1, 0.2]}
    ex = dict(scheduler="tcp://127.0.0.1:1", batch=1, progress=False)
    out = tmp_path / "new"
    with pytest.raises(ClusterError, match="cannot connect"):
        sweep(BASE, SET, grid, out=out, t_max=200, **ex)
    assert not out.exists()  # the store this call made is gone
    # a folder that was there before is the user's: kept, with the (resumable) store in it
    mine = tmp_path / "mine"
    mine.mkdir()
    with pytest.raises(ClusterError):
        sweep(BASE, SET, grid, out=mine, t_max=200, **ex)
    assert (mine / "sweep.json").exists()
    # and the same store then resumes on a cluster that can be reached
    monkeypatch.undo()
    ds = sweep(BASE, SET, grid, out=mine, t_max=200, processes=False, workers=1, batch=1,
               progress=False)
    assert ds.sizes["b1"] == 2


# ------------------------------------------------------------------ stored records prove themselves
SMALL = Params(n=24, q=1, kappa=0.3, b1=0.3, b3=0.5)


def _three(out, save_final=False):
    return run_sweep(SMALL, RunSettings(t_end=20), {"b1": [0.3, 0.5, 0.7]}, out,
                     save_final=save_final,
                     execution=Execution(processes=False, workers=1, progress=False))


def _resign(path: Path, drop: tuple[str, ...] = (), **changes) -> None:
    """Alter a stored record and give it a valid checksum again (a forged record)."""
    from twistkit.experiments.sweep.store import record_checksum

    rec = json.loads(path.read_text())
    rec.update(changes)
    for k in drop:
        rec.pop(k, None)
    rec["checksum"] = record_checksum(rec)
    path.write_text(json.dumps(rec, allow_nan=True))


def test_stored_records_are_reused_only_when_they_prove_themselves(tmp_path):
    """A record without a checksum (whatever its values), a forged one of another point or
    another store, and forged values are recomputed, counted and reported; the recomputed
    values equal the first ones."""
    out = tmp_path / "s"
    first = _three(out)
    good = first.dataset["max_deviation"].values.copy()
    pts = out / "points"
    rec = json.loads((pts / "p0000000.json").read_text())
    del rec["checksum"]
    rec["r"] = 0.999  # an unsigned record: its values prove nothing
    (pts / "p0000000.json").write_text(json.dumps(rec, allow_nan=True))
    _resign(pts / "p0000001.json", point={"b1": 0.9})
    _resign(pts / "p0000002.json", config_hash="0" * 64)
    with pytest.warns(UserWarning) as caught:
        again = _three(out)
    text = " ".join(str(w.message) for w in caught)
    for fault in ("no checksum", "point", "config_hash", "3 stored point record(s)"):
        assert fault in text, fault
    assert (again.stats["rejected"], again.stats["reused"], again.stats["computed"]) == (3, 0, 3)
    np.testing.assert_allclose(again.dataset["max_deviation"].values, good, rtol=1e-6, atol=0)
    third = _three(out)
    assert (third.stats["rejected"], third.stats["reused"]) == (0, 3)


@pytest.mark.parametrize("changes, fault", [
    ({"r": float("nan")}, "not finite"), ({"r": -3.0}, "outside"), ({"psi": 4.0}, "outside"),
    ({"max_deviation": -1.0}, "outside"), ({"r": 5.0, "max_deviation": 1.0}, "twice"),
    ({"nfev": -5}, "nfev"), ({"wall_s": float("inf")}, "not finite"),
    ({"rotation_period": -1.0}, "outside"), ({"oscillating": True}, "rotation period"),
    ({"r": None}, "not a number"),
])
def test_sweep_record_values_are_checked(changes, fault):
    from twistkit.experiments.sweep.store import validate_sweep_record

    good = {"r": 0.2, "psi": 0.1, "Omega_t": 1.0, "max_deviation": 0.5, "rms_deviation": 0.3,
            "oscillating": False, "rotation_rate": 0.0, "rotation_period": float("nan"),
            "converged": True, "t_reached": 40.0, "nfev": 500, "wall_s": 0.1,
            "status": "success", "message": "stationary"}
    validate_sweep_record(good)
    failed = {**good, "status": "stiff", "r": float("nan"), "max_deviation": float("nan")}
    validate_sweep_record(failed)  # a failed point may lack values
    with pytest.raises(ValueError, match=fault):
        validate_sweep_record({**good, **changes})


def test_final_states_carry_their_checksum(tmp_path):
    out = tmp_path / "s"
    first = _three(out, save_final=True)
    pts = out / "points"
    rec = json.loads((pts / "p0000001.json").read_text())
    assert len(rec["final_sha256"]) == 64
    v = np.load(pts / "p0000001.npy")
    np.save(pts / "p0000001.npy", v + 1.0)  # same shape and dtype, other values
    _resign(pts / "p0000002.json", drop=("final_sha256",))
    with pytest.warns(UserWarning, match="checksum"):
        again = _three(out, save_final=True)
    assert (again.stats["rejected"], again.stats["computed"]) == (2, 2)
    np.testing.assert_allclose(again.dataset["v_final"].values, first.dataset["v_final"].values,
                               rtol=1e-6, atol=1e-12)


# ------------------------------------------------------------------ every point checked in the plan
@pytest.mark.parametrize("grid, pert, settings, steady, name", [
    ({"noise": [0.0, 1e-4]}, {"dt": 0.03}, {}, {}, "dt"),
    ({"noise": [0.0, 1e-4]}, {}, {}, {"chunk": 5.005}, "dt"),
    ({"noise": [0.0, 1e-4]}, {"dt": 0.1}, {"save_every": 0.25}, {}, "save_every"),
    ({"delay": [0.0, 0.5]}, {"noise": 1e-4}, {}, {}, "delay"),
    ({"omega_spread": [0.0, 1e300]}, {}, {}, {}, "omega_spread"),
    ({"b1": [0.1, 0.2]}, {}, {"omega": 1e11}, {}, "omega"),
])
def test_every_point_is_checked_before_the_store_is_made(grid, pert, settings, steady, name,
                                                          tmp_path):
    """A point that would fail inside its run (the noise's step not dividing a segment,
    unresolvable phases, ...) is refused by the plan: nothing is written."""
    from twistkit.models.perturbations import Perturbations

    omega = settings.pop("omega", None)
    base = Params(n=24, q=1, kappa=0.3, b3=0.5, omega=omega)
    # a template whose fields the grid sets point by point (as the CLI builds it)
    model = ModelSpec(perturbations=Perturbations(**pert, swept=tuple(grid))) if pert else None
    with pytest.raises(ParameterError) as err:
        plan_sweep(base, RunSettings(t_end=20, **settings), grid, model,
                   SteadyOptions(**steady))
    assert err.value.name == name
    out = tmp_path / "s"
    with pytest.raises(ParameterError):
        run_sweep(base, RunSettings(t_end=20, **settings), grid, out, model=model,
                  steady=SteadyOptions(**steady),
                  execution=Execution(processes=False, workers=1, progress=False))
    assert not out.exists()
