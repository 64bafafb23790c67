"""The labelled table of special points (BP, LP, HB, PD, TR, UZ) of a continuation and the
notes of ``twistkit continue`` in text mode."""

from __future__ import annotations

import json

import numpy as np
import pytest

import twistkit as tk
from twistkit.cli import main
from twistkit.continuation import (
    Branch,
    Branches,
    ContinuationOptions,
    Event,
    EventOptions,
    PseudoArclength,
    UserPoint,
    continuation,
)
from twistkit.continuation.table import (
    branch_ends,
    diagnostics,
    format_special_points,
    special_points,
)
from twistkit.theory.normal_form import coefficients

PALC = PseudoArclength()


@pytest.fixture(scope="module")
def fold_run():
    """Subcritical (q = 1, b3 = 0): the pitchfork of the twisted state and a fold."""
    prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4), modes=32, backend="numpy")
    opts = ContinuationOptions(start=0.0, stop=0.6, events=EventOptions(at=(0.2,)))
    return prob, opts, continuation(prob, PALC, opts)


@pytest.fixture(scope="module")
def pitchfork_run():
    """Supercritical (q = 2, b3 = 0.5): a stable modulated branch from the pitchfork."""
    prob = tk.ContinuumProblem(tk.Params(q=2, kappa=0.4, b3=0.5), modes=32, backend="numpy")
    opts = ContinuationOptions(start=0.6, stop=0.45, events=EventOptions(at=(0.5,)))
    return prob, opts, continuation(prob, PALC, opts)


def test_fold_case_has_bp_lp_and_uz_rows_sorted_and_numbered(fold_run):
    _, _, res = fold_run
    rows = special_points(res)
    assert [r.lab for r in rows] == list(range(1, len(rows) + 1))
    assert [(r.branch, r.value, r.r) for r in rows] == sorted((r.branch, r.value, r.r)
                                                              for r in rows)
    labels = [(r.branch, r.label) for r in rows]
    assert (0, "BP") in labels and (1, "LP") in labels and (0, "UZ") in labels
    bp = next(r for r in rows if r.label == "BP")
    nf = coefficients(1, 0.4, 0.0, 0.0)
    assert bp.kind == "pitchfork" and bp.mode == 1 and abs(bp.value - nf.b1q) < 1e-3
    # followed from b1 = 0 upwards: unstable below b1q, stable above
    assert bp.stable is None and bp.stability == "unstable -> stable"
    lp = next(r for r in rows if r.label == "LP")
    fold = next(e for e in res.events if e.kind == "fold")
    assert lp.value == fold.value and lp.value >= res.branches[1].values.max() - 1e-6
    assert lp.speed is None and lp.period is None  # an equilibrium branch
    # the user points: one row each, two on the modulated branch (both sides of the fold)
    assert sum(r.label == "UZ" for r in rows) == len(res.points)
    assert len([r for r in rows if r.label == "UZ" and r.branch == 1]) == 2


def test_stable_column_of_user_points(fold_run, pitchfork_run):
    for (_, _, res), q, b3 in ((fold_run, 1, 0.0), (pitchfork_run, 2, 0.5)):
        b1q = coefficients(q, 0.4, 0.0, b3).b1q
        for row in (r for r in special_points(res) if r.label == "UZ"):
            if row.branch == 0:  # independent: the twisted state is stable above b1q
                assert row.stable == (row.value > b1q)
            pt = next(p for p in res.points if (p.branch, p.value, p.r)
                      == (row.branch, row.value, row.r))
            assert row.stable == pt.stable == (pt.max_re < 0)
            assert row.stability == ("stable" if pt.stable else "unstable")


def test_pitchfork_case_labels_bp_and_a_stable_uz_on_the_supercritical_branch(pitchfork_run):
    _, _, res = pitchfork_run
    rows = special_points(res)
    bp = [r for r in rows if r.label == "BP" and r.branch == 0]
    assert len(bp) == 1 and bp[0].stability == "stable -> unstable"  # b1 decreasing
    uz = [r for r in rows if r.label == "UZ" and r.branch == 1]
    assert len(uz) == 1 and uz[0].value == 0.5 and uz[0].stable is True and uz[0].r > 0.1
    twisted_uz = next(r for r in rows if r.label == "UZ" and r.branch == 0)
    assert twisted_uz.stable is False and twisted_uz.r == 0.0


