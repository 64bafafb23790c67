"""``twistkit benchmark --peers`` (bench/peers.py, bench/peer_models.py): skipped cleanly
without the extra, agreement and ratios computed from the runs, the report's section."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

import twistkit.bench.peers as peers
from twistkit.bench.benchmark import goals
from twistkit.bench.report import _peer_lines


def test_without_the_extra_the_item_says_it_was_skipped(monkeypatch):
    real = importlib.util.find_spec
    blocked = {m for mods in peers.PEER_MODULES.values() for m in mods}
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name in blocked else real(name, *a))
    assert not any(peers.peers_available().values())
    res = peers.bench_peers(quick=True, repeats=1)
    assert res == {"available": False, "message": peers.SKIP_MESSAGE}
    assert "skipped: install twistkit[peers]" in res["message"]
    text = "\n".join(_peer_lines(res))
    assert "skipped: install twistkit[peers]" in text


def _tiny_cases(monkeypatch, kind, fake):
    spec = dict(peers.CASES[kind])
    spec["params"] = {**spec["params"], "n": 40}
    spec["t_end"] = (30.0, 30.0) if kind == "sde" else (2.0, 2.0)
    spec["peers"] = {"fake": ("as twistkit", fake), "broken": ("raises", _broken)}
    monkeypatch.setattr(peers, "CASES", {kind: spec})
    monkeypatch.setattr(peers, "peers_available", lambda: {"fake": True, "broken": True})


def _broken(case):
    raise RuntimeError("no compiler")


@pytest.mark.parametrize("offset, agree", [(0.0, True), (1e-3, False)])
def test_final_states_agree_within_the_tolerance_and_ratios_are_of_the_runs(monkeypatch,
                                                                          offset, agree):
    def fake(case):  # twistkit's own run, shifted: agreement is measured, not assumed
        case_params = peers.Params(**peers.CASES["ode"]["params"])
        run = peers._twistkit_runner(case, case_params, peers.CASES["ode"])
        return lambda: run() + offset

    _tiny_cases(monkeypatch, "ode", fake)
    res = peers.bench_peers(quick=True, repeats=2)
    row = res["cases"][0]
    fake_row, broken_row = row["peers"]
    assert fake_row["agree"] is agree
    assert fake_row["max_abs_diff"] == pytest.approx(offset, abs=1e-12)
    assert fake_row["ratio"] == pytest.approx(fake_row["run_s"] / row["twistkit"]["run_s"],
                                              rel=0.02)
    assert len(fake_row["runs_s"]) == 2 and len(row["twistkit"]["runs_s"]) == 2
    assert "no compiler" in broken_row["error"] and "run_s" not in broken_row
    assert row["best_peer"] == "fake"
    text = "\n".join(_peer_lines(res))
    assert "no compiler" in text and ("yes" if agree else "**no**") in text


def test_noise_statistics_are_checked_against_the_ou_prediction(monkeypatch):
    def fake(case):  # pure noise of the wrong size: its rms misses the prediction
        rng = np.random.default_rng(0)
        return lambda: 0.1 * rng.standard_normal((int(case.t_end) + 1, case.n))

    _tiny_cases(monkeypatch, "sde", fake)
    row = peers.bench_peers(quick=True, repeats=1)["cases"][0]
    tk_noise = row["twistkit"]["noise"]
    assert tk_noise["agree"] and abs(tk_noise["rms"] / tk_noise["rms_theory"] - 1) < 0.1
    assert row["peers"][0]["agree"] is False


def test_goals_say_met_or_not_from_the_best_peer_ratio():
    res = {"peers": {"available": True, "cases": [{"case": "ode", "ratio_best": 6.0},
                                                  {"case": "sde", "ratio_best": 2.2}]},
           "cli_cost": {"beyond_imports_s": 0.05}}
    met = {g["goal"]: g["met"] for g in goals(res)}
    assert met["peers_ode"] is True and met["peers_sde"] is False
    assert met["peers_dde"] is None and met["cli_call"] is True


def test_scheme_rms_is_the_ou_value_for_sra1_and_off_by_order_h_otherwise():
    """SRA1's stage noise (c = 3/2) keeps the stationary rms to O(h^2); JiTCSDE's (c = 1/2)
    moves it by about z/3 per mode (z = -lam h), the size of its disagreement with OU."""
    lam = -np.linspace(0.7, 1.3, 50)
    ou = float(np.sqrt(np.mean(1e-4 / -lam)))
    err = [abs(peers.scheme_rms(lam, 1e-4, h, 1.5) / ou - 1) for h in (0.1, 0.05)]
    assert err[1] < 1e-3 and 3.0 < err[0] / err[1] < 5.0
    off = [peers.scheme_rms(lam, 1e-4, h, 0.5) / ou - 1 for h in (0.1, 0.05)]
    assert 1.7 < off[0] / off[1] < 2.3 and off[1] > 0.005
    assert peers.STAGE_NOISE["jitcsde"] == 0.5 and peers.STAGE_NOISE["twistkit"] == 1.5
