"""Tests of ``twistkit.reproduce``: experiments table, claim rules and logic, end to end."""

from __future__ import annotations

import csv
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from _reproduce_smoke import run_cli, smoke_report  # noqa: F401  (fixture)
from twistkit.reproduce import claims as cl
from twistkit.reproduce.claims import branches as cl_branches
from twistkit.reproduce.claims import simulation as cl_sim
from twistkit.reproduce.experiments import (
    FIG_5A1P_AS_PRINTED,
    MODES,
    PAPER_LABELS,
    RunSpec,
    experiment_ids,
    experiments,
    trajectory_runs,
)
from twistkit.reproduce.report import markdown_to_html

PAPER = Path("/work/shared/paper/000_c808e8707767a7e8.tex")


def _paper_text() -> str | None:
    return PAPER.read_text() if PAPER.is_file() else None


# ------------------------------------------------------------------ experiments
def test_every_label_of_sections_3_to_6_is_an_experiment():
    ids = experiment_ids()
    assert tuple(ids) == PAPER_LABELS
    tex = _paper_text()
    if tex is None:
        pytest.skip("paper source not available: checked against the built-in label list only")
    start = tex.index("\\section{Linear Stability}")
    end = tex.index("\\section{Concluding Remarks}")
    labels = re.findall(r"\\label\{((?:fig|tbl):[^}]+)\}", tex[start:end])
    assert labels, "no labels found"
    assert set(labels) == set(ids)


def _caption_tuples(tex: str, label: str) -> list[tuple[float, ...]]:
    end = tex.index(f"\\label{{{label}}}")
    cap = tex[tex.rindex("\\caption{", 0, end):end]
    body = cap.split(":", 1)[1]
    return [tuple(float(x) for x in m.split(",")) for m in re.findall(r"\(([\d.,]+)\)", body)]


@pytest.mark.parametrize("label", ["fig:5a1", "fig:5b1", "fig:5b1'", "fig:5a2", "fig:5b2",
                                   "fig:5a3", "fig:5b3", "fig:6a1", "fig:6b1", "fig:6a2",
                                   "fig:6b2", "fig:5a1'"])
def test_panel_parameters_match_the_captions(label):
    tex = _paper_text()
    if tex is None:
        pytest.skip("paper source not available")
    exp = {e.id: e for e in experiments(with_b1_grids=False)}[label]
    tuples = _caption_tuples(tex, label)
    # Captions give (q, b1, b3) or (q, b1) with b3 in the preamble; fig:6a3/6b3 only q.
    panels = FIG_5A1P_AS_PRINTED if label == "fig:5a1'" else exp.panels
    assert len(tuples) == len(panels)
    for t, p in zip(tuples, panels, strict=True):
        assert t[0] == p.q
        assert t[1] == pytest.approx(p.b1)
        if len(t) == 3:
            assert t[2] == pytest.approx(p.b3)
    if label == "fig:5a1'":  # the erratum: the caption is not what we run
        assert [p.b1 for p in exp.panels] != [p.b1 for p in FIG_5A1P_AS_PRINTED]


def test_panels_kappa_sigma_and_columns():
    exp = {e.id: e for e in experiments(with_b1_grids=False)}
    assert all(p.kappa == 0.5 for p in exp["fig:6b1"].panels)
    assert all(p.sigma == pytest.approx(math.pi / 3) for p in exp["fig:5b2"].panels)
    assert [p.column for p in exp["fig:5a1"].panels] == ["left", "right"] * 4
    # the deviation figures are the right columns of the steady-state figures
    right = [(p.q, p.b1) for p in exp["fig:5a2"].panels if p.column == "right"]
    assert [(p.q, p.b1) for p in exp["fig:5a3"].panels] == right
    assert {p.b1 for p in exp["fig:6b3"].panels} == {0.24}


def test_paper_has_32_distinct_trajectory_runs_and_keys_are_parameter_hashes():
    mode = MODES["default"]
    runs = trajectory_runs(experiments(mode, with_b1_grids=False), mode)
    assert len(runs) == 32
    a = runs[0]
    assert RunSpec(**{**a.__dict__}).key() == a.key()
    assert RunSpec(**{**a.__dict__, "b1": a.b1 + 1e-6}).key() != a.key()
    assert RunSpec(**{**a.__dict__, "target": "network"}).key() != a.key()
    assert all(r.n == 1000 and r.t_end == 1000 and r.method in ("DOP853", "dop853-numba")
               for r in runs)


