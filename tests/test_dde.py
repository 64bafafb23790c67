"""The delayed-feedback DDE solver against exact solutions and the Lambert-W theory."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import twistkit as tk
from _ode import ode
from twistkit.errors import ParameterError
from twistkit.solve.dde import DDEOptions, DelayedFeedback, coupling_part, solve_dde
from twistkit.theory import robustness as R

A, B, TAU = -0.7, 1.3, 0.8


def exact_linear(t: float) -> float:
    """Method of steps for ``y' = A y - B y(t - TAU)``, ``y = 1`` for ``t <= 0``, on [0, 2 TAU].

    ``[0, TAU]``: ``y = C e^{At} + B/A``, ``C = 1 - B/A``.  ``[TAU, 2 TAU]``: with
    ``y = e^{At} u``, ``u' = -B C e^{-A TAU} - (B^2/A) e^{-At}``, continuous at ``TAU``.
    """
    c = 1 - B / A
    if t <= TAU:
        return c * math.exp(A * t) + B / A
    k = c + (B / A - B * B / A / A) * math.exp(-A * TAU) + B * c * TAU * math.exp(-A * TAU)
    return -B * c * math.exp(-A * TAU) * t * math.exp(A * t) + B * B / A / A + k * math.exp(A * t)


def scalar(a=A, b=B, b3=0.0):
    return DelayedFeedback(lambda t, y: a * y, b, b3)


@pytest.mark.parametrize("bad", [dict(tau=0.0), dict(tau=-1.0), dict(t_end=0.0),
                                 dict(save_every=20.0), dict(rtol=2.0), dict(atol=0.0),
                                 dict(max_step=0.0), dict(breakpoints=-1),
                                 dict(tau=float("inf"))])
def test_options_reject_bad_values(bad):
    with pytest.raises(ParameterError) as err:
        DDEOptions(**(dict(tau=1.0, t_end=10.0) | bad))
    assert "\n" not in str(err.value)


def test_linear_scalar_matches_method_of_steps_solution():
    errs = []
    for rtol in (1e-6, 1e-8, 1e-10):
        o = DDEOptions(tau=TAU, t_end=2 * TAU, save_every=0.05, rtol=rtol, atol=rtol * 1e-2)
        sol = solve_dde(scalar(), np.ones(1), o)
        assert sol.success
        errs.append(max(abs(y - exact_linear(t)) for t, y in zip(sol.t, sol.y[:, 0],
                                                                   strict=True)))
    assert errs[2] < 1e-9
    assert errs[0] > errs[1] > errs[2]


def test_cubic_feedback_on_first_interval():
    """On [0, tau] the lag is the constant history: ``y' = a y - b1 y0 - b3 y0^3``."""
    a, b1, b3, y0 = -0.5, 0.8, 2.0, 0.6
    o = DDEOptions(tau=1.0, t_end=1.0, save_every=0.25, rtol=1e-11, atol=1e-13)
    sol = solve_dde(scalar(a, b1, b3), np.array([y0]), o)
    c = (b1 * y0 + b3 * y0**3) / a
    ex = (y0 - c) * np.exp(a * sol.t) + c
    assert np.abs(sol.y[:, 0] - ex).max() < 1e-10


def test_scalar_decay_rate_is_the_rightmost_root():
    a, b, tau = -0.2, 0.9, 1.2
    lam = R.delay_roots(np.array([a + 0j]), b, tau).ravel()
    lam0 = lam[np.argmax(lam.real)]
    o = DDEOptions(tau=tau, t_end=60.0, save_every=0.05, rtol=1e-10, atol=1e-14)
    sol = solve_dde(scalar(a, b), np.ones(1), o)
    # a real oscillating solution ~ r e^{Re lam t} cos(...): compare successive maxima
    y = np.abs(sol.y[:, 0])
    t = sol.t
    peaks = [i for i in range(1, len(y) - 1) if y[i] >= y[i - 1] and y[i] > y[i + 1]]
    tp, yp = t[peaks], y[peaks]
    sel = tp > 20
    rate = np.polyfit(tp[sel], np.log(yp[sel]), 1)[0]
    assert rate == pytest.approx(lam0.real, abs=2e-3)


