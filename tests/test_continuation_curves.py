"""Curves of events in a second parameter (continuation.curves), their CLI and files."""

from __future__ import annotations

import json

import jsonschema
import numpy as np
import pytest

import twistkit as tk
from twistkit.cli import main
from twistkit.cli.schemas import load_schema
from twistkit.continuation import (
    ContinuationOptions,
    PseudoArclength,
    continuation,
    open_branches,
    twisted_spectrum,
)
from twistkit.continuation.curve_results import Curves
from twistkit.continuation.curves import CurveOptions, EventCurves, curve_continuation
from twistkit.errors import ParameterError
from twistkit.theory import spectrum as sp

OPTS = ContinuationOptions(start=0.0, stop=0.6)
TEN = tuple(float(v) for v in np.linspace(0.05, 0.4, 10))


def _cl(**kw) -> tk.ContinuumProblem:
    p = dict(q=1, kappa=0.4, b1=0.0, b3=0.0) | kw
    return tk.ContinuumProblem(tk.Params(**p), modes=32)


def _km(n: int = 40, **kw) -> tk.KuramotoProblem:
    p = dict(n=n, q=1, kappa=0.4, b1=0.0, b3=0.0) | kw
    return tk.KuramotoProblem(tk.Params(**p), backend="numpy")


def test_pitchfork_curve_in_kappa_is_the_exact_critical_gain():
    res = curve_continuation(_cl(), EventCurves(), OPTS,
                             CurveOptions("pitchfork", "kappa", 0.4, 0.05, at2=TEN))
    assert [c.mode for c in res.curves] == [1]
    assert len(res.points2) == 10
    for p in res.points2:
        assert abs(p.value - sp.critical_b1(1, p.value2, 0.0)[0]) < 1e-10
    cv = res.curves[0]
    assert cv.values2[0] == 0.4 and cv.values2[-1] == 0.05
    err = [abs(b - sp.critical_b1(1, k, 0.0)[0])
           for b, k in zip(cv.values, cv.values2, strict=True)]
    assert max(err) < 1e-10


def test_hopf_curve_in_sigma_is_the_exact_critical_gain():
    sig = tuple(float(v) for v in np.linspace(0.2, 1.1, 10))
    res = curve_continuation(_cl(sigma=0.2), EventCurves(), OPTS,
                             CurveOptions("hopf", "sigma", 0.2, 1.2, at2=sig))
    assert res.curves[0].kind == "hopf" and len(res.points2) == 10
    for p in res.points2:
        assert abs(p.value - sp.critical_b1(1, 0.4, p.value2)[0]) < 1e-10


def test_hopf_curve_in_kappa_with_a_phase_lag():
    res = curve_continuation(_cl(sigma=0.5), EventCurves(), OPTS,
                             CurveOptions("hopf", "kappa", 0.4, 0.05, at2=TEN))
    assert len(res.points2) == 10
    for p in res.points2:
        assert abs(p.value - sp.critical_b1(1, p.value2, 0.5)[0]) < 1e-10


def test_fold_curve_of_the_km_agrees_with_one_parameter_folds():
    at2 = (0.05, 0.1, 0.15, 0.2, 0.25)
    res = curve_continuation(_km(), EventCurves(), OPTS,
                             CurveOptions("fold", "b3", 0.0, 0.3, at2=at2))
    assert [c.kind for c in res.curves] == ["fold"] and len(res.points2) == 5
    for p in res.points2:
        one = continuation(_km(b3=p.value2), PseudoArclength(), OPTS)
        folds = [e.value for e in one.events if e.kind == "fold"]
        assert len(folds) == 1 and abs(folds[0] - p.value) < 1e-8
    # the fold moves towards the pitchfork as b3 grows
    assert np.all(np.diff([p.value for p in res.points2]) < 0)


def test_fold_curve_is_the_same_in_both_directions():
    up = curve_continuation(_km(), EventCurves(), OPTS,
                            CurveOptions("fold", "b3", 0.0, 0.2, at2=(0.1,)))
    down = curve_continuation(_km(b3=0.2), EventCurves(), OPTS,
                              CurveOptions("fold", "b3", 0.2, 0.0, at2=(0.1,)))
    assert abs(up.points2[0].value - down.points2[0].value) < 1e-10
    assert abs(up.curves[0].values[0] - down.curves[0].values[-1]) < 1e-9


