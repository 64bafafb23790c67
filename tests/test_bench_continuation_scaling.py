"""The continuation-scaling benchmark item: its rows, fits and CLI entry."""

from __future__ import annotations

from twistkit.bench.continuation_scaling import bench_continuation_scaling, fig5a4_case


def test_rows_and_exponents():
    out = bench_continuation_scaling((500, 1000), steps=2, branch_n=None, panel=False)
    rows = out["rows"]
    assert [r["n"] for r in rows] == [500, 1000]
    for r in rows:
        assert r["steps"] == 2 and r["newton_iterations"] >= 1
        assert r["newton_cpu_s_per_iteration"] > 0 and r["gmres_iterations_per_solve"] > 0
        assert r["eig_products_per_step"] > 0
    assert isinstance(out["exponent_step"], float) and isinstance(out["exponent_newton"], float)
    assert "branch" not in out and "panel" not in out


def test_fig5a4_gains_span_the_bifurcation():
    params, b1q, gains = fig5a4_case()
    assert params["q"] == 2 and len(gains) == 21
    assert gains[0] < b1q < gains[-1]


def test_cli_refuses_an_unknown_item(capsys):
    from twistkit.cli import main

    rc = main(["benchmark", "--only", "everything"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.count("\n") == 0 and "--only" in err


def test_branch_run_reports_its_own_peak_memory_not_its_parents():
    """The branch runs in a child process: its peak RSS is the child's, even when the
    parent holds far more at the fork (``ru_maxrss`` would report the parent's)."""
    import numpy as np

    from twistkit.bench.continuation_scaling import _branch_run

    held = np.ones(600 * 2**20 // 8)  # 600 MB touched in the parent
    out = _branch_run(200, "dense", timeout=300)
    assert "error" not in out, out
    assert 0 < out["peak_rss_mb"] < 400 < held.nbytes / 2**20
    assert out["user_points"] > 0
