import math

import numpy as np
import pytest

from _ode import ode
from twistkit.errors import ParameterError
from twistkit.experiments.simulate import SimulationError, simulate
from twistkit.params import Params, RunSettings
from twistkit.solve.integrate import METHODS, Status, register_method


def test_linear_decay_is_accurate_at_tight_tolerance():
    lam = np.array([-0.05, -0.5, -1.3])
    t = np.linspace(0, 50, 11)
    sol = ode(lambda t, y: lam * y, np.ones(3), t, rtol=1e-12, atol=1e-14)
    assert sol.status is Status.SUCCESS and sol.success
    np.testing.assert_allclose(sol.y, np.exp(np.outer(t, lam)), rtol=0, atol=1e-11)
    assert sol.nfev > 0 and sol.wall_s >= 0 and sol.method == "DOP853"


def test_dop853_convergence_order():
    """Global error of DOP853 scales like tol^(8/9)... measured as error vs nfev ~ nfev^-8."""
    f = lambda t, y: np.array([y[1], -y[0]])  # noqa: E731
    t = np.array([0.0, 20.0])
    errs, nfevs = [], []
    for tol in (1e-6, 1e-8, 1e-10):
        sol = ode(f, np.array([1.0, 0.0]), t, rtol=tol, atol=tol)
        errs.append(abs(sol.y[-1, 0] - math.cos(20.0)))
        nfevs.append(sol.nfev)
    order = -np.polyfit(np.log(nfevs), np.log(errs), 1)[0]
    assert order > 6.5, order


def test_nonfinite_state_is_reported_not_raised():
    sol = ode(lambda t, y: y**2, np.array([1.0]), np.array([0.0, 2.0]))
    assert sol.status in (Status.NONFINITE, Status.SOLVER_FAILED)
    assert not sol.success
    assert "t =" in sol.message


def test_simulation_failure_names_the_run():
    p = Params(n=20, q=1, kappa=0.3, b1=0.1, b3=1e308)
    with pytest.raises(SimulationError) as err:
        simulate(p, RunSettings(t_end=10, save_every=1))
    msg = str(err.value)
    assert "n=20" in msg and "b3=1e+308" in msg and "\n" not in msg
    res = simulate(p, RunSettings(t_end=10, save_every=1), raise_on_failure=False)
    assert res.solution.status is not Status.SUCCESS
    assert res.summary()["status"] in ("nonfinite", "solver_failed")


def test_method_registry():
    assert "DOP853" in METHODS
    register_method("DOP853-alias", METHODS["DOP853"])
    try:
        sol = ode(lambda t, y: -y, np.ones(2), np.array([0.0, 1.0]), method="DOP853-alias")
        assert sol.success
    finally:
        del METHODS["DOP853-alias"]
    with pytest.raises(ParameterError, match="method"):
        ode(lambda t, y: -y, np.ones(2), np.array([0.0, 1.0]), method="nope")


def test_implicit_method_refused_when_its_dense_jacobian_cannot_fit() -> None:
    """Radau, BDF and LSODA hold a dense n x n Jacobian: a size whose matrices exceed the
    memory is refused before the run, naming n; a small size runs."""
    import twistkit as tk
    from twistkit.solve.integrate import integrate as run

    big = tk.KuramotoProblem(tk.Params(n=200_000, q=1, kappa=0.2, b1=0.3))
    for method in ("Radau", "BDF", "LSODA"):
        with pytest.raises(ParameterError, match=r"n = 200000 .*dense Jacobian"):
            run(big, np.zeros(200_000), np.array([0.0, 1.0]), tk.RunSettings(t_end=1,
                                                                             method=method))
    small = tk.KuramotoProblem(tk.Params(n=20, q=1, kappa=0.2, b1=0.5))
    sol = run(small, np.full(20, 0.1), np.array([0.0, 2.0]), tk.RunSettings(t_end=2,
                                                                            method="Radau"))
    assert sol.success
