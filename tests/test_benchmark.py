"""The benchmark suite's pieces (timings themselves are not asserted)."""

from __future__ import annotations

import numpy as np
import pytest

from twistkit import Params

pytest.importorskip("numba")

from twistkit.bench.baselines import numpy_scipy_rhs, ring_adjacency  # noqa: E402
from twistkit.bench.items import bench_rhs  # noqa: E402
from twistkit.bench.report import plot_rhs  # noqa: E402
from twistkit.bench.scale import scale_run  # noqa: E402
from twistkit.cli import main  # noqa: E402
from twistkit.models.network import KuramotoProblem  # noqa: E402


def test_baseline_rhs_is_the_same_vector_field():
    p = Params(n=150, q=2, kappa=0.4, sigma=0.3, b1=0.55, b3=0.5)
    prob = KuramotoProblem(p, backend="numpy")
    rhs, theta = numpy_scipy_rhs(p.n, p.q, p.kappa, p.sigma, p.omega, p.b1, p.b3, prob.Omega_D)
    v = prob.initial_deviation(4)
    t = 2.5
    du = rhs(t, prob.to_phase(t, v))
    assert np.max(np.abs(du - prob.Omega_D - prob.rhs(t, v))) <= 1e-12
    a = ring_adjacency(10, 0.2)
    assert a.sum(axis=0).tolist() == [5.0] * 10 and np.array_equal(a, a.T)


def test_bench_rhs_rows_and_plot(tmp_path):
    rows = bench_rhs((1000,), min_time=0.0)
    assert {(r["graph"], r["backend"]) for r in rows} == {
        ("ring", "numpy"), ("ring", "numba"), ("complete", "numpy"), ("complete", "numba")}
    assert all(r["ns_per_osc"] > 0 for r in rows)
    plot_rhs(rows, tmp_path / "p.png")
    assert (tmp_path / "p.png").read_bytes()[:4] == b"\x89PNG"


def test_scale_run_small():
    res = scale_run(5000, 5.0)
    assert res["status"] == "success" and res["nsteps"] > 0
    assert res["max_deviation_final"] < res["max_deviation_initial"]


def test_cli_bad_input():
    assert main(["benchmark", "--markdown", "x.txt"]) == 2
    assert main(["benchmark", "--scale-n", "10.5"]) == 2
    assert main(["benchmark", "--scale-t", "-1"]) == 2


def test_scale_runs_that_cannot_finish_are_refused_before_anything_runs(monkeypatch, capsys):
    import twistkit.bench.benchmark as bm
    from twistkit.errors import ParameterError

    bm.check_scale_run(10_000_000, 100.0)  # the benchmark's own run fits
    # memory: 1e10 oscillators need about a TiB; time: 1e7 x 1e5 at least an hour
    assert main(["benchmark", "--quick", "--scale-n", "1e10"]) == 2
    assert "--scale-n" in capsys.readouterr().err
    assert main(["benchmark", "--scale-n", "1e7", "--scale-t", "1e5"]) == 2
    err = capsys.readouterr().err
    assert "--scale-t" in err and "would take at least" in err and len(err.splitlines()) == 1

    def boom(*a, **k):
        raise AssertionError("the benchmark started before refusing")

    monkeypatch.setattr(bm, "bench_rhs", boom)
    with pytest.raises(ParameterError, match="scale_t"):
        bm.run_benchmarks(scale_n=10_000_000, scale_t=1e6)


def test_bench_rhs_single_core_records_threads():
    import numba

    before = numba.get_num_threads()
    rows = bench_rhs((1000,), graphs=("ring",), backends=("numba",), min_time=0.0, threads=1)
    assert [r["threads"] for r in rows] == [1]
    assert numba.get_num_threads() == before  # restored


def _fake_result(**over):
    res = {
        "hard_case": {"ratio_warm": 12.0, "ratio_cli": 4.0, "first_call_overhead_s": 0.05,
                      "ns_per_osc_eval": 7.0, "nfev_ratio_vs_baseline": 1.01},
        "rhs_ns_per_osc": {"1000": 9.0, "100000": 2.5, "1000000": 3.5},
        "rhs_ns_per_osc_single_core": {"100000": 4.0, "1000000": 4.5},
        "sweep": {"long": {"ratio": 1.9}, "short": {"ratio": 0.9}},
        "cold_start": {"cold_minus_warm_s": 1.5, "help_s": 0.1},
        "reproduce": {"default_warm_s": 14.0},
        "memory": {"n": 200_000, "t_end": 10.0, "wall_s": 3.0, "bytes_per_osc": 150.0},
    }
    res.update(over)
    return res


