"""One integrator front end for every problem.

Contract
--------
:func:`integrate` takes a *problem* (:class:`twistkit.models.base.Problem`: ``n``, ``rhs``,
``kernel_spec()``, ``backend``), an initial state, the output times and the
:class:`~twistkit.params.RunSettings` (method, tolerances, largest step).  It returns a
:class:`~twistkit.solve.solution.Solution` with the states at the output times, a
:class:`~twistkit.solve.solution.Status` with a readable message, and counters.  It never
raises for a failed integration: batched callers (sweeps) record the status instead;
:func:`twistkit.experiments.simulate.simulate` turns a failure into ``SimulationError``.

Methods are looked up in :data:`METHODS`; each is ``method(problem, y0, t_eval, settings,
progress) -> Solution``.  ``DOP853`` (SciPy's ``solve_ivp``, the paper's solver) is the
reference and evaluates the problem's ``rhs`` through its kernel backend
(:func:`twistkit.solve.kernels.make_rhs`); ``dop853-numba`` is the compiled DOP853
(:mod:`twistkit.solve.kernels.integrator`).  Other integrators register themselves here with
:func:`register_method`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.models.base import KernelSpec
from twistkit.params import RunSettings
from twistkit.registry import SCIPY_METHODS, numba_available, register_method_name
from twistkit.solve.kernels import make_rhs
from twistkit.solve.scipy_methods import scipy_method
from twistkit.solve.solution import Solution, Status

__all__ = ["Status", "Solution", "integrate", "METHODS", "register_method", "FunctionProblem"]

Method = Callable[[Any, np.ndarray, np.ndarray, Any, Callable[[float], None] | None], Solution]


def _scipy_problem_method(name: str) -> Method:
    run = scipy_method(name)

    def method(problem, y0, t_eval, settings, progress=None):
        return run(make_rhs(problem), y0, t_eval, settings, progress)

    method.__name__ = f"scipy_{name}"
    return method


def _dop853_numba(problem, y0, t_eval, settings, progress=None) -> Solution:
    """Compiled DOP853 (:mod:`twistkit.solve.kernels.integrator`), imported on first use."""
    from twistkit.solve.kernels.integrator import dop853_numba

    return dop853_numba(problem, y0, t_eval, settings, progress)


#: Integrators by name; each is ``method(problem, y0, t_eval, settings, progress)``.
METHODS: dict[str, Method] = {name: _scipy_problem_method(name) for name in SCIPY_METHODS}
"""Integrators by name: the valid values of ``RunSettings.method``.

Each value is called as ``method(problem, y0, t_eval, settings, progress)`` and returns a
:class:`~twistkit.solve.solution.Solution`.  SciPy's ``solve_ivp`` methods (``"DOP853"``, the
reference, ``"RK45"``, ``"LSODA"``, ...) are always there; ``"dop853-numba"``, the compiled
transcription of SciPy's DOP853 and the default, when numba imports.
:func:`register_method` adds one.

Examples
--------
>>> "DOP853" in METHODS and "dop853-numba" in METHODS
True
>>> import twistkit as tk
>>> tk.RunSettings(method="DOP853").method
'DOP853'
"""
if numba_available():
    METHODS["dop853-numba"] = _dop853_numba


def register_method(name: str, func: Method, available: Callable[[], bool] | None = None) -> None:
    """Add an integrator to :data:`METHODS` (its name becomes a valid ``RunSettings.method``)."""
    METHODS[name] = func
    register_method_name(name, available)


@dataclass
class FunctionProblem:
    """An ODE ``dy/dt = rhs(t, y)`` given by a function, as a minimal problem.

    For tests and for systems that are not twistkit models (Galerkin truncations, linear
    test equations); it has no compiled kernel and is evaluated with NumPy.

    Examples
    --------
    >>> import numpy as np
    >>> sol = integrate(FunctionProblem(lambda t, y: -y, 1), np.ones(1), np.array([0.0, 1.0]))
    >>> round(float(sol.y[-1, 0]), 8)
    0.36787944
    """

    func: Callable[[float, np.ndarray], np.ndarray]
    n: int
    backend: str = "numpy"

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        return self.func(t, y)

    def kernel_spec(self) -> KernelSpec | None:
        return None


def integrate(
    problem: Any,
    y0: np.ndarray,
    t_eval: np.ndarray,
    settings: RunSettings | None = None,
    *,
    progress: Callable[[float], None] | None = None,
) -> Solution:
    """Integrate ``problem`` from ``y0`` and return the states at ``t_eval``.

    Parameters
    ----------
    problem : Problem
        A twistkit model (or a :class:`FunctionProblem`).
    y0 : ndarray
        Initial state at ``t_eval[0]``.
    t_eval : ndarray
        Increasing output times.
    settings : RunSettings, optional
        ``method`` (a key of :data:`METHODS`), ``rtol``, ``atol`` and ``max_step``
        (default: ``RunSettings()``).
    progress : callable, optional
        Called now and then with the time reached.

    Returns
    -------
    Solution
        Never raises for a failed integration; see ``Solution.status``.

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> prob = tk.KuramotoProblem(tk.Params(n=100, q=1, kappa=0.3, b1=0.5))
    >>> sol = integrate(prob, 0.1 * np.ones(100), np.array([0.0, 50.0]), tk.RunSettings(t_end=50))
    >>> sol.status, bool(np.max(np.abs(sol.y[-1])) < 1e-8)
    (<Status.SUCCESS: 'success'>, True)
    """
    settings = settings or RunSettings()
    try:
        fn = METHODS[settings.method]
    except KeyError:
        raise ParameterError("method", settings.method, "one of " + ", ".join(sorted(METHODS)),
                             "unknown") from None
    t_eval = np.asarray(t_eval, dtype=float)
    return fn(problem, np.asarray(y0, dtype=float), t_eval, settings, progress)
