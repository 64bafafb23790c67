"""Fold curves by pseudo-arclength (continuation.foldcurve): the reflection's fixed
subspace gives the same curve as the full system."""

from __future__ import annotations

import numpy as np

import twistkit as tk
from twistkit.continuation import ContinuationOptions, StepControl
from twistkit.continuation import foldcurve as fc
from twistkit.continuation.curves import CurveOptions, EventCurves, curve_continuation

OPTS = ContinuationOptions(start=0.0, stop=0.6)


def _fold_curve(n: int = 24):
    prob = tk.KuramotoProblem(tk.Params(n=n, q=1, kappa=0.4, b1=0.0, b3=0.0),
                              backend="numpy")
    step = StepControl(ds=0.01, ds_max=0.02, max_steps=15)
    return curve_continuation(prob, EventCurves(), OPTS,
                              CurveOptions("fold", "b3", 0.0, 0.3, step=step)).curves[0]


def test_fold_curve_on_the_odd_subspace_equals_the_full_one(monkeypatch):
    used = []
    orig = fc._odd_reduction

    def spy(*args):
        got = orig(*args)
        used.append(got is not None)
        return got

    monkeypatch.setattr(fc, "_odd_reduction", spy)
    odd = _fold_curve()
    monkeypatch.setattr(fc, "_odd_reduction", lambda *args: None)
    full = _fold_curve()
    assert used == [True] and len(odd) == len(full) == 16
    assert np.max(np.abs(odd.values - full.values)) < 1e-12
    assert np.max(np.abs(odd.values2 - full.values2)) < 1e-12
    # the states are odd under the reflection x -> -x (nodes x_k = k / n)
    refl = (-np.arange(1, 25)) % 24 - 1
    assert odd.states.shape == (16, 24)
    assert np.max(np.abs(odd.states[:, refl] + odd.states)) < 1e-12


def test_traced_points_are_the_folds_of_one_parameter_runs():
    """Five of the traced points themselves (not re-solved at chosen values) against the
    exact folds of one-parameter continuations at their second parameter."""
    from twistkit.continuation import PseudoArclength, continuation

    cv = _fold_curve()
    for k in (3, 6, 9, 12, 15):
        prob = tk.KuramotoProblem(tk.Params(n=24, q=1, kappa=0.4, b1=0.0,
                                            b3=float(cv.values2[k])), backend="numpy")
        one = continuation(prob, PseudoArclength(), OPTS)
        folds = [e.value for e in one.events if e.kind == "fold"]
        assert len(folds) == 1 and abs(folds[0] - cv.values[k]) < 1e-8