def test_full_mode_has_at_least_20_b1_per_panel():
    pytest.importorskip("twistkit.theory.spectrum")
    for e in experiments("full"):
        if e.kind == "bifurcation":
            for p in e.panels:
                assert len(p.b1_values) >= 20
                from twistkit.theory import spectrum

                b1q = spectrum.b1q(p.q, p.kappa, p.sigma)
                assert min(p.b1_values) < b1q < max(p.b1_values)


# ------------------------------------------------------------------ claim rules
def test_tolerance_rules():
    assert cl.about_at_most(3e-7, 1e-7) and cl.about_at_most(1.1e-8, 1e-7)
    assert not cl.about_at_most(1.03e-10, 1e-11) and not cl.about_at_most(9e-9, 1e-7)
    assert not cl.about_at_most(float("nan"), 1e-7)
    assert cl.at_most(0.05, 0.05) and not cl.at_most(0.0501, 0.05)
    assert not cl.at_most(float("inf"), 1.0)
    assert cl.relative(17.2, 17.14, 0.1) and not cl.relative(20.0, 17.14, 0.1)
    assert not cl.all_true([]) and cl.all_true([True, 1]) and not cl.all_true([True, False])


def _fake_run(q, *, r_final, shape_dev, omega_t, oscillating, n=64, T=100.0, r_mid=None,
              period=None):
    """A run dataset in the runner's layout with prescribed observables."""
    t = np.linspace(0, T, 101)
    k = np.arange(1, n + 1)
    theta = 2 * np.pi * q * k / n
    u = theta + omega_t + r_final * np.sin(theta + 0.3)
    r = np.full_like(t, r_final)
    if r_mid is not None:
        r[: len(t) // 2 + 1] = r_mid
    summary = {"oscillating": oscillating, "r": r_final, "rotation_period": period}
    return xr.Dataset(
        {"u_final": ("node", u), "r": ("time", r), "Omega_t": ("time", np.full_like(t, omega_t)),
         "shape_deviation": ("time", np.full_like(t, shape_dev))},
        coords={"time": t, "node": k},
        attrs={"q": q, "summary": json.dumps(summary)},
    )


def _ctx(run_for):
    exps = {e.id: e for e in experiments(with_b1_grids=False)}
    return cl.ClaimContext(experiments=exps, panel_run=lambda f, lab: run_for(f, lab),
                           bif=lambda f: None, t_end=100.0)


def test_deviation_claim_uses_left_columns_and_decade_rule():
    def good(fig, lab):
        left = "abcdefgh".index(lab) % 2 == 0
        return _fake_run(1, r_final=0.0 if left else 0.2, shape_dev=2e-7 if left else 0.2,
                         omega_t=0.0, oscillating=False)

    c = cl_sim._c_deviation(_ctx(good), "x", ["fig:5a2"], 1e-7, "s", "st")
    assert c.agrees is True and len(c.values) == 4

    def bad(fig, lab):
        return _fake_run(1, r_final=0.0, shape_dev=5e-5, omega_t=0.0, oscillating=False)

    assert cl_sim._c_deviation(_ctx(bad), "x", ["fig:5a2"], 1e-7, "s", "st").agrees is False


def test_oscillation_rotation_and_convergence_claims():
    def runs(fig, lab):
        right = "abcdefgh".index(lab) % 2 == 1
        return _fake_run(2, r_final=0.14 if right else 0.0, shape_dev=0.1, omega_t=0.01,
                         oscillating=right, r_mid=0.14 if right else 0.0)

    ctx = _ctx(runs)
    assert cl_sim._c_oscillation(ctx, "o", "fig:5b1", "right", True, "s").agrees is True
    assert cl_sim._c_oscillation(ctx, "o", "fig:5b1", "left", False, "s").agrees is True
    assert cl_sim._c_oscillation(ctx, "o", "fig:5b1", "left", True, "s").agrees is False
    assert cl_sim._c_no_rotation(ctx).agrees is True  # constant Omega t: no drift
    assert cl_sim._c_converged(ctx, "c", "fig:5b1").agrees is True

    def drifting(fig, lab):
        return _fake_run(2, r_final=0.3, shape_dev=0.1, omega_t=0.0, oscillating=False,
                         r_mid=0.1)

    assert cl_sim._c_converged(_ctx(drifting), "c", "fig:5b1").agrees is False


def test_leading_term_claim_detects_a_non_sinusoidal_state():
    def clean(fig, lab):
        return _fake_run(3, r_final=0.2, shape_dev=0.2, omega_t=0.0, oscillating=False)

    assert cl_sim._c_leading_term(_ctx(clean), "f", "fig:5a2", "st").agrees is True

    def harmonic(fig, lab):
        ds = _fake_run(3, r_final=0.2, shape_dev=0.2, omega_t=0.0, oscillating=False)
        k = ds["node"].values
        ds["u_final"] = ds["u_final"] + 0.1 * np.sin(2 * np.pi * 6 * k / k.size)
        return ds

    assert cl_sim._c_leading_term(_ctx(harmonic), "f", "fig:5a2", "st").agrees is False


def test_claims_needing_theory_are_not_evaluated_without_it():
    ctx = _ctx(lambda f, lab: _fake_run(1, r_final=0.1, shape_dev=0.1, omega_t=0.0,
                                         oscillating=False))
    c = cl_sim._c_b1_straddle(ctx, "fig:5a1")
    assert c.agrees is None and "not evaluated" in c.ours


def test_markdown_renderer_escapes_and_renders():
    h = markdown_to_html("## E1. A `x<y`\n\n**Paper.** a <b>\n\n| a | b |\n|---|---|\n| 1 | 2 |\n"
                         "- item\n")
    assert "<h4>E1. A <code>x&lt;y</code></h4>" in h
    assert "&lt;b&gt;" in h and "<strong>Paper.</strong>" in h
    assert "<td>1</td>" in h and "<li>item</li>" in h


# ------------------------------------------------------------------ end to end (smoke)
def test_smoke_reproduction_writes_every_output(smoke_report):  # noqa: F811
    out, summary = smoke_report
    index = out / "index.html"
    assert Path(summary["index"]) == index and index.is_file()
    html = index.read_text()
    assert "http://" not in html and "https://" not in html  # self-contained
    claims = json.loads((out / "claims.json").read_text())
    assert [c["id"] for c in claims] == list(cl.CLAIM_IDS)
    for c in claims:
        assert {"id", "statement", "paper", "ours", "agrees"} <= set(c)
        assert c["agrees"] in (True, False, None)
    with open(out / "table1.csv") as fh:
        rows = list(csv.reader(fh))
    header = rows[0]
    assert header[:7] == ["quantity", "kappa", "q", "published", "ours", "abs_diff", "flagged"]
    assert len(rows) - 1 >= 45  # every published entry of Table 1 beside ours
    assert summary["missing"] == [] and "not installed" not in html
    # every claim is evaluated, except the bifurcation-diagram ones: at t = 50 (smoke) no
    # point near b1q has converged, and unconverged points are not judged
    assert all(c["agrees"] is not None or c["id"].startswith("bif-") for c in claims)
    # every figure of the paper is there, drawn from its data
    for e in experiments("smoke", with_b1_grids=False):
        if e.kind == "table":
            continue
        png = out / "figures" / f"{e.slug}.png"
        assert png.is_file() and png.stat().st_size > 1000, e.id
        assert f"figures/{e.slug}.png" in html
        ds = xr.open_dataset(out / "data" / f"{e.slug}.nc", engine="h5netcdf")
        assert ds.attrs["figure"] == e.id
        ds.close()
    # trajectory figures: 8 or 4 panels of the right size
    ds = xr.open_dataset(out / "data" / "fig_5a1.nc", engine="h5netcdf")
    assert ds.sizes["panel"] == 8 and ds.sizes["node"] == 10  # 10 sampled nodes
    ds.close()
    ds = xr.open_dataset(out / "data" / "fig_5b3.nc", engine="h5netcdf")
    assert ds.sizes["panel"] == 4 and ds.sizes["node"] == 100
    ds.close()
    assert not list(out.rglob("*.tmp"))  # no half-written files


def test_rerun_reuses_the_cache(smoke_report):  # noqa: F811
    out, first = smoke_report
    proc = run_cli(["reproduce", "--smoke", "--out", str(out), "--workers", "1", "--json"])
    assert proc.returncode == 0, proc.stderr[-2000:]
    timings = json.loads((out / "timings.json").read_text())
    assert timings["runs"]["computed"] == 0 and timings["runs"]["reused"] > 30
    assert timings["figures"]["drawn"] == 0
    assert json.loads(proc.stdout)["claims_agree"] == first["claims_agree"]


@pytest.mark.parametrize("args, msg", [
    (["--workers", "0"], "--workers"),
    (["--workers", "x"], "--workers"),
    (["--full", "--smoke"], "exclude"),
])
def test_bad_input_is_one_line_exit_2(args, msg, tmp_path):
    proc = run_cli(["reproduce", "--out", str(tmp_path / "o"), *args], timeout=60)
    assert proc.returncode == 2
    assert msg in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


# ------------------------------------------------------------------ continued branches
def _cont_ctx(ds_by_fig, t_end=1000.0):
    import twistkit.theory as theory

    exps = {e.id: e for e in experiments(with_b1_grids=False)}
    return cl.ClaimContext(experiments=exps, panel_run=lambda f, lab: None,
                           bif=lambda f: ds_by_fig.get(f), t_end=t_end, theory=theory)


def _bif_ds(r_sim, n=1000):
    """A bifurcation-figure dataset of one panel (q = 2, kappa = 0.4, sigma = 0, b3 = 0.5)
    with the continued branch of :func:`panel_branches` (CL, M = 32) and given simulated r."""
    from twistkit.reproduce.continued import panel_branches
    from twistkit.theory import spectrum

    b1q = float(spectrum.b1q(2, 0.4, 0.0))
    b1 = np.array([0.9 * b1q, 0.95 * b1q, 1.1 * b1q])
    c = panel_branches(2, 0.4, 0.0, 0.5, b1, modes=32)
    return xr.Dataset(
        {"b1": (("panel", "point"), b1[None]), "r": (("panel", "point"), np.asarray(r_sim)[None]),
         "b1q": ("panel", [b1q]), "q": ("panel", [2]), "kappa": ("panel", [0.4]),
         "sigma": ("panel", [0.0]), "b3": ("panel", [0.5]),
         "r_cont_at": (("panel", "point"), c["r_at"][None]),
         "stable_cont_at": (("panel", "point"), c["stable_at"][None].astype(np.int8)),
         "b1_event_cont": ("panel", [c["b1_event"]])},
        coords={"panel": ["a"]}, attrs={"n": n, "cont_modes": 32}), c


def test_continued_branch_claims_judge_simulations_and_onset():
    ds, c = _bif_ds([0.0, 0.0, 0.0])
    # the continued branch is stable at both gains below b1q and r = 0 above it
    assert c["stable_at"].all() and c["r_at"][0] > c["r_at"][1] > 0 and c["r_at"][2] == 0
    good, _ = _bif_ds(c["r_at"] * (1 + 1e-3))
    assert cl_branches._c_cont_sim(_cont_ctx({"fig:5a4": good}), "fig:5a4").agrees is True
    bad, _ = _bif_ds(c["r_at"] * np.array([1.2, 1.0, 1.0]))
    claim = cl_branches._c_cont_sim(_cont_ctx({"fig:5a4": bad}), "fig:5a4")
    assert claim.agrees is False and "(a) b1=" in next(iter(claim.values))
    # unconverged points (|b1 - b1q| t_end < 10) are not judged
    assert cl_branches._c_cont_sim(_cont_ctx({"fig:5a4": bad}, t_end=1.0), "fig:5a4").agrees is None
    # the CL onset (b1q) is within 2/n of the finite-n critical gain for n = 1000, not n = 10
    assert cl_branches._c_cont_onset(_cont_ctx({"fig:5a4": good}), "fig:5a4").agrees is True
    small, _ = _bif_ds(c["r_at"], n=10)
    assert abs(c["b1_event"] - float(small["b1q"][0])) < 1e-9
    claim = cl_branches._c_cont_onset(_cont_ctx({"fig:5a4": small}), "fig:5a4")
    assert claim.values["(a) q=2"]["diff"] > 0 and claim.agrees is (
        claim.values["(a) q=2"]["diff"] <= 0.2)


def test_fig_4a_is_drawn_from_computed_branches():
    """fig:4a: the supercritical branch lies at mu < 0 and is stable, the subcritical one at
    mu > 0, unstable, with a fold; both match the cubic normal form r^2 = -mu/beta0 at onset
    (an independent route: the normal-form coefficient of twistkit.theory)."""
    from twistkit.reproduce.figures import fig_4a

    fig, ds = fig_4a(modes=32)
    ctx = _cont_ctx({"fig:4a": ds})
    sup, sub = cl_branches._c_cont_4a(ctx, "a"), cl_branches._c_cont_4a(ctx, "b")
    assert sup.agrees is True and sub.agrees is True
    assert abs(sup.values["ratio"] - 1) < 5e-3 and abs(sub.values["ratio"] - 1) < 5e-3
    assert ds.attrs["beta0_a"] > 0 > ds.attrs["beta0_b"] and ds["folds_b"].size >= 1
    assert ds["r_b"].values.max() > 1.0  # followed beyond the fold
    # the rules can fail: the subcritical data judged as the supercritical case
    swapped = ds.rename({f"{v}_b": f"{v}_a" for v in ("mu", "r", "stable", "folds")}
                        | {f"{v}_a": f"{v}_b" for v in ("mu", "r", "stable", "folds")})
    swapped.attrs.update(beta0_a=ds.attrs["beta0_b"], beta0_b=ds.attrs["beta0_a"])
    assert cl_branches._c_cont_4a(_cont_ctx({"fig:4a": swapped}), "a").agrees is False
    import matplotlib.pyplot as plt

    plt.close(fig)
