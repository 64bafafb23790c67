"""The solver door: one registry for ODE, SDE and DDE solvers, one chooser, a batched
stepper, private kernels, no import cycles and no side effects at import."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import twistkit as tk
from twistkit.errors import ParameterError
from twistkit.models.perturbations import Perturbations, PerturbedProblem
from twistkit.solve import (
    DEFAULTS,
    METHODS,
    BatchStepper,
    DDESolver,
    Dop853Solver,
    FunctionProblem,
    ScipySolver,
    SDESolver,
    Solver,
    SolverKind,
    StepControl,
    integrate,
    select_solver,
)

ROOT = Path(__file__).resolve().parents[1]
SOLVE = ROOT / "src" / "twistkit" / "solve"
P = tk.Params(n=24, q=1, kappa=0.25, sigma=0.3, b1=0.5, b3=0.2)
ST = tk.RunSettings(t_end=10, save_every=1)


# ------------------------------------------------------------------ registry and chooser
def test_registry_holds_every_kind_of_solver():
    kinds = {name: s.kind for name, s in METHODS.items()}
    assert all(isinstance(s, Solver) for s in METHODS.values())
    assert kinds["DOP853"] is SolverKind.ODE and kinds["dop853-numba"] is SolverKind.ODE
    assert {k for k, v in kinds.items() if v is SolverKind.SDE} >= {"sde-sra1", "sde-heun",
                                                                  "sde-euler"}
    assert kinds["dde-rk45"] is SolverKind.DDE
    assert isinstance(METHODS[DEFAULTS[SolverKind.SDE]], SDESolver)
    assert isinstance(METHODS[DEFAULTS[SolverKind.DDE]], DDESolver)
    # only the ODE solvers are run settings' methods
    with pytest.raises(ParameterError, match="method"):
        tk.RunSettings(method="dde-rk45")


def test_chooser_picks_the_solver_from_problem_and_settings():
    prob = tk.KuramotoProblem(P)
    sde = select_solver(prob, ST, Perturbations(noise=0.01, dt=0.05))
    assert isinstance(sde, SDESolver) and (sde.noise, sde.dt, sde.scheme) == (0.01, 0.05, "sra1")
    dde = select_solver(prob, ST, Perturbations(delay=0.7))
    assert isinstance(dde, DDESolver) and dde.delay == 0.7
    assert select_solver(prob, ST, Perturbations(noise=0.01, delay=0.7)).kind is SolverKind.SDE
    assert isinstance(select_solver(prob, ST.replace(method="RK45")), ScipySolver)
    if "dop853-numba" in tk.RunSettings().method:
        assert isinstance(select_solver(prob, ST), Dop853Solver)
        # a problem without a compiled kernel goes to SciPy's DOP853, saying why
        perturbed = PerturbedProblem(prob, mask=np.arange(24) % 2 == 0)
        fallback = select_solver(perturbed, ST)
        assert fallback.name == "DOP853"
        sol = fallback.solve(perturbed, np.full(24, 0.1), np.array([0.0, 1.0]), ST)
        assert "no compiled kernel" in sol.extra["fallback"]
    # the registered solvers are never changed by configuring a run
    assert METHODS["sde-sra1"].noise == 0.0 and METHODS["dde-rk45"].delay == 0.0


def test_solvers_follow_the_contract_and_never_raise_on_failure():
    prob = tk.KuramotoProblem(P)
    y0 = np.full(24, 0.1)
    t = np.linspace(0.0, 2.0, 3)
    for pert in (None, Perturbations(noise=1e-4, dt=0.01), Perturbations(delay=0.5)):
        sol = select_solver(prob, ST, pert).solve(prob, y0, t, ST)
        assert sol.success and sol.t.tolist() == t.tolist() and sol.y.shape == (3, 24)
    blow = FunctionProblem(lambda t, y: y**3, 2)
    sol = integrate(blow, np.full(2, 2.0), np.array([0.0, 10.0]), ST.replace(method="DOP853"))
    assert not sol.success and sol.status.message and "\n" not in sol.message


# ------------------------------------------------------------------ batched stepper
def test_batched_stepper_matches_the_plain_integrator():
    pytest.importorskip("numba")
    prob = tk.KuramotoProblem(P, backend="numpy")
    step = StepControl(rtol=1e-9, atol=1e-11)
    y0 = np.stack([0.3 * prob.initial_deviation(s) for s in range(3)])
    stepper = BatchStepper(prob, step, threads=2)
    state = stepper.init(y0)
    settings = tk.RunSettings(t_end=8, rtol=1e-9, atol=1e-11, method="dop853-numba")
    ref = [y.copy() for y in y0]
    for t0, t1 in ((0.0, 3.0), (3.0, 8.0)):
        state = stepper.advance(state, t1)
        ref = [integrate(prob, y, np.array([t0, t1]), settings).y[-1] for y in ref]
        assert state.t.tolist() == [t1] * 3 and state.active.all()
        np.testing.assert_allclose(state.y, np.stack(ref), rtol=0, atol=1e-12)
    f = stepper.derivative(state)
    np.testing.assert_allclose(f, prob.rhs(0.0, state.y), rtol=0, atol=1e-12)
    # one member only; the others keep their states
    later = stepper.advance(state, 9.0, members=[1])
    assert later.t.tolist() == [8.0, 9.0, 8.0] and np.array_equal(later.y[0], state.y[0])
    with pytest.raises(ParameterError):
        BatchStepper(FunctionProblem(lambda t, y: -y, 3))


# ------------------------------------------------------------------ architecture
def _private_solver_modules() -> set[str]:
    return {".".join(("twistkit", *p.relative_to(SOLVE.parent).with_suffix("").parts))
            for p in SOLVE.rglob("_*.py") if p.name != "__init__.py"}


def test_private_solver_modules_are_forbidden_outside_solve():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    (contract,) = [c for c in config["tool"]["importlinter"]["contracts"]
                   if c.get("id") == "private-solver-modules"]
    assert contract["type"] == "forbidden"
    assert _private_solver_modules() <= set(contract["forbidden_modules"])
    tops = {p.stem for p in (SOLVE.parent).iterdir()
            if p.stem not in ("solve", "__init__", "__main__", "__pycache__")
            and (p.is_dir() or p.suffix == ".py")}
    assert {f"twistkit.{t}" for t in tops} <= set(contract["source_modules"])
    lint = Path(sys.executable).parent / "lint-imports"
    if not lint.exists():
        pytest.skip("import-linter is not installed")
    run = subprocess.run([str(lint), "--contract", "private-solver-modules"], cwd=ROOT,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout + run.stderr


@pytest.mark.parametrize("module", ["twistkit.solve.kernels._numba", "twistkit.solve",
                                    "twistkit.solve.kernels.numba_backend"])
def test_importing_the_kernels_changes_no_environment_variable(module):
    pytest.importorskip("numba")
    code = ("import json, os; before = dict(os.environ); import importlib; "
            f"importlib.import_module({module!r}); after = dict(os.environ); "
            "print(json.dumps(sorted(set(after.items()) ^ set(before.items()))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT, timeout=300).stdout
    assert json.loads(out) == []


def test_the_chosen_solver_checks_output_times_before_a_run():
    """SDE output times off the step grid are refused by the solver itself, before any run;
    the DDE solver validates its options; the adaptive ODE solvers accept any times."""
    import twistkit as tk
    from twistkit.errors import ParameterError
    from twistkit.models.perturbations import Perturbations
    from twistkit.solve.integrate import solver_for

    st = tk.RunSettings(t_end=1.0, save_every=0.1)
    sde = solver_for(st, Perturbations(noise=1e-4, dt=0.03))
    with pytest.raises(ParameterError) as err:
        sde.check(np.linspace(0.0, 1.0, 11), st)
    assert err.value.name == "dt"
    solver_for(st, Perturbations(noise=1e-4, dt=0.05)).check(np.linspace(0.0, 1.0, 11), st)
    with pytest.raises(ParameterError):
        solver_for(st, Perturbations(delay=0.5)).check(np.array([0.0, 0.0]), st)
    solver_for(st).check(np.array([0.0, 0.3, 1.0]), st)
