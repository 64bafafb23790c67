"""Automatic batching of sweeps and the thread limit of Dask workers."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
import xarray as xr

from twistkit import Params, RunSettings, run_sweep
from twistkit.cli import main
from twistkit.errors import ParameterError
from twistkit.experiments import cluster
from twistkit.experiments.cluster import Execution, dask_client, limit_threads, thread_report
from twistkit.experiments.steady import SteadyOptions
from twistkit.experiments.sweep import run as sweep_run
from twistkit.experiments.sweep.run import AUTO_TASK_S, STARTUP_S, auto_execution

BASE = Params(n=64, q=1, kappa=0.4, b1=0.1, b3=1.0)
SET = RunSettings(t_end=40, save_every=1)
GRID = {"b1": [0.05, 0.08, 0.1, 0.15, 0.2, 0.3, 0.4]}


class FakeClock:
    """``time.perf_counter`` for :func:`auto_execution`: each computed point advances it by
    that point's cost, so the choice is a deterministic function of the costs."""

    def __init__(self, costs):
        self.now, self.costs, self.done = 0.0, costs, []

    def __call__(self):
        return self.now

    def run(self, i):
        self.done.append(i)
        self.now += self.costs(i)


@pytest.mark.parametrize("point_s, points, workers", [
    (0.01, 100, 2),     # 1 s of work: cheaper here than starting workers
    (0.01, 2000, 2),    # 20 s of 0.01 s points: batches of AUTO_TASK_S / 0.01
    (0.05, 400, 2),
    (0.2, 400, 2),
    (0.01, 700, 4),     # a quarter of each worker's share caps the batch
    (0.5, 100, 2),      # longer than AUTO_TASK_S: one point per task
])
def test_auto_batch_is_derived_from_the_timed_point(monkeypatch, point_s, points, workers):
    clock = FakeClock(lambda i: point_s)
    monkeypatch.setattr(sweep_run.time, "perf_counter", clock)
    choice, rest = auto_execution(range(points), clock.run, lambda i: 0.001,
                                  Execution(workers=workers))
    assert sorted(clock.done + rest) == list(range(points))  # every point exactly once
    assert choice.point_s == pytest.approx(point_s)
    left = points - choice.timed
    if point_s * left < 2 * STARTUP_S:
        # the rest runs in this process too, by the caller (run_sweep, on threads)
        assert choice.in_process and len(clock.done) == choice.timed and len(rest) == left
    else:
        assert not choice.in_process and len(rest) == left and choice.timed >= 1
        share = math.ceil(left / (4 * workers))
        assert choice.batch == max(1, min(int(AUTO_TASK_S / choice.point_s), share))
        # each task holds about AUTO_TASK_S of work, or less where the share is smaller
        assert choice.batch * point_s <= AUTO_TASK_S + 1e-12 or choice.batch == 1


def test_auto_times_a_second_point_after_a_slow_first_call(monkeypatch):
    # the first call of a process loads the compiled kernels: 0.5 s, then 0.01 s each
    clock = FakeClock(lambda i: 0.5 if i == 0 else 0.01)
    monkeypatch.setattr(sweep_run.time, "perf_counter", clock)
    choice, rest = auto_execution(range(3000), clock.run, lambda i: 0.01, Execution(workers=2))
    assert choice.timed == 2 and choice.point_s == pytest.approx(0.01)
    assert choice.batch == int(AUTO_TASK_S / choice.point_s) and len(rest) == 2998


def test_auto_does_not_time_long_points_or_points_on_a_scheduler(monkeypatch):
    clock = FakeClock(lambda i: 1.0)
    monkeypatch.setattr(sweep_run.time, "perf_counter", clock)
    choice, rest = auto_execution(range(8), clock.run, lambda i: 3.0, Execution(workers=2))
    assert (choice.batch, choice.timed, choice.in_process, len(rest)) == (1, 0, False, 8)
    choice, rest = auto_execution(range(400), clock.run, lambda i: 0.01,
                                  Execution(scheduler="tcp://127.0.0.1:1"))
    assert choice.timed == 0 and not clock.done and len(rest) == 400
    assert choice.batch == max(1, min(int(AUTO_TASK_S / 0.01),
                                      math.ceil(400 / (4 * cluster.default_workers()))))


def _sweep(tmp_path, name, **execution):
    return run_sweep(BASE, SET, GRID, tmp_path / name, steady=SteadyOptions(t_max=200),
                     execution=Execution(progress=False, **execution))


def test_auto_results_equal_batch_one_in_process_and_on_dask(tmp_path, monkeypatch):
    ref = _sweep(tmp_path, "one", batch=1, processes=False, workers=2)
    here = _sweep(tmp_path, "auto-here", processes=False, workers=2)
    assert here.stats["in_process"] == len(GRID["b1"])  # a tiny sweep: no cluster
    assert here.stats["in_process_threads"] == 2  # the two workers' share, as threads here
    # force the cluster (starting it "costs nothing") and batches of several points
    monkeypatch.setattr(sweep_run, "STARTUP_S", 0.0)
    monkeypatch.setattr(sweep_run, "AUTO_TASK_S", 1e3)
    dask = _sweep(tmp_path, "auto-dask", processes=False, workers=2)
    assert dask.stats["in_process"] >= 1 and dask.stats["batch"] == math.ceil(
        (len(GRID["b1"]) - dask.stats["in_process"]) / 8)
    assert ref.stats["batch"] == 1 and ref.stats["in_process"] == 0
    for res in (here, dask):
        assert res.stats["computed"] == len(GRID["b1"]) and res.stats["failed"] == 0
        a, b = res.dataset.drop_vars("wall_s"), ref.dataset.drop_vars("wall_s")
        xr.testing.assert_equal(a, b)  # every value (bitwise), coordinate and dtype
        for name in a.variables:
            assert a[name].dtype == b[name].dtype and a[name].attrs == b[name].attrs
        assert a.attrs["config_hash"] == b.attrs["config_hash"]


