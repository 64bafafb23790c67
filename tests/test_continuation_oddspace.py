"""The reflection's fixed subspace (twistkit.continuation.oddspace): its equations, where
they apply, and one-parameter branches traced on it against the full space."""

from __future__ import annotations

import numpy as np
import pytest

import twistkit as tk
from twistkit.continuation import ContinuationOptions, PseudoArclength, continuation, driver
from twistkit.continuation.oddspace import OddEquations, odd_subspace
from twistkit.continuation.problem import RelativeEquilibriumProblem


def test_odd_subspace_applies_only_to_odd_states_with_commuting_jacobian():
    prob = tk.KuramotoProblem(tk.Params(n=12, q=1, kappa=0.4, b1=0.2, b3=0.1),
                              backend="numpy")
    rep = RelativeEquilibriumProblem(prob, "b1", 1)
    v = 0.2 * np.sin(2 * np.pi * np.arange(1, 13) / 12)
    keep, refl = odd_subspace(rep, rep.reflection, np.append(v, 0.0), 0.2)
    assert np.array_equal(refl[keep] > keep, np.ones(keep.size, bool))
    assert odd_subspace(rep, rep.reflection, np.append(v, 1e-6), 0.2) is None  # c != 0
    assert odd_subspace(rep, rep.reflection, np.append(v + 0.01, 0.0), 0.2) is None
    lagged = RelativeEquilibriumProblem(
        tk.KuramotoProblem(tk.Params(n=12, q=1, kappa=0.4, b1=0.2, b3=0.1, sigma=0.3),
                           backend="numpy"), "b1", 1)
    # sigma != 0: the field does not commute with the reflection, even at an odd state
    assert odd_subspace(lagged, lagged.reflection, np.append(v, 0.0), 0.2) is None


@pytest.fixture
def traced_odd(monkeypatch):
    """For each bifurcating branch traced, whether it was traced on the subspace."""
    used: list[bool] = []
    inner = driver._trace_odd

    def spy(*args):
        got = inner(*args)
        used.append(got is not None)
        return got

    monkeypatch.setattr(driver, "_trace_odd", spy)
    return used


@pytest.mark.parametrize("prob", [
    tk.KuramotoProblem(tk.Params(n=60, q=1, kappa=0.4), backend="numpy"),
    tk.KuramotoProblem(tk.Params(n=48, q=1, kappa=0.4, b3=0.4), backend="numpy"),
    tk.ContinuumProblem(tk.Params(q=1, kappa=0.4), modes=64),
    tk.KuramotoProblem(tk.Params(n=60, q=2, kappa=0.4, b3=0.5), backend="numpy"),
    tk.KuramotoProblem(tk.Params(n=60, q=3, kappa=0.3), backend="numpy"),
    tk.ContinuumProblem(tk.Params(q=2, kappa=0.4, b3=0.5), modes=64),
], ids=["km", "km-b3", "cl", "km-q2", "km-q3", "cl-q2"])
def test_branches_traced_on_the_subspace_are_those_of_the_full_space(monkeypatch, traced_odd,
                                                                      prob):
    """The bifurcating branch (odd under the reflection at sigma = 0) traced on the
    reflection's fixed subspace (for q >= 2 also folded to one period of its shift
    symmetry) has the points, events and stability of the same branch traced in the full
    space (there on the Bloch fold alone), to rounding."""
    opts = ContinuationOptions(start=0.0, stop=0.6)
    odd = continuation(prob, PseudoArclength(), opts)
    monkeypatch.setattr(driver, "_trace_odd", lambda *args: None)
    full = continuation(prob, PseudoArclength(), opts)
    assert any(traced_odd)
    assert [len(b) for b in odd.branches] == [len(b) for b in full.branches]
    for a, b in zip(odd.branches, full.branches, strict=True):
        assert np.max(np.abs(a.values - b.values)) < 1e-10
        assert np.max(np.abs(a.states - b.states)) < 1e-9
        assert np.array_equal(a.stable, b.stable)
    assert [e.kind for e in odd.events] == [e.kind for e in full.events]
    for a, b in zip(odd.events, full.events, strict=True):
        assert abs(a.value - b.value) < 1e-9


@pytest.mark.parametrize("q, period", [(1, None), (2, 12), (3, 8)])
def test_odd_equations_on_one_period_differentiate_their_residual(q, period):
    """The Jacobian of the equations on the odd states (tiled from one period where the
    state has the shift symmetry) is the derivative of their residual, and their full
    states are odd and periodic."""
    n = 24
    prob = tk.KuramotoProblem(tk.Params(n=n, q=q, kappa=0.4, b1=0.3, b3=0.2),
                              backend="numpy")
    rep = RelativeEquilibriumProblem(prob, "b1", q)
    refl = rep._refl
    m = n if period is None else period
    idx = np.arange(m)
    keep = idx[idx < refl[:m] % m]
    eq = OddEquations(rep, keep, refl, n + 1, period)
    a = 0.3 * np.sin(2 * np.pi * q * (keep + 1) / n)
    v = eq.full(a)[:n]
    assert np.max(np.abs(v[refl] + v)) == 0 and np.array_equal(np.roll(v, m), v)
    jac, gp = eq.jacobian(a, 0.3)
    h = 1e-6
    fd = np.column_stack([(eq.residual(a + h * e, 0.3) - eq.residual(a - h * e, 0.3)) / (2 * h)
                          for e in np.eye(keep.size)])
    assert jac.shape == (keep.size, keep.size)
    assert np.max(np.abs(jac - fd)) < 1e-8
    assert np.max(np.abs(gp + a)) < 1e-14  # dG/db1 = -v
    # the residual is all of G there: the rows left out are images of those kept
    full = np.asarray(rep.residual(eq.full(a), 0.3))
    assert np.max(np.abs(full[:n][refl] + full[:n])) < 1e-13 and abs(full[n]) < 1e-13
    assert np.max(np.abs(np.roll(full[:n], m) - full[:n])) < 1e-13
