"""The one solver door: the registry of solvers, the chooser, and :func:`integrate`.

Every solver, ODE, SDE or DDE, is an object of a :class:`~twistkit.solve.solver.Solver`
subclass (the contract is in :mod:`twistkit.solve.solver`) registered by name in
:data:`METHODS` with :func:`register_method`.  :func:`select_solver` picks the solver of a
run from the problem and the run settings: the SDE solver when the run has noise, the DDE
solver when it has a delay, else the ODE solver ``RunSettings.method`` names; then the
solver the problem needs (the compiled DOP853 hands a problem without a kernel to SciPy's).
Experiments call :func:`integrate` (an ODE run) or
:func:`twistkit.experiments.perturbed.integrate_perturbed` (a run with perturbations), never
a solver kind directly.

:func:`integrate` takes a problem, an initial state, the output times and the
:class:`~twistkit.params.RunSettings`; it returns a
:class:`~twistkit.solve.solution.Solution` with the states at the output times, a
:class:`~twistkit.solve.solution.Status` with a readable message, and counters.  It never
raises for a failed integration: batched callers (sweeps) record the status instead;
:func:`twistkit.experiments.simulate.simulate` turns a failure into ``SimulationError``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from twistkit.errors import ParameterError
from twistkit.guards import require_memory
from twistkit.params import RunSettings
from twistkit.registry import SCIPY_METHODS, register_method_name
from twistkit.solve.dde import DDESolver
from twistkit.solve.forms import FunctionProblem
from twistkit.solve.ode import CallableSolver, Dop853Solver, ScipySolver
from twistkit.solve.options import BuildPolicy
from twistkit.solve.scipy_methods import implicit_memory_bytes
from twistkit.solve.sde import SCHEMES, SDESolver
from twistkit.solve.solution import Solution, Status, mark_divergence
from twistkit.solve.solver import Integrable, Progress, Solver, SolverKind

if TYPE_CHECKING:
    from twistkit.models.perturbations import Perturbations

__all__ = ["Status", "Solution", "Solver", "integrate", "METHODS", "DEFAULTS",
           "register_method", "select_solver", "solver_for", "FunctionProblem"]

#: Solvers by name.
METHODS: dict[str, Solver] = {}
"""Solvers by name: every ODE, SDE and DDE solver (:class:`~twistkit.solve.solver.Solver`).

The ODE solvers' names are the valid values of ``RunSettings.method``: SciPy's
``solve_ivp`` methods (``"DOP853"``, the reference, ``"RK45"``, ``"LSODA"``, ...) are always
there; ``"dop853-numba"``, the compiled transcription of SciPy's DOP853 and the default,
when numba imports.  The SDE schemes (``"sde-sra1"``, ``"sde-heun"``, ``"sde-euler"``) and
the DDE solver (``"dde-rk45"``) are chosen by :func:`select_solver` from the run's noise
and delay (:data:`DEFAULTS`).  Each value is called as
``solver(problem, y0, t_eval, settings, progress)`` and returns a
:class:`~twistkit.solve.solution.Solution`; :func:`register_method` adds one.

