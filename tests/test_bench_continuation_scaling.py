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


def test_report_renders_every_part_of_a_result():
    """The documentation's table and paragraphs come from a result: each row, the fitted
    exponents, the whole branch run and the panel comparison carry its numbers."""
    from twistkit.bench.continuation_scaling import scaling_report

    out = bench_continuation_scaling((500, 1000), steps=1, branch_n=None, panel=False)
    out["branch"] = {"n": 100000, "linear_algebra": "matrix-free", "wall_s": 41.25,
                     "cpu_s": 37.5, "process_wall_s": 43.0, "peak_rss_mb": 242.4,
                     "user_points": 15, "stable": [True] * 9 + [False] * 6,
                     "events": [["pitchfork", 0.528], ["branch-point", 0.3907]],
                     "load_before": 1.5}
    out["panel"] = {"continuation": {"user_points": 21, "linear_algebra": "dense",
                                     "wall_s": 1.5, "process_wall_s": 2.9},
                    "bifurcation": {"wall_s": 14.4}, "speedup": 9.6, "speedup_process": 5.0}
    text = scaling_report(out)
    rows = [line for line in text.splitlines() if line.startswith("| ")]
    assert len(rows) == 3 and rows[1].startswith("| 500 |") and rows[2].startswith(
        "| $10^{3}$ |")
    assert f"{out['exponent_step']:.2f} per step" in text
    assert "41.2 s of wall time" in text and "242 MB" in text and "9 of them stable" in text
    assert "branch-point at 0.3907" in text
    assert "9.6 and 5.0 times faster" in text
    failed = scaling_report({"rows": [], "branch": {"n": 100000, "error": "MemoryError"}})
    assert "failed: MemoryError" in failed


def test_the_explanation_page_carries_the_marker_its_tables_replace():
    """The matrix-free page has the marker the documentation build replaces by the report
    of docs/data/continuation-scaling.json, and that file renders."""
    import json
    from pathlib import Path

    from twistkit.bench.continuation_scaling import scaling_report

    docs = Path(__file__).resolve().parents[1] / "docs"
    page = (docs / "explanation" / "matrix-free-continuation.md").read_text()
    assert page.count("<!-- generated: continuation-scaling -->") == 1
    res = json.loads((docs / "data" / "continuation-scaling.json").read_text())
    text = scaling_report(res)
    assert text.count("\n| ") == len(res["rows"])  # the rows below the header