def test_json_carries_the_same_rows(fold_run):
    _, _, res = fold_run
    d = res.to_dict()
    assert d["special_points"] == [r.to_dict() for r in special_points(res)]
    text = json.dumps(d["special_points"], allow_nan=False)  # numbers or null only
    assert '"label": "LP"' in text


def test_event_on_an_oscillating_branch_has_interpolated_speed_and_period():
    b = Branch("oscillating", 2, np.array([0.30, 0.28, 0.26]), np.zeros((3, 4)),
               np.array([0.1, 0.2, 0.3]), np.array([True, True, False]),
               np.array([-0.1, -0.01, 0.02]), speed=np.array([0.02, 0.04, 0.06]),
               period=1 / (2 * np.array([0.02, 0.04, 0.06])))
    tw = Branch("twisted", None, np.array([0.4, 0.2]), np.zeros((2, 4)), np.zeros(2),
                np.array([True, False]), np.array([-0.1, 0.1]))
    res = Branches("b1", "cl", [tw, b], events=[Event("torus", 0.27, 1, None, 0.25)],
                   points=[UserPoint(1, 0.29, 0.15, True, 0.03, 1 / 0.06, -0.05)])
    tr = next(r for r in special_points(res) if r.label == "TR")
    assert tr.speed == pytest.approx(0.05) and tr.period == pytest.approx(1 / (2 * 0.05))
    assert tr.stable is None and tr.stability == "stable -> unstable"
    assert [r.label for r in special_points(res)] == ["TR", "UZ"]  # by value on branch 1


def test_text_table_has_a_header_and_one_line_per_row(fold_run):
    _, _, res = fold_run
    rows = special_points(res)
    text = format_special_points(rows, "b1").splitlines()
    assert text[0].startswith("special points (BP branch point, LP fold")
    assert text[1].split()[:4] == ["BR", "TY", "LAB", "b1"]
    assert len(text) == 2 + len(rows)
    assert [line.split()[1] for line in text[2:]] == [r.label for r in rows]
    assert format_special_points([], "b1") == "no special points"


def test_diagnostics_are_each_given_once_and_without_the_end_reason():
    b = Branch("modulated", 2, np.array([0.5, 0.4]), np.zeros((2, 3)), np.ones(2),
               np.array([True, True]), np.array([-0.1, -0.1]),
               message="lattice family: node; b1 left [0.3, 0.6]; the lattice pins it")
    res = Branches("b1", "cl", [b], messages=["branch 0: " + b.message,
                                              "branch switching did not converge",
                                              "branch switching did not converge"])
    assert branch_ends(res) == ["b1 left [0.3, 0.6] (lattice family: node)"]
    assert diagnostics(res) == ["branch 0: the lattice pins it",
                                "branch switching did not converge"]


def test_cli_text_output_prints_the_table_and_each_note_once_in_words(capsys):
    rc = main(["continue", "--model", "cl", "--modes", "32", "--q", "1", "--kappa", "0.4",
               "--b3", "0", "--b1", "0", "--to", "0.6", "--at", "0.2"])
    out = capsys.readouterr().out
    assert rc == 0
    lines = out.splitlines()
    assert any(line.startswith(" BR  TY  LAB") for line in lines)
    assert any(line.split()[:2] == ["1", "LP"] for line in lines)
    assert sum(line.split()[1:2] == ["UZ"] for line in lines if line[:3].strip().isdigit()) == 3
    notes = [line for line in lines if line.startswith("note:")]
    assert notes and len(notes) == len(set(notes))
    assert "NEUTRAL" not in out and "_TOL" not in out
    # how the branch ended is said once, on its own line
    assert out.count("r_max = 1.5") == 1
    assert "translation eigenvalue" in out and "0.01" in out  # the threshold by its value
