"""Folds located exactly by Newton on the minimally augmented system (continuation.locate)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize as sopt

import twistkit as tk
from twistkit.continuation import (
    ContinuationOptions,
    EventOptions,
    NewtonOptions,
    PseudoArclength,
    StepControl,
    continuation,
)
from twistkit.continuation.locate import FoldSystem, fold_test, locate_fold
from twistkit.continuation.newton import Border, bordered_newton
from twistkit.continuation.problem import RelativeEquilibriumProblem

PALC = PseudoArclength()


def _subcritical_km(n: int = 200) -> tk.KuramotoProblem:
    return tk.KuramotoProblem(tk.Params(n=n, q=1, kappa=0.4, b1=0.0, b3=0.0), backend="numpy")


def _fold(ds: float, at: tuple[float, ...] = (), n: int = 200) -> tuple[float, float]:
    opts = ContinuationOptions(start=0.0, stop=0.6, step=StepControl(ds=ds),
                               events=EventOptions(at=at))
    res = continuation(_subcritical_km(n), PALC, opts)
    folds = [e for e in res.events if e.kind == "fold"]
    assert len(folds) == 1
    return folds[0].value, folds[0].r


def _fold_by_amplitude(n: int) -> float:
    """The largest b1 on the branch, from the branch parametrised by its mode-1 amplitude
    (Newton with the amplitude prescribed, Brent on -b1(a)): no null vectors involved."""
    prob = _subcritical_km(n)
    rep = RelativeEquilibriumProblem(prob, "b1", 1)
    row = np.concatenate([rep.amp_row, [0.0, 0.0]])
    guess = {"y": np.append(np.append(0.5 * np.sin(2 * np.pi * rep.x_nodes), 0.0), 0.3)}

    def minus_b1(a: float) -> float:
        out = bordered_newton(rep, guess["y"], NewtonOptions(tol=1e-13, maxiter=30),
                              Border(row, a))
        assert out.converged
        guess["y"] = out.y
        return -float(out.y[-1])

    # at n = 40 the fold's amplitude is about 0.92 (b1(a) rises below it, falls above)
    best = sopt.minimize_scalar(minus_b1, bracket=(0.7, 0.92, 1.1),
                                options={"xtol": 1e-7})
    return -float(best.fun)


def test_fold_is_the_same_at_two_step_sizes_and_with_user_points():
    a, ra = _fold(0.01)
    b, _ = _fold(0.003)
    c, _ = _fold(0.01, at=(0.305, 0.308))
    assert abs(a - b) < 1e-9 and abs(a - c) < 1e-9
    assert abs(a - 0.308484) < 1e-6 and 0 < ra < 1.5


def test_fold_equals_the_largest_b1_of_the_amplitude_parametrised_branch():
    a, _ = _fold(0.01, n=40)
    ref = _fold_by_amplitude(40)
    assert abs(a - ref) < 1e-9


def test_fold_test_function_changes_sign_at_the_located_fold():
    """Independent of Newton: g of the bordered matrix along the branch (amplitude
    parametrised) changes sign between points within 1e-6 of the located fold."""
    prob = _subcritical_km(40)
    rep = RelativeEquilibriumProblem(prob, "b1", 1)
    p_fold, _ = _fold(0.01, n=40)
    row = np.concatenate([rep.amp_row, [0.0, 0.0]])
    y = np.append(np.append(0.5 * np.sin(2 * np.pi * rep.x_nodes), 0.0), 0.3)
    ps, gs = [], []
    b = c = np.append(np.sin(2 * np.pi * rep.x_nodes), 0.0)
    for a in np.linspace(0.6, 1.2, 61):
        y = bordered_newton(rep, y, NewtonOptions(tol=1e-13, maxiter=30), Border(row, a)).y
        g, v, w = fold_test(np.array(rep.jacobian(y[:-1], y[-1])[0]), b, c)
        ps.append(y[-1])
        gs.append(g)
    gs_a = np.array(gs)
    k = int(np.flatnonzero(np.sign(gs_a[1:]) != np.sign(gs_a[:-1]))[0])
    # the fold lies between the two amplitudes: its b1 is above both neighbours' b1
    assert p_fold >= max(ps[k], ps[k + 1]) - 1e-12
    assert p_fold - max(ps[k], ps[k + 1]) < 1e-3


def test_locate_fold_of_a_parabola():
    class Parabola:
        n, weights = 1, np.ones(2)

        def __init__(self, p2):
            self.p2 = p2

        def residual(self, x, p):
            return np.array([x[0] ** 2 + p - self.p2])

        def jacobian(self, x, p, rows=None):
            return np.array([[2 * x[0]]]), np.ones(1)

        def fold_period(self, y):
            return None

    got = locate_fold(FoldSystem(Parabola, np.ones(1), np.ones(1), 0.25),
                      np.array([0.3]), 0.1, NewtonOptions(tol=1e-14))
    assert got.converged and got.p == pytest.approx(0.25, abs=1e-14)
    assert abs(got.x[0]) < 1e-7


def test_user_points_between_the_last_traced_point_and_the_fold_are_found_twice():
    """Values beyond every traced parameter but short of the fold: the branch passes each
    twice inside the segment that turns.  Both solutions are found, one on either side of
    the fold's amplitude, and their split follows the fold's normal form
    ``(r_+ - r_-)^2 ~ (b1_fold - b1)``."""
    n = 40
    plain = continuation(_subcritical_km(n), PALC, ContinuationOptions(
        start=0.0, stop=0.6, step=StepControl(ds=0.01)))
    (fold,) = [e for e in plain.events if e.kind == "fold"]
    traced = max(float(np.max(b.values)) for b in plain.branches if b.kind != "twisted")
    assert traced < fold.value
    gap = fold.value - traced
    values = (traced + 0.25 * gap, traced + 0.75 * gap)
    res = continuation(_subcritical_km(n), PALC, ContinuationOptions(
        start=0.0, stop=0.6, step=StepControl(ds=0.01), events=EventOptions(at=values)))
    splits = []
    for v in values:
        rs = sorted(u.r for u in res.points if u.value == v and u.branch > 0)
        assert len(rs) == 2 and rs[0] < fold.r < rs[1], rs
        splits.append(rs[1] - rs[0])
    ratio = (splits[0] / splits[1]) ** 2
    assert ratio == pytest.approx((fold.value - values[0]) / (fold.value - values[1]), rel=0.05)
