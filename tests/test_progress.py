"""The progress bar (tqdm on stderr) and the progress the long API functions report."""

from __future__ import annotations

import io

import pytest

import twistkit as tk
from twistkit.errors import ParameterError
from twistkit.experiments.cluster import Execution
from twistkit.progress import Progress, check_progress, count_text, report, time_reporter


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


class _Recorder:
    """A Progress-like object that keeps every update."""

    def __init__(self) -> None:
        self.calls: list[tuple[float, float | None, str]] = []

    def update(self, done, total=None, extra=""):
        self.calls.append((done, total, extra))


def _calls() -> tuple[list[tuple[float, float]], object]:
    seen: list[tuple[float, float]] = []
    return seen, lambda done, total: seen.append((done, total))


# ------------------------------------------------------------------ the bar
def test_bar_is_silent_off_a_terminal_and_draws_counts_and_eta_on_one():
    quiet = io.StringIO()
    with Progress(10, desc="demo", stream=quiet, unit="points") as bar:
        bar(4)
        bar.update(20, extra="x")
    assert quiet.getvalue() == "" and bar.done == 10  # clipped to the total
    tty = _Tty()
    with Progress(4, desc="sweep", stream=tty, unit="points") as bar:
        bar.update(2, extra="1 failed", force=True)
    text = tty.getvalue()
    assert "sweep [" in text and "50%" in text and "2/4 points" in text
    assert "eta" in text and "1 failed" in text
    last = text.split("\r")[-1]
    assert "2/4 points" in last and last.endswith("\n")  # ends where the work ended


def test_disabled_or_delayed_bar_writes_nothing_on_a_terminal():
    off = Progress(4, stream=_Tty(), enabled=False)
    off.update(3)
    off.close()
    assert off.stream.getvalue() == ""
    late = Progress(4, stream=_Tty(), delay=60.0)  # a job shorter than the delay
    late.update(2)
    late.update(4)
    late.close()
    assert late.stream.getvalue() == ""


def test_total_given_by_the_first_update_and_time_counts():
    tty = _Tty()
    with Progress(desc="simulate km", stream=tty, unit="t") as bar:
        bar(250.0, 1000.0)
        bar.update(1000.0, force=True)
    assert bar.total == 1000.0 and "t = 1000/1000" in tty.getvalue()
    assert count_text(3, 10, "members") == "3/10 members" and count_text(0.5, 2) == "0.5/2"


def test_report_reaches_callables_and_progress_like_objects():
    seen, cb = _calls()
    rec = _Recorder()
    report(cb, 1, 3, "text")
    report(rec, 2, 3, "text")
    report(None, 3, 3)
    report(False, 3, 3)
    assert seen == [(1, 3)] and rec.calls == [(2, 3, "text")]
    tick = time_reporter(cb, 50.0)
    assert tick is not None
    tick(10.0)
    assert seen[-1] == (10.0, 50.0) and time_reporter(None, 1.0) is None


@pytest.mark.parametrize("bad", [True, "bar", 3, {"done": 1}])
def test_bad_progress_arguments_are_refused(bad):
    with pytest.raises(ParameterError) as err:
        check_progress(bad)
    assert err.value.name == "progress"
    with pytest.raises(ParameterError):
        Execution(progress=bad)
    assert check_progress(False) is None and Execution(progress=False).progress is None


# ------------------------------------------------------------------ the API reports
def _assert_counts(seen, total):
    """From 0 (or later) up to ``total``, never backwards, always of the same total."""
    assert seen and seen[-1] == (total, total)
    assert all(t == total for _, t in seen)
    dones = [d for d, _ in seen]
    assert dones == sorted(dones) and dones[0] <= 1


def test_simulate_reports_time_reached_of_t_end():
    seen, cb = _calls()
    tk.simulate(tk.Params(n=50, kappa=0.3, b1=0.5), tk.RunSettings(t_end=30), progress=cb)
    assert seen and all(t == 30.0 for _, t in seen)
    assert 0 < seen[-1][0] <= 30.0


def test_ensemble_counts_members_as_they_finish():
    seen, cb = _calls()
    base = tk.Params(n=40, kappa=0.3, b3=0.5)
    tk.simulate_ensemble([base.replace(b1=b) for b in (0.3, 0.4, 0.5)],
                         tk.RunSettings(t_end=10), workers=2, progress=cb)
    _assert_counts(seen, 3)
    assert [d for d, _ in seen] == [0, 1, 2, 3]