def test_goals_read_the_figures_and_their_sense():
    from twistkit.bench.benchmark import GOALS, goals

    g = {row["goal"]: row for row in goals(_fake_result())}
    assert set(g) == {key for key, *_ in GOALS}
    assert g["hard_warm"]["met"] is True and g["hard_cli"]["met"] is False
    assert g["first_call"]["met"] is True and g["hard_ns"]["met"] is True
    # the worst n >= 1e5 counts; n = 1000 does not
    assert g["rhs_threads"]["measured"] == 3.5 and g["rhs_threads"]["met"] is False
    assert g["rhs_single"]["measured"] == 4.5 and g["rhs_single"]["met"] is True
    assert g["sweep_long"]["met"] is True and g["sweep_short"]["met"] is False
    assert g["reproduce_warm"]["met"] is True and g["reproduce_fresh"]["met"] is None
    # a memory run at another size is not the scale goal
    assert g["scale_memory"]["measured"] is None and g["scale_memory"]["met"] is None
    big = goals(_fake_result(memory={"n": 10_000_000, "t_end": 100.0, "wall_s": 55.0,
                                     "bytes_per_osc": 101.0}))
    gb = {row["goal"]: row for row in big}
    assert gb["scale_time"]["met"] is True and gb["scale_memory"]["met"] is False


def _report_result(**over):
    """A fake result with what :func:`write_report` reads besides the goals."""
    from twistkit.bench.benchmark import goals

    res = _fake_result(machine={"cpu": "x", "cores": 2, "loadavg": [0.1, 0.1, 0.1],
                                "python": "3", "numpy": "1", "scipy": "1", "numba": "1"},
                       paper_run={"paper_run_s": 0.04, "paper_run_nfev": 2639,
                                  "scipy_dop853_numba_rhs_s": 0.1,
                                  "scipy_dop853_numpy_rhs_s": 0.2, "baseline_run_s": 0.3,
                                  "baseline_nfev": 2600, "ratio_vs_baseline": 7.5,
                                  "max_abs_diff_vs_baseline": 1e-9, "max_deviation": 1e-6},
                       kuramoto={"available": False, "message": "no"}, **over)
    res["goals"] = goals(res)
    return res


def test_report_and_figure_with_goals(tmp_path):
    from twistkit.bench.report import write_report

    rows = bench_rhs((1000,), min_time=0.0)
    res = _report_result(rhs=rows, rhs_single_core=[dict(r, threads=1) for r in rows
                                                   if r["backend"] == "numba"])
    text = write_report(res, tmp_path / "r.md", tmp_path / "r.png")
    assert "### Goals" in text and "| met |" in text and "**not met**" in text
    assert (tmp_path / "r.md").read_text() == text
    assert (tmp_path / "r.png").read_bytes()[:4] == b"\x89PNG"


def test_hard_case_short_run_agrees_with_the_baseline():
    from twistkit.bench.items import bench_hard_case

    h = bench_hard_case(t_end=5.0, repeats=1)
    # the same problem at rtol 1e-9: the two integrations agree far below the state's size
    assert h["max_abs_diff_vs_baseline"] < 1e-6
    assert h["cli_wall_s"] > 0 and h["baseline_nfev"] > 0
    # the ratio is of the two (rounded) times measured in this run
    assert h["ratio_warm"] == pytest.approx(h["baseline_s"] / h["warm_s"], rel=0.05)


def test_bandwidth_kernels_do_the_accesses_they_time():
    from twistkit.bench import bandwidth as bw

    rows = [np.arange(1000.0) * (k + 1) for k in range(4)]
    assert bw._read4(*rows) == pytest.approx(sum(float(r.sum()) for r in rows), rel=1e-14)
    assert bw._read4_par(*rows, 2) == pytest.approx(bw._read4(*rows), rel=1e-14)
    a = np.zeros(1001)
    bw._write_par(a, 3.0, 2)
    assert np.all(a == 3.0)
    bw._update_par(a, 2)
    bw._update(a)
    assert np.all(a == 5.0)
    res = bw.bandwidth(50_000, threads=2, repeats=1)
    assert res["n"] == 50_000 and res["threads"] >= 1
    assert all(res[k] > 0 for k in ("read", "write", "update"))