@pytest.mark.parametrize("factor", [0.6, 1.15])
def test_km_mode_growth_rate_is_the_rightmost_root(factor):
    """A small perturbation in one Fourier mode grows/decays at that mode's root (sigma != 0)."""
    p = tk.Params(n=32, q=1, kappa=0.3, sigma=0.4, b1=0.5)
    a = R.twisted_spectrum(p, b1=0.0)
    th = R.critical_delay(a, p.b1)
    tau = factor * th.tau_c
    m = th.mode
    roots = R.delay_roots(a[m:m + 1], p.b1, tau).ravel()
    lam = roots[np.argmax(roots.real)]
    k = np.arange(p.n)
    v0 = 1e-7 * np.cos(2 * np.pi * m * k / p.n)
    o = DDEOptions(tau=tau, t_end=40.0, save_every=0.5, rtol=1e-10, atol=1e-16)
    sol = solve_dde(tk.KuramotoProblem(p), v0, o)
    assert sol.success
    amp = np.fft.fft(sol.y, axis=1)[:, m]  # complex amplitude of mode m
    sel = sol.t >= 20
    rate = np.polyfit(sol.t[sel], np.log(np.abs(amp[sel])), 1)[0]
    freq = np.polyfit(sol.t[sel], np.unwrap(np.angle(amp[sel])), 1)[0]
    assert rate == pytest.approx(lam.real, abs=2e-3)
    assert freq == pytest.approx(lam.imag, abs=2e-3)
    assert (rate > 0) == (factor > 1)


def test_acceptance_n1000_below_and_above_critical_delay():
    """Below tau_c with decay rate 0.1: max deviation <= 1e-6 by t = 300; above: no decay."""
    p = tk.Params(n=1000, q=1, kappa=0.3, sigma=0.3, b1=0.5)
    a = R.twisted_spectrum(p, b1=0.0)
    tc = R.critical_delay(a, p.b1).tau_c
    tau_below = brentq(lambda t: R.delay_abscissa(a, p.b1, t) + 0.1, 0.2 * tc, tc)
    assert R.delay_abscissa(a, p.b1, tau_below) == pytest.approx(-0.1, abs=1e-9)
    v0 = 1e-3 * np.random.default_rng(0).standard_normal(p.n)
    prob = tk.KuramotoProblem(p)
    below = solve_dde(prob, v0, DDEOptions(tau=tau_below, t_end=300.0, save_every=10.0))
    above = solve_dde(prob, v0, DDEOptions(tau=1.1 * tc, t_end=300.0, save_every=10.0))
    assert below.success and above.success
    assert np.abs(below.y[-1]).max() <= 1e-6
    dev = np.abs(above.y).max(axis=1)
    assert dev[-1] > 1e-4 and dev[-1] > dev[above.t == 200.0][0]  # grows, no convergence


def test_small_delay_approaches_the_ode():
    p = tk.Params(n=20, q=1, kappa=0.3, sigma=0.2, b1=0.6, b3=0.5)
    prob = tk.KuramotoProblem(p)
    v0 = 0.3 * np.random.default_rng(1).standard_normal(20)
    ref = ode(prob.rhs, v0, np.array([0.0, 3.0]), rtol=1e-11, atol=1e-13).y[-1]
    diffs = []
    for tau in (1e-2, 5e-3):
        o = DDEOptions(tau=tau, t_end=3.0, save_every=3.0, rtol=1e-10, atol=1e-12)
        diffs.append(np.abs(solve_dde(prob, v0, o).y[-1] - ref).max())
    assert 1.7 < diffs[0] / diffs[1] < 2.3  # first order in tau


