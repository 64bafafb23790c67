"""Codimension-two points on curves (continuation.codim2 and the curves' detection)."""

from __future__ import annotations

import numpy as np
import scipy.optimize as sopt

import twistkit as tk
from twistkit.continuation import ContinuationOptions
from twistkit.continuation.codim2 import cubic_coefficient
from twistkit.continuation.curves import CurveOptions, EventCurves, curve_continuation
from twistkit.theory import normal_form as nf
from twistkit.theory import spectrum as sp

OPTS = ContinuationOptions(start=0.0, stop=0.6)


def _beta_zero(q: int, kappa: float) -> float:
    return float(sopt.brentq(lambda b3: nf.coefficients(q, kappa, 0.0, b3).beta, 0.0, 5.0,
                             xtol=1e-14))


def test_degenerate_pitchfork_is_the_zero_of_the_closed_form_beta():
    ref = _beta_zero(1, 0.4)
    for modes in (16, 32):
        prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4, b1=0.0, b3=0.0), modes=modes)
        res = curve_continuation(prob, EventCurves(), OPTS,
                                 CurveOptions("pitchfork", "b3", 0.0, 1.0))
        (pt,) = [p for p in res.codim2 if p.kind == "degenerate-pitchfork"]
        assert abs(pt.value2 - ref) < 1e-7 and pt.modes == [1]
        assert abs(pt.value - sp.critical_b1(1, 0.4, 0.0)[0]) < 1e-12


def test_cubic_coefficient_is_linear_in_b3_with_the_slope_of_the_cubic_gain():
    """-b3 v^3 adds -(3/4) b3 to the amplitude equation of a = <sin, v>."""
    b1c = sp.critical_b1(1, 0.4, 0.0)[0]
    g = [cubic_coefficient(tk.ContinuumProblem(tk.Params(q=1, kappa=0.4, b3=b3), modes=32),
                           1, b1c) for b3 in (0.0, 0.5, 1.0)]
    assert abs((g[1] - g[0]) / 0.5 + 0.75) < 1e-6 and abs((g[2] - g[0]) / 1.0 + 0.75) < 1e-6


def test_fold_curve_starts_from_the_degenerate_pitchfork_and_ends_at_the_one_parameter_fold():
    prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4, b1=0.0, b3=0.0), modes=32)
    res = curve_continuation(prob, EventCurves(), OPTS, CurveOptions("pitchfork", "b3", 0.0, 1.0))
    (pt,) = [p for p in res.codim2 if p.kind == "degenerate-pitchfork"]
    folds = [c for c in res.curves if c.kind == "fold"]
    assert len(folds) == 1
    cv = folds[0]
    assert cv.values2[0] == pt.value2 and cv.values[0] == pt.value
    # subcritical side (b3 below the point), down to b3 = 0 where the run's fold is
    assert np.all(cv.values2[1:] < pt.value2) and cv.values2[-1] == 0.0
    assert res.curves[0].kind == "pitchfork"
    from twistkit.continuation import PseudoArclength, continuation

    one = continuation(prob, PseudoArclength(), OPTS)
    (fold,) = [e.value for e in one.events if e.kind == "fold"]
    assert abs(cv.values[-1] - fold) < 1e-8


def test_mode_interaction_is_the_crossing_of_the_exact_eigenvalues():
    prob = tk.ContinuumProblem(tk.Params(q=3, kappa=0.158, b1=0.0, b3=0.0), modes=64)
    res = curve_continuation(prob, EventCurves(), OPTS,
                             CurveOptions("pitchfork", "kappa", 0.158, 0.148))
    (pt,) = [p for p in res.codim2 if p.kind == "mode-interaction"]
    assert pt.modes == [3, 4] and [c.mode for c in res.curves[:2]] == [3, 4]
    a, b = pt.modes
    ref = sopt.brentq(lambda k: sp.chi1(a, 3, k) - sp.chi1(b, 3, k), 0.148, 0.158, xtol=1e-15)
    assert abs(pt.value2 - ref) < 1e-10
    assert abs(pt.value - sp.chi1(a, 3, ref)) < 1e-10
    # the two curves meet at the point
    assert res.curves[0].values2[-1] == res.curves[1].values2[0] == pt.value2