def test_delay_hopf_curve_is_the_critical_delay():
    from twistkit.theory.robustness.delay import critical_delay

    prob = _cl(b3=0.5)
    res = curve_continuation(prob, EventCurves(), ContinuationOptions(start=0.3, stop=1.0),
                             CurveOptions("hopf", "delay", 0.0, 5.0, at2=(2.0,)))
    assert res.curves and all(c.kind == "hopf" for c in res.curves)
    lam, _ = twisted_spectrum(prob, "b1", 0.0)
    for cv in res.curves:
        for b, t in list(zip(cv.values, cv.values2, strict=True))[::10]:
            assert abs(critical_delay(lam, b).tau_c - t) < 1e-9
    (p,) = res.points2
    assert abs(critical_delay(lam, p.value).tau_c - 2.0) < 1e-9


def test_curves_file_round_trips_through_the_branches_reader(tmp_path):
    res = curve_continuation(_cl(), EventCurves(), OPTS,
                             CurveOptions("pitchfork", "b3", 0.0, 1.0, at2=(0.5,)))
    back = Curves.from_branches(open_branches(res.save(tmp_path / "c")))
    assert back.to_dict() == res.to_dict()
    assert back.param2 == "b3" and back.codim2[0].kind == "degenerate-pitchfork"


@pytest.mark.parametrize("bad, name", [
    (dict(kind="torus"), "curve"), (dict(param2="omega"), "param2"),
    (dict(stop2=0.0), "stop2"), (dict(param2="kappa", start2=0.4, stop2=0.7), "stop2"),
    (dict(at2=(2.0,)), "at2"),
])
def test_curve_options_refuse_bad_values(bad, name):
    with pytest.raises(ParameterError) as err:
        CurveOptions(**(dict(kind="fold", param2="b3", start2=0.0, stop2=0.5) | bad))
    assert err.value.name == name


def test_a_curve_kind_that_does_not_exist_at_the_start_is_refused():
    with pytest.raises(ParameterError) as err:
        curve_continuation(_cl(), EventCurves(), OPTS, CurveOptions("hopf", "b3", 0.0, 0.5))
    assert err.value.name == "curve"
    with pytest.raises(ParameterError) as err:
        curve_continuation(_cl(b3=0.8), EventCurves(), OPTS,
                           CurveOptions("fold", "b3", 0.8, 1.0))
    assert err.value.name == "curve"


@pytest.mark.parametrize("argv, flag", [
    (["--curve", "fold", "--param2", "b1", "--to2", "0.3"], "--param2"),
    (["--curve", "pitchfork", "--param2", "kappa", "--to2", "0.3"], "--param2"),
    (["--curve", "hopf", "--param2", "b3", "--to2", "0.3"], "--curve"),
    (["--curve", "saddle", "--param2", "b3", "--to2", "0.3"], "--curve"),
    (["--curve", "fold", "--param2", "b3", "--to2", "-1"], "--to2"),
])
def test_cli_bad_curve_input_exits_2_with_one_line(capsys, tmp_path, argv, flag):
    out = tmp_path / "o"
    code = main(["continue", "--n", "20", "--b1", "0", "--b3", "0", "--to", "0.6", *argv,
                 "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and flag in err
    assert not out.exists()


def test_cli_curve_json_and_saved_files(capsys, tmp_path):
    code = main(["continue", "--model", "cl", "--modes", "32", "--b1", "0", "--b3", "0",
                 "--to", "0.6", "--curve", "pitchfork", "--param2", "b3", "--to2", "1",
                 "--at2", "0.5", "--json", "--out", str(tmp_path / "o")])
    doc = json.loads(capsys.readouterr().out)
    jsonschema.Draft202012Validator(load_schema("continue")).validate(doc)
    assert code == 0 and doc["branches"] and doc["curves"][0]["kind"] == "pitchfork"
    assert doc["points2"] == [{"curve": 0, "value": doc["points2"][0]["value"],
                               "value2": 0.5}]
    kinds = {p["kind"] for p in doc["codim2"]}
    assert "degenerate-pitchfork" in kinds
    assert open_branches(tmp_path / "o").branches[0].kind == "twisted"
    saved = Curves.from_branches(open_branches(tmp_path / "o" / "curves"))
    assert saved.to_dict() == {k: doc[k] for k in ("curves", "codim2", "points2")}