def test_worker_processes_run_one_numba_and_blas_thread(tmp_path):
    before = {name: os.environ.get(name) for name in cluster.THREAD_ENV}
    with dask_client(Execution(workers=1)) as client:
        task = client.submit(thread_report, pure=False).result()
        worker = next(iter(client.run(thread_report).values()))
    for report in (task, worker):
        assert report["env"] == {name: "1" for name in cluster.THREAD_ENV}
        assert all(n == 1 for n in report["pools"])
    assert task["numba"] == 1
    # this process keeps its own settings
    assert {name: os.environ.get(name) for name in cluster.THREAD_ENV} == before


def _malloc_env() -> dict:
    return {name: os.environ.get(name) for name in cluster.MALLOC_ENV}


def test_worker_processes_keep_freed_memory_unless_the_user_says_otherwise(monkeypatch):
    before = _malloc_env()
    monkeypatch.delenv("MALLOC_MMAP_THRESHOLD_", raising=False)
    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    with dask_client(Execution(workers=1)) as client:
        seen = next(iter(client.run(_malloc_env).values()))
        assert _malloc_env() == {name: None for name in cluster.MALLOC_ENV}  # not here
    assert seen == cluster.MALLOC_ENV
    assert int(seen["MALLOC_MMAP_THRESHOLD_"]) <= 32 * 2**20  # glibc's maximum
    # a value of the user's own is what the workers get
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "12345678")
    with dask_client(Execution(workers=1)) as client:
        seen = next(iter(client.run(_malloc_env).values()))
    assert seen["MALLOC_TRIM_THRESHOLD_"] == "12345678"
    assert seen["MALLOC_MMAP_THRESHOLD_"] == cluster.MALLOC_ENV["MALLOC_MMAP_THRESHOLD_"]
    monkeypatch.undo()
    assert _malloc_env() == before


def test_limit_threads_restores_the_callers_numba_threads():
    import numba

    before = numba.get_num_threads()
    with limit_threads(1):
        assert numba.get_num_threads() == 1
        assert thread_report()["numba"] == 1
    assert numba.get_num_threads() == before
    with limit_threads(10_000):  # capped at the process's pool
        assert numba.get_num_threads() == numba.config.NUMBA_NUM_THREADS


@pytest.mark.parametrize("value", [0, -1, "x", "Auto", 1.5, True])
def test_batch_must_be_a_positive_integer_or_auto(value):
    with pytest.raises(ParameterError) as err:
        Execution(batch=value)
    assert err.value.name == "batch" and "'auto'" in str(err.value)
    assert Execution().batch == "auto" and Execution(batch=3).batch == 3
    assert Execution(batch=np.int64(2)).batch == 2


@pytest.mark.parametrize("field", ["workers", "threads"])
def test_workers_and_threads_are_bounded(field):
    from twistkit.guards import MAX_WORKERS

    # a process (or thread) per point of a large grid would be a runaway
    with pytest.raises(ParameterError, match=rf"1 <= {field} <= {MAX_WORKERS}"):
        Execution(**{field: MAX_WORKERS + 1})
    with pytest.raises(ParameterError, match=field):
        Execution(**{field: 0})
    assert getattr(Execution(**{field: MAX_WORKERS}), field) == MAX_WORKERS


def test_cli_batch_auto_default_and_bad_value(tmp_path, capsys):
    common = ["sweep", "--n", "64", "--q", "1", "--kappa", "0.4", "--b3", "1", "--t-end", "20",
              "--grid", "b1=0.1,0.2", "--json"]
    assert main([*common, "--out", str(tmp_path / "a")]) == 0
    out = capsys.readouterr().out
    assert '"batch": 1' in out and '"in_process": 2' in out
    assert main([*common, "--batch", "0", "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert "batch" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "b").exists()


def test_bench_sweep_reports_long_and_short_cases(monkeypatch):
    from twistkit.bench import sweep as bench

    tiny = {"n": 50, "t_end": 10.0, "sigma": 0.0, "b1": (0.1, 0.3), "points": (3, 2)}
    monkeypatch.setattr(bench, "CASES", {"long": tiny, "short": tiny})
    out = bench.bench_sweep(points=2, n=50, t_end=10.0, quick=True)
    assert {"points", "n", "t_end", "runs", "ratio", "identical"} <= set(out)
    assert [r["workers"] for r in out["runs"]] == [1, 2] and out["identical"]
    for name in ("long", "short"):
        case = out[name]
        assert {"points", "point_s", "t1_s", "t2_s", "ratio"} <= set(case)
        assert case["points"] == 2 and case["identical"] and case["point_s"] > 0
        # t1_s, t2_s are rounded to 1 ms, the ratio is computed before rounding
        tol = 1.1e-3 / min(case["t1_s"], case["t2_s"]) + 1e-3
        assert case["ratio"] == pytest.approx(case["t1_s"] / case["t2_s"], rel=tol)
        assert case["in_process"] == [2, 2]  # a tiny sweep never starts workers
