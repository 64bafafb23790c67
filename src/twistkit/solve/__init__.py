"""The solvers: one door for every kind of equation.

:func:`integrate` and :func:`select_solver` (:mod:`twistkit.solve.integrate`) pick a solver
object from the registry :data:`METHODS` by the problem and the run settings; the solver
contract is :class:`Solver` (:mod:`twistkit.solve.solver`); every run ends in a
:class:`Solution` with a :class:`Status`.  The ODE solvers are in :mod:`twistkit.solve.ode`,
the SDE and DDE solvers in :mod:`twistkit.solve.sde` and :mod:`twistkit.solve.dde`, the
batched stepper in :mod:`twistkit.solve.stepper`, the option objects in
:mod:`twistkit.solve.options`, and the compiled kernels in :mod:`twistkit.solve.kernels`
(its ``_`` modules are private to this package).  This package only re-exports.
"""

from __future__ import annotations

from twistkit.solve.dde import DDEOptions, DDESolver, DelayedFeedback, solve_dde
from twistkit.solve.forms import FunctionProblem
from twistkit.solve.integrate import DEFAULTS, METHODS, integrate, register_method, select_solver
from twistkit.solve.ode import CallableSolver, Dop853Solver, ScipySolver
from twistkit.solve.options import BuildPolicy, ComputeOptions, OutputOptions, StepControl
from twistkit.solve.sde import SDEOptions, SDESolver, noise_seed, solve_sde
from twistkit.solve.solution import Solution, Status
from twistkit.solve.solver import Integrable, Solver, SolverKind
from twistkit.solve.stepper import BatchStepper, StepperState

__all__ = [
    "Solution", "Status", "Solver", "SolverKind", "Integrable", "METHODS", "DEFAULTS",
    "register_method", "select_solver", "integrate", "FunctionProblem", "ScipySolver",
    "Dop853Solver", "CallableSolver", "SDESolver", "SDEOptions", "solve_sde", "noise_seed",
    "DDESolver", "DDEOptions", "DelayedFeedback", "solve_dde", "BatchStepper", "StepperState",
    "StepControl", "OutputOptions", "ComputeOptions", "BuildPolicy",
]
