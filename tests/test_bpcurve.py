"""Curves of symmetry-breaking branch points (continuation.bpcurve) and their CLI."""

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
    EventOptions,
    PseudoArclength,
    continuation,
    open_branches,
)
from twistkit.continuation.bpcurve import check_symmetry, shift_bases
from twistkit.continuation.crossing import ModelFamily
from twistkit.continuation.curve_results import Curves
from twistkit.continuation.curves import CurveOptions, EventCurves, curve_continuation
from twistkit.errors import ParameterError

RUN = ContinuationOptions(start=0.6, stop=0.3)
EXACT = ContinuationOptions(start=0.6, stop=0.3, events=EventOptions(locate_tol=1e-13))


def _cl(**kw) -> tk.ContinuumProblem:
    return tk.ContinuumProblem(tk.Params(**(dict(q=2, kappa=0.4, b3=0.5) | kw)), modes=32)


def _km(**kw) -> tk.KuramotoProblem:
    p = dict(n=60, q=2, kappa=0.4, b3=0.5) | kw
    return tk.KuramotoProblem(tk.Params(**p), backend="numpy")


def _one_parameter(prob, kind: str = "branch-point") -> list[float]:
    res = continuation(prob, PseudoArclength(), EXACT)
    return [e.value for e in res.events if e.kind == kind and e.branch >= 1]


@pytest.mark.parametrize("make", [_cl, _km])
def test_branch_point_curve_in_b3_meets_one_parameter_branch_points(make):
    at2 = (0.6, 0.7, 0.85)
    res = curve_continuation(make(), EventCurves(), RUN,
                             CurveOptions("branch-point", "b3", 0.5, 1.0, at2=at2))
    (cv,) = res.curves
    assert cv.kind == "branch-point" and cv.mode == 2 and cv.values2[-1] == 1.0
    assert [p.value2 for p in res.points2] == list(at2)
    for pt in res.points2:
        (ref,) = _one_parameter(make(b3=pt.value2))
        assert abs(pt.value - ref) < 1e-9
    # the curve starts at the run's branch point
    (start,) = [e.value for e in res.base.events if e.kind == "branch-point"]
    assert abs(cv.values[0] - start) < 1e-8 and cv.values2[0] == 0.5


def test_branch_point_curve_in_kappa_and_backwards():
    fwd = curve_continuation(_cl(), EventCurves(), RUN,
                             CurveOptions("branch-point", "kappa", 0.4, 0.3, at2=(0.35,)))
    (ref,) = _one_parameter(_cl(kappa=0.35))
    assert abs(fwd.points2[0].value - ref) < 1e-9
    wide = ContinuationOptions(start=0.6, stop=0.25)
    back = curve_continuation(_cl(kappa=0.3), EventCurves(), wide,
                              CurveOptions("branch-point", "kappa", 0.3, 0.4, at2=(0.35,)))
    assert abs(back.points2[0].value - ref) < 1e-9


def test_branch_point_curve_in_sigma_is_the_period_doubling_of_the_rotating_wave():
    """At sigma != 0 the branch is a rotating wave and the antiperiodic crossing is its
    period doubling in the one-parameter run."""
    res = curve_continuation(_cl(), EventCurves(), RUN,
                             CurveOptions("branch-point", "sigma", 0.0, 0.3, at2=(0.1,)))
    (ref,) = _one_parameter(_cl(sigma=0.1), "period-doubling")
    (pt,) = res.points2
    assert abs(pt.value - ref) < 1e-9
    assert any("period-doubling" in m for m in res.messages)


def test_the_located_branch_point_has_an_antiperiodic_null_vector():
    res = curve_continuation(_km(), EventCurves(), RUN,
                             CurveOptions("branch-point", "b3", 0.5, 0.8, at2=(0.8,)))
    cv = res.curves[0]
    eq = ModelFamily(_km(), "b3", 2, "node")(0.8)
    b1 = cv.values[-1]
    x = np.append(cv.states[-1], 0.0)
    assert np.max(np.abs(eq.residual(x, b1))) < 1e-9
    gx = np.asarray(eq.jacobian(x, b1)[0])
    u, s, vt = np.linalg.svd(gx)
    assert s[-1] < 1e-8 * s[0]
    assert check_symmetry(x, vt[-1], 2) is None
    qs, qa = shift_bases(60, 2)
    assert np.allclose(qs.T @ qs, np.eye(31)) and np.allclose(qa.T @ qa, np.eye(30))
    # the symmetric block is regular there: not a fold of the branch
    assert np.linalg.svd(qs.T @ gx @ qs, compute_uv=False)[-1] > 1e-4


def test_no_branch_point_at_the_start_is_refused():
    with pytest.raises(ParameterError) as err:
        curve_continuation(_cl(q=1), EventCurves(), RUN,
                           CurveOptions("branch-point", "b3", 0.5, 1.0))
    assert err.value.name == "curve" and "no branch point at the start" in str(err.value)


def test_a_branch_point_that_keeps_the_shift_symmetry_is_refused():
    """q = 1 rotating waves (sigma = 0.3) have a branch point at large amplitude: mode 1 has
    no half-period shift, so no antiperiodic critical vector to follow."""
    from twistkit.continuation.base import StepControl

    run = ContinuationOptions(start=0.0, stop=0.6, step=StepControl(ds=0.002, max_steps=2000))
    with pytest.raises(ParameterError) as err:
        curve_continuation(_cl(q=1, sigma=0.3, b3=0.158), EventCurves(), run,
                           CurveOptions("branch-point", "b3", 0.158, 0.3))
    assert err.value.name == "curve" and "mode l = 1 is odd" in str(err.value)
    assert "antiperiodic" in str(err.value)


def test_cli_branch_point_curve_json_files_and_refusal(capsys, tmp_path):
    base = ["continue", "--model", "km", "--n", "60", "--kappa", "0.4", "--b3", "0.5",
            "--b1", "0.6", "--to", "0.3", "--curve", "branch-point", "--param2", "b3",
            "--to2", "0.8"]
    code = main([*base, "--q", "2", "--at2", "0.7", "--json", "--out", str(tmp_path / "o")])
    doc = json.loads(capsys.readouterr().out)
    jsonschema.Draft202012Validator(load_schema("continue")).validate(doc)
    assert code == 0 and doc["curves"][0]["kind"] == "branch-point"
    assert doc["curves"][0]["mode"] == 2 and len(doc["points2"]) == 1
    saved = Curves.from_branches(open_branches(tmp_path / "o" / "curves"))
    assert saved.to_dict() == {k: doc[k] for k in ("curves", "codim2", "points2")}
    out = tmp_path / "none"
    code = main([*base, "--q", "1", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "--curve" in err
    assert "no branch point at the start" in err and not out.exists()