def test_basin_counts_samples_with_threads():
    from twistkit.experiments.basin import BasinOptions, run_basin

    seen, cb = _calls()
    run_basin(tk.Params(n=20, q=1, kappa=0.1, b1=0.5, b3=0.5),
              BasinOptions(samples=5, init="paper"), workers=2, progress=cb)
    _assert_counts(seen, 5)
    assert len(seen) == 6


def test_sweep_reports_points_and_failures_to_a_progress_like_object(tmp_path):
    rec = _Recorder()
    tk.run_sweep(tk.Params(n=32, q=1, kappa=0.3, b3=0.5), tk.RunSettings(t_end=10),
                 {"b1": [0.3, 0.5, 0.7]}, tmp_path / "s",
                 execution=Execution(processes=False, workers=1, progress=rec))
    assert rec.calls[0][:2] == (0, 3) and rec.calls[-1][:2] == (3, 3)
    assert [c[0] for c in rec.calls] == [0, 1, 2, 3]


def test_dask_tasks_are_counted_as_they_finish(tmp_path):
    from twistkit.experiments.basin import BasinOptions, run_basin_grid

    seen, cb = _calls()
    tk.run_sweep(tk.Params(n=32, q=1, kappa=0.3, b3=0.5), tk.RunSettings(t_end=10),
                 {"b1": [0.3, 0.5, 0.7]}, tmp_path / "s",
                 execution=Execution(processes=False, workers=2, batch=1, progress=cb))
    assert seen == [(0, 3), (1, 3), (2, 3), (3, 3)]
    seen.clear()
    run_basin_grid(tk.Params(n=20, q=1, kappa=0.1, b1=0.5, b3=0.5),
                   BasinOptions(samples=2, init="paper"), {"spread": [0.5, 1.0]},
                   out=tmp_path / "g", execution=Execution(processes=False, workers=2,
                                                           progress=cb))
    assert seen == [(0, 2), (1, 2), (2, 2)]


def test_continuation_reports_points_up_to_its_total():
    from twistkit.continuation import ContinuationOptions, PseudoArclength, continuation

    rec = _Recorder()
    prob = tk.ContinuumProblem(tk.Params(q=2, kappa=0.4, b1=0.6, b3=0.5), modes=32)
    res = continuation(prob, PseudoArclength(), ContinuationOptions(start=0.6, stop=0.45),
                       progress=rec)
    total = rec.calls[0][1]
    assert total == ContinuationOptions().step.max_steps  # one bifurcating branch
    assert rec.calls[-1][:2] == (total, total)
    points = [c for c in rec.calls if c[2].startswith("branch 1, b1 = ")]
    # one per traced point (the branch's first points come from the switch)
    assert 0 < len(points) <= len(res.branches[1])
    assert [c[0] for c in points] == list(range(1, len(points) + 1))


def test_convergence_counts_network_and_continuum_runs():
    from twistkit.experiments.convergence_options import StudyNetworks, StudyRuns

    seen, cb = _calls()
    opts = tk.ConvergenceOptions(StudyNetworks(ns=[32, 64]), StudyRuns(t_end=2))
    tk.convergence_study(tk.Params(q=1, kappa=0.4, b1=0.3, b3=0.5), "ring", opts,
                         progress=cb)
    assert seen[-1][0] == seen[-1][1] >= 4  # two networks, two CL runs at least
    assert [d for d, _ in seen] == list(range(seen[-1][1] + 1))


def test_warm_up_reports_its_steps():
    from twistkit.solve.kernels import warm_up

    rec = _Recorder()
    warm_up(parallel=False, native=False, progress=rec)
    assert rec.calls[0][:2] == (0, 1) and rec.calls[-1][:2] == (1, 1)


def test_benchmark_reports_each_item(monkeypatch):
    import twistkit.bench.benchmark as bm

    for name in ("bench_rhs", "bench_rhs_floor", "bench_paper_run", "bench_hard_case",
                 "bench_sweep", "bench_memory", "bench_cli_cost"):
        monkeypatch.setattr(bm, name, lambda *a, **k: _Everything())
    monkeypatch.setattr(bm, "best_scale_run", lambda runs: {"bytes_per_osc": 1.0})
    monkeypatch.setattr(bm, "goals", lambda out: [])
    rec = _Recorder()
    bm.run_benchmarks(True, kuramoto=False, cold_start=False, progress=rec)
    assert [c[:2] for c in rec.calls] == [(k, 8) for k in range(9)]
    assert rec.calls[0][2].startswith("(a) rhs cost") and rec.calls[-1][2] == "goals"


class _Everything(dict):
    """A stand-in for a benchmark item's result: every key is there."""

    def __getitem__(self, key):
        return 1.0

    def __iter__(self):
        return iter(())