def test_ring_floor_is_the_traffic_over_the_bandwidths():
    from twistkit.bench.bandwidth import RING_TRAFFIC, ring_floor_ns

    # 56 B at 14 GB/s + 24 B at 6 GB/s + 8 B at 4 GB/s = 4 + 4 + 2 ns
    assert ring_floor_ns({"read": 14.0, "write": 6.0, "update": 4.0}) == pytest.approx(10.0)
    # twice the bandwidth, half the floor; the traffic counts every row the rhs touches:
    # y and out, cw, sw in pass 1, and cw, sw at three places and out in pass 2
    assert ring_floor_ns({"read": 28.0, "write": 12.0, "update": 8.0}) == pytest.approx(5.0)
    assert sum(RING_TRAFFIC.values()) == 8 * (1 + 3 + 6 + 1)


def test_report_shows_the_bandwidth_and_the_floor(tmp_path):
    from twistkit.bench.items import bench_bandwidth
    from twistkit.bench.report import write_report

    bw = bench_bandwidth(20_000, repeats=1)
    assert bw["floor_ns_per_osc"]["one_core"] > 0 and bw["floor_ns_per_osc"]["n"] == 20_000
    res = _report_result(rhs=bench_rhs((1000,), min_time=0.0), rhs_single_core=[],
                         bandwidth=bw, rhs_floor_ns_per_osc=bw["floor_ns_per_osc"])
    text = write_report(res)
    assert "### (i) Memory bandwidth (rows of n = 2e+04)" in text
    assert f"{bw['floor_ns_per_osc']['one_core']:.2f} ns per oscillator on one core" in text


def test_goals_say_how_many_runs_and_which_statistic():
    """A goal measured from runs taken in turn carries their number and ``median``; one
    from fewer runs than ROUNDS says ``best``; an unmeasured goal carries neither."""
    from twistkit.bench.benchmark import goals
    from twistkit.bench.timing import ROUNDS

    res = _fake_result(
        hard_case={"ratio_warm": 12.0, "ratio_cli": 6.0, "first_call_overhead_s": 0.05,
                   "ns_per_osc_eval": 7.0, "runs": {"warm_s": [0.1] * ROUNDS}},
        cli_cost={"beyond_imports_s": 0.1, "repeats": 5},
        rhs_floor={"rounds": ROUNDS,
                   "one_core": {"faster": "stored", "ratio_stored": 1.2,
                                "ratio_recompute": 2.0},
                   "threads": {"faster": "recompute", "ratio_stored": 1.5,
                               "ratio_recompute": 1.3}},
        sweep={"long": {"ratio": 1.9, "repeats": 1}, "short": {"ratio": 1.1, "repeats": 5}})
    g = {row["goal"]: row for row in goals(res)}
    assert g["hard_warm"]["runs"] == ROUNDS and g["hard_warm"]["statistic"] == "median"
    assert g["cli_call"]["runs"] == 5 and g["cli_call"]["met"] is True
    # the floor goals take the faster design's ratio to its own floor
    assert g["rhs_floor_single"]["measured"] == 1.2 and g["rhs_floor_single"]["met"] is True
    assert g["rhs_floor_threads"]["measured"] == 1.3 and g["rhs_floor_threads"]["met"] is False
    assert g["sweep_long"]["statistic"] == "best" and g["sweep_short"]["statistic"] == "median"
    assert g["reproduce_fresh"]["runs"] is None and g["reproduce_fresh"]["statistic"] is None
    assert g["rhs_single"]["statistic"] == "best"  # rows without runs: a single timing


def test_in_turn_alternates_and_median_rounds():
    from twistkit.bench.timing import in_turn, median

    seen = []
    out = in_turn({"x": lambda: seen.append("x") or len(seen),
                   "y": lambda: seen.append("y") or -len(seen)}, rounds=4)
    assert seen == ["x", "y", "y", "x", "x", "y", "y", "x"]
    assert out == {"x": [1, 4, 5, 8], "y": [-2, -3, -6, -7]}
    assert median([1.0, 100.0, 2.0]) == 2.0 and median([1.23456789], 3) == 1.23


def test_report_names_sections_measured_in_a_later_run():
    from twistkit.bench.report import write_report

    res = _report_result(rhs=[], rhs_single_core=[],
                         sections_measured={"(k) peers, noisy case": {
                             "date": "2030-01-02", "loadavg": [1.0, 2.0, 3.0],
                             "loadavg_end": [1.5, 2.0, 3.0]}})
    text = write_report(res)
    assert "(k) peers, noisy case on 2030-01-02 (load average [1.0, 2.0, 3.0]" in text
    assert text.index("Sections measured in a later run") < text.index("### Goals")
