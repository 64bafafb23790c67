"""Divergence as a status: ``diverged`` (the deviation left the bound, or the step size
collapsed while it grew) apart from ``solver_failed`` (a numerical failure, bounded)."""

from __future__ import annotations

import numpy as np

import twistkit as tk
from twistkit.cli import main
from twistkit.models.perturbations import Perturbations
from twistkit.solve.dde import _collapse
from twistkit.solve.forms import FunctionProblem
from twistkit.solve.integrate import integrate
from twistkit.solve.sde import DIVERGED_BOUND, SDEOptions, solve_sde
from twistkit.solve.solution import Solution, Status, mark_divergence

DELAYED = tk.Params(n=20, q=1, kappa=0.4, b1=0.8, b3=0.5)


def _delayed(init: str, tau: float = 1.2):
    spec = tk.ModelSpec(perturbations=Perturbations(delay=tau), init=init)
    return tk.simulate(DELAYED, tk.RunSettings(t_end=40, save_every=2), spec,
                       raise_on_failure=False).solution


def test_delayed_cubic_feedback_from_a_wide_start_diverges_with_advice():
    sol = _delayed("paper")
    assert sol.status is Status.DIVERGED
    assert "gaussian:1e-3" in sol.message and "b3" in sol.message and "tau" in sol.message
    assert "grew" in sol.message


def test_the_same_delay_from_near_the_target_converges():
    sol = _delayed("gaussian:1e-3")
    assert sol.status is Status.SUCCESS
    assert np.abs(sol.y[-1]).max() < 1e-6


def test_a_bounded_numerical_failure_stays_solver_failed():
    t, y = np.array([0.0, 1.0]), np.array([[1.0, -1.0], [2.0, 0.5]])
    sol = Solution(t, y, Status.SOLVER_FAILED, "step size too small", method="m")
    assert mark_divergence(sol, y[0]).status is Status.SOLVER_FAILED
    assert _collapse(np.array([2.0, 1.0]), 1.0, 1.0, "collapsed")[0] is Status.SOLVER_FAILED
    assert _collapse(np.array([200.0, 1.0]), 1.0, 1.0, "collapsed")[0] is Status.DIVERGED


def test_an_ode_run_that_leaves_the_bound_is_diverged():
    sol = integrate(FunctionProblem(lambda t, y: y, 1), np.ones(1), np.array([0.0, 10.0, 20.0]))
    assert sol.status is Status.DIVERGED
    assert len(sol.t) == 2  # the outputs within the bound
    assert np.all(np.abs(sol.y) <= DIVERGED_BOUND)


def test_fixed_step_sde_leaving_the_bound_is_diverged_not_success():
    grow = FunctionProblem(lambda t, y: 2.0 * y, 3)
    sol = solve_sde(grow, np.ones(3), SDEOptions(t_end=10.0, dt=0.01, D=0.0, seed=0))
    assert sol.status is Status.DIVERGED
    assert "grew" in sol.message and np.all(np.abs(sol.y) <= DIVERGED_BOUND)


def test_sweep_prints_the_status_summary_and_strict_exits_1(tmp_path, capsys):
    args = ["sweep", "--n", "20", "--q", "1", "--kappa", "0.4", "--b1", "0.8", "--b3", "0.5",
            "--t-end", "20", "--t-max", "40", "--grid", "delay=0.1,1.2", "--workers", "1",
            "--out", str(tmp_path / "d.sweep")]
    assert main(args) == 0
    err = capsys.readouterr().err
    assert "2 points: " in err and "diverged" in err
    assert main([*args, "--strict"]) == 1
    assert main([*args[:-2], "--out", str(tmp_path / "near.sweep"), "--init", "gaussian:1e-3",
                 "--strict"]) == 0
    assert "2 points: 2 success" in capsys.readouterr().err