def test_coupling_part_keeps_the_target_and_backend():
    p = tk.Params(n=30, q=1, kappa=0.3, sigma=0.4, b1=0.7, b3=0.2)
    prob = tk.KuramotoProblem(p)
    parts = coupling_part(prob)
    assert (parts.b1, parts.b3) == (0.7, 0.2)
    v = 0.1 * np.random.default_rng(2).standard_normal(30)
    # coupling + instantaneous feedback = the problem's own rhs
    inst = parts.coupling_rhs(0.0, v) - 0.7 * v - 0.2 * v**3
    assert np.abs(inst - prob.rhs(0.0, v)).max() < 1e-14
    cl = tk.ContinuumProblem(p, modes=64)
    cparts = coupling_part(cl)
    assert np.abs(cparts.coupling_rhs(0.0, v[:1].repeat(64)) - 0.7 * v[0] - 0.2 * v[0] ** 3
                  - cl.rhs(0.0, v[:1].repeat(64))).max() < 1e-13
    sol = solve_dde(cl, 0.01 * np.cos(2 * np.pi * np.arange(64) / 64),
                    DDEOptions(tau=0.3, t_end=5.0))
    assert sol.success and np.abs(sol.y[-1]).max() < 0.01
    with pytest.raises(TypeError):
        coupling_part(object())


def test_blow_up_stops_with_a_status_not_memory():
    """Delayed cubic feedback from deviations ~ pi blows up: bounded history, DIVERGED."""
    p = tk.Params(n=20, q=2, kappa=0.4, b1=0.55, b3=0.5)
    prob = tk.KuramotoProblem(p)
    o = DDEOptions(tau=0.92, t_end=50.0, max_history_mb=1.0)
    sol = solve_dde(prob, prob.initial_deviation(0), o)
    assert not sol.success
    assert sol.status.name == "DIVERGED"
    assert "\n" not in sol.message


def test_forcing_gives_the_linear_response_under_delay():
    """The delay does not move an equilibrium: v* = -J^{-1} delta_omega also with tau > 0."""
    p = tk.Params(n=40, q=1, kappa=0.3, sigma=0.3, b1=0.5)
    dw = R.frequency_offsets(40, 1e-5, seed=4)
    v_lin = R.linear_response(R.twisted_spectrum(p), dw)
    o = DDEOptions(tau=0.5, t_end=120.0, save_every=60.0, rtol=1e-9, atol=1e-14)
    sol = solve_dde(tk.KuramotoProblem(p), np.zeros(40), o, forcing=dw)
    assert np.abs(sol.y[-1] - v_lin).max() < 1e-3 * np.abs(v_lin).max()
    with pytest.raises(ParameterError):
        solve_dde(tk.KuramotoProblem(p), np.zeros(40), o, forcing=dw[:3])


def test_output_times_and_steps_never_exceed_the_delay():
    o = DDEOptions(tau=0.3, t_end=2.0, save_every=0.7, rtol=1e-6, atol=1e-9)
    sol = solve_dde(scalar(-0.1, 0.2), np.ones(1), o)
    assert np.allclose(sol.t, [0.0, 0.7, 1.4, 2.0])
    # at least t_end / tau steps: a step is never longer than the delay
    assert sol.nsteps >= math.ceil(2.0 / 0.3)


def test_step_limit_stops_with_max_steps_status():
    prob = DelayedFeedback(lambda t, y: -y, 0.5, 0.0)
    sol = solve_dde(prob, np.ones(1), DDEOptions(tau=0.5, t_end=100.0, rtol=1e-12, atol=1e-14,
                                                max_steps=250))
    assert sol.status is tk.Status.MAX_STEPS
    assert "max_steps = 250" in sol.message
    assert sol.nsteps < 250 and sol.t[-1] < 100.0


def test_delay_needing_more_steps_than_the_limit_is_refused():
    with pytest.raises(ParameterError) as e:
        DDEOptions(tau=1e-6, t_end=1e6, max_steps=1000)
    assert e.value.name == "tau"
    from twistkit.models.perturbations import Perturbations
    from twistkit.solve.dde import DDESolver

    solver = DDESolver().configure(Perturbations(delay=1e-6))
    settings = tk.RunSettings(t_end=1e6, save_every=1e5, max_steps=1000)
    with pytest.raises(ParameterError) as e:
        solver.check(settings.t_eval(), settings)
    assert e.value.name == "delay" and "1e+12 steps" in str(e.value)
