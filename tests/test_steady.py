"""Tests of twistkit.experiments.steady: chunked continuation to a stationary summary."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twistkit import ModelSpec, Params, RunSettings, simulate
from twistkit.errors import ParameterError
from twistkit.experiments.steady import SteadyOptions, run_to_steady_state

CL = dict(model=ModelSpec("cl", modes=32))


def steady(params, settings, *, model=None, **options):
    """run_to_steady_state with its SteadyOptions given as keywords."""
    return run_to_steady_state(params, settings, SteadyOptions(**options), model)


def test_continuation_matches_one_integration():
    # The chunks continue the same trajectory: a single simulate() to the time reached gives
    # the same state up to the integration tolerance (different step sequences).
    p = Params(n=80, q=1, kappa=0.4, b1=0.1, b3=1.0)
    s = RunSettings(t_end=60, rtol=1e-10, atol=1e-12)
    ss = steady(p, s, chunk=20, t_max=200, rtol_r=1e-9, atol_r=1e-12)
    assert ss.t_reached > 60  # at least one continuation chunk ran
    ref = simulate(p, s.replace(t_end=ss.t_reached))
    assert np.max(np.abs(ref.v[-1] - ss.v)) < 1e-6
    assert ss.r == pytest.approx(ref.summary()["r"], rel=1e-6)
    assert ss.t_history[0] == 0 and np.all(np.diff(ss.t_history) > 0)


def test_modulated_state_amplitude_matches_normal_form_cl():
    # kappa = 1/2, sigma = 0: b1q = chi1(q,q) = 1/2 and beta0 = 3 b3 / 4 (bar beta1 = 0);
    # the CL steady state must have r = sqrt((b1q - b1)/beta0) + O(b1q - b1).
    b3, mu = 0.5, 0.01
    p = Params(n=64, q=1, kappa=0.5, sigma=0.0, b1=0.5 - mu, b3=b3)
    ss = steady(p, RunSettings(t_end=200), t_max=5000, rtol_r=1e-5, **CL)
    assert ss.converged and ss.success and not ss.oscillating
    assert ss.r == pytest.approx(math.sqrt(mu / (0.75 * b3)), rel=0.03)


def test_slower_convergence_near_b1q_runs_longer():
    s = RunSettings(t_end=100)
    far = steady(Params(n=64, q=1, kappa=0.5, b1=0.40, b3=0.5), s, t_max=8000,
                              rtol_r=1e-4, **CL)
    near = steady(Params(n=64, q=1, kappa=0.5, b1=0.4975, b3=0.5), s,
                               t_max=8000, rtol_r=1e-4, **CL)
    assert far.converged and near.converged
    assert near.t_reached > 2 * far.t_reached
    # not stopped early: the amplitude is the normal form's, sqrt(mu / beta0)
    assert near.r == pytest.approx(math.sqrt(0.0025 / 0.375), rel=0.02)


def test_t_max_reached_is_reported():
    p = Params(n=64, q=1, kappa=0.5, b1=0.499, b3=0.5)
    ss = steady(p, RunSettings(t_end=50), t_max=50, rtol_r=1e-6, **CL)
    assert not ss.converged and ss.success
    assert ss.t_reached == 50 and "t_max" in ss.message


def test_oscillating_state_period():
    # Theorem thm:4b: psi rotates with period ~ 2 pi / nu_q, nu_q = chi2(q,q) sin(sigma)
    # = sin(sigma)/2 at kappa = 1/2.
    sigma = math.pi / 3
    p = Params(n=64, q=1, kappa=0.5, sigma=sigma, b1=0.24, b3=0.5)
    ss = steady(p, RunSettings(t_end=200), t_max=4000, **CL)
    assert ss.converged and ss.oscillating
    assert ss.rotation_period == pytest.approx(2 * math.pi / (0.5 * math.sin(sigma)), rel=0.03)


def test_twisted_state_converges_to_r_zero():
    p = Params(n=80, q=1, kappa=0.4, b1=0.3, b3=1.0)
    ss = steady(p, RunSettings(t_end=100), atol_r=1e-6)
    assert ss.converged and ss.r < 1e-6 and ss.max_deviation < 1e-5
    assert math.isnan(ss.rotation_period)


@pytest.mark.parametrize(
    "kw, name",
    [({"t_max": 10}, "t_max"), ({"chunk": 2}, "chunk"), ({"rtol_r": 0}, "rtol_r"),
     ({"chunk": 500}, "chunk")],
)
def test_bad_options(kw, name):
    with pytest.raises(ParameterError) as err:
        steady(Params(n=20), RunSettings(t_end=20), **kw)
    assert err.value.name == name