Examples
--------
>>> "DOP853" in METHODS and "dop853-numba" in METHODS
True
>>> sorted(name for name, s in METHODS.items() if s.kind != "ode")
['dde-rk45', 'sde-euler', 'sde-heun', 'sde-sra1']
>>> import twistkit as tk
>>> tk.RunSettings(method="DOP853").method
'DOP853'
"""

#: The solver :func:`select_solver` takes for a run with noise (SDE) or a delay (DDE).
DEFAULTS: dict[SolverKind, str] = {SolverKind.SDE: "sde-sra1", SolverKind.DDE: "dde-rk45"}


def register_method(name: str, solver: Solver | Callable[..., Solution],
                    available: Callable[[], bool] | None = None) -> None:
    """Add a solver to :data:`METHODS` under ``name``.

    Parameters
    ----------
    name : str
        The registry key; for an ODE solver also a valid ``RunSettings.method``.
    solver : Solver or callable
        A :class:`~twistkit.solve.solver.Solver`, or a function
        ``fn(problem, y0, t_eval, settings, progress) -> Solution`` (an ODE solver,
        :class:`~twistkit.solve.ode.CallableSolver`).
    available : callable, optional
        ``available() -> bool`` (default: the solver's own :meth:`~Solver.available`).

    Examples
    --------
    >>> register_method("DOP853-again", METHODS["DOP853"])
    >>> METHODS["DOP853-again"] is METHODS["DOP853"]
    True
    >>> del METHODS["DOP853-again"]
    """
    obj = solver if isinstance(solver, Solver) else CallableSolver(name, solver)
    METHODS[name] = obj
    if obj.kind is SolverKind.ODE:
        register_method_name(name, available or obj.available)


for _name in SCIPY_METHODS:
    register_method(_name, ScipySolver(_name))
register_method("dop853-numba", Dop853Solver())
for _scheme in SCHEMES:
    register_method(f"sde-{_scheme}", SDESolver(scheme=_scheme))
register_method("dde-rk45", DDESolver())


def _kind(perturbations: Perturbations | None) -> SolverKind:
    """The kind of equation a run with ``perturbations`` integrates (noise before delay)."""
    if perturbations is not None and perturbations.noise > 0:
        return SolverKind.SDE
    if perturbations is not None and perturbations.delay > 0:
        return SolverKind.DDE
    return SolverKind.ODE


def select_solver(problem: Integrable, settings: RunSettings,
                  perturbations: Perturbations | None = None, *,
                  build: BuildPolicy | None = None) -> Solver:
    """The solver of a run of ``problem`` with ``settings`` and ``perturbations``.

    Noise (``perturbations.noise > 0``) takes the SDE solver, else a delay the DDE solver
    (:data:`DEFAULTS`), configured with the perturbations; otherwise the ODE solver
    ``settings.method`` names, with the build policy ``build`` (default: the solver's own).
    The solver then says which one integrates this problem (:meth:`Solver.resolve`).

    Parameters
    ----------
    problem : Integrable
    settings : RunSettings
    perturbations : Perturbations, optional
    build : BuildPolicy, optional

    Returns
    -------
    Solver

    Raises
    ------
    ParameterError
        ``settings.method`` is not a registered ODE solver.

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.models.perturbations import Perturbations
    >>> prob = tk.KuramotoProblem(tk.Params(n=20, kappa=0.2))
    >>> st = tk.RunSettings(t_end=10)
    >>> select_solver(prob, st, Perturbations(noise=0.1)).name
    'sde-sra1'
    >>> select_solver(prob, st, Perturbations(delay=0.5)).kind
    <SolverKind.DDE: 'dde'>
    >>> select_solver(prob, st.replace(method="RK45")).name
    'RK45'
    """
    return solver_for(settings, perturbations, build=build).resolve(problem)


def solver_for(settings: RunSettings, perturbations: Perturbations | None = None, *,
               build: BuildPolicy | None = None) -> Solver:
    """The configured solver of a run with ``settings`` and ``perturbations``, before any
    problem is built (:func:`select_solver` without :meth:`Solver.resolve`): what callers
    use to check a run's options up front (:meth:`Solver.check`).

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.models.perturbations import Perturbations
    >>> solver_for(tk.RunSettings(t_end=10), Perturbations(delay=0.5)).name
    'dde-rk45'
    """
    kind = _kind(perturbations)
    name = settings.method if kind is SolverKind.ODE else DEFAULTS[kind]
    solver = METHODS.get(name)
    if solver is None or solver.kind is not kind:
        odes = sorted(k for k, s in METHODS.items() if s.kind is SolverKind.ODE)
        raise ParameterError("method", name, "one of " + ", ".join(odes), "unknown")
    return solver.configure(perturbations, build)


def integrate(
    problem: Integrable,
    y0: np.ndarray,
    t_eval: np.ndarray,
    settings: RunSettings | None = None,
    *,
    progress: Progress | None = None,
    build: BuildPolicy | None = None,
) -> Solution:
    """Integrate ``problem`` from ``y0`` and return the states at ``t_eval``.

    Parameters
    ----------
    problem : Integrable
        A twistkit model (or a :class:`~twistkit.solve.forms.FunctionProblem`).
    y0 : ndarray
        Initial state at ``t_eval[0]``.
    t_eval : ndarray
        Increasing output times.
    settings : RunSettings, optional
        ``method`` (an ODE solver of :data:`METHODS`), ``rtol``, ``atol`` and ``max_step``
        (default: ``RunSettings()``).
    progress : callable, optional
        Called now and then with the time reached.
    build : BuildPolicy, optional
        Build policy of the compiled DOP853 (default: use and build the native library).

    Returns
    -------
    Solution
        Never raises for a failed integration; see ``Solution.status``.

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> prob = tk.KuramotoProblem(tk.Params(n=100, q=1, kappa=0.3, b1=0.5))
    >>> sol = integrate(prob, 0.1 * np.ones(100), np.array([0.0, 50.0]),
    ...                 tk.RunSettings(t_end=50))
    >>> sol.status, bool(np.max(np.abs(sol.y[-1])) < 1e-8)
    (<Status.SUCCESS: 'success'>, True)
    """
    settings = settings or RunSettings()
    y0 = np.asarray(y0, dtype=float)
    nbytes = implicit_memory_bytes(settings.method, y0.size)
    if nbytes:  # SciPy's implicit methods: a dense n x n Jacobian and its LU factors
        require_memory("n", y0.size, nbytes, f"the method {settings.method} (a dense "
                       "Jacobian and its LU factors)", "a size whose dense Jacobian fits in "
                       "memory, or an explicit method (DOP853)")
    solver = select_solver(problem, settings, build=build)
    t_eval = np.asarray(t_eval, dtype=float)
    y0 = np.asarray(y0, dtype=float)
    return mark_divergence(solver.solve(problem, y0, t_eval, settings, progress), y0)
