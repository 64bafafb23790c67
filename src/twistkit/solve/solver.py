"""The solver contract: what every solver object takes and returns.

Contract
--------
A solver is an object of a :class:`Solver` subclass, registered by name in
:data:`twistkit.solve.integrate.METHODS` (:func:`~twistkit.solve.integrate.register_method`)
and chosen for a run by :func:`~twistkit.solve.integrate.select_solver` from the problem and
the run settings.  :meth:`Solver.solve` (also ``solver(...)``) takes

``problem``
    an :class:`Integrable`: the members ``n``, ``backend``, ``rhs(t, y)``, ``kernel_spec()``
    and ``feedback_split()`` of :class:`twistkit.models.base.Problem` (a model, or a
    :class:`~twistkit.solve.forms.FunctionProblem`);
``y0``
    the state at ``t_eval[0]`` (float array of shape ``(n,)``);
``t_eval``
    increasing output times, the first being the initial time;
``settings``
    a :class:`~twistkit.params.RunSettings` (tolerances, largest step, step limit, seed);
``progress``
    ``None`` or a callable that receives the time reached now and then,

and returns a :class:`~twistkit.solve.solution.Solution`: the states at the output times
reached, a :class:`~twistkit.solve.solution.Status` with a readable message, and counters.
A failed integration (step size underflow, step limit, non-finite state, stiffness) never
raises: it is returned with its status, and batched callers record it.  Malformed input
(an initial state of the wrong shape, output times off a fixed-step grid) raises
:class:`~twistkit.errors.ParameterError` or ``ValueError`` before anything runs.

A solver's :attr:`Solver.kind` says which equation it integrates (:class:`SolverKind`):
``ode``, ``sde`` (additive noise, fixed step) or ``dde`` (delayed feedback).  SDE and DDE
solvers read their noise or delay from the run's
:class:`~twistkit.models.perturbations.Perturbations` (:meth:`Solver.configure`); the
compiled DOP853 reads its :class:`~twistkit.solve.options.BuildPolicy` there too.
"""

from __future__ import annotations

import abc
import dataclasses
import enum
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from twistkit.errors import ParameterError
from twistkit.models.base import FeedbackSplit, KernelSpec
from twistkit.params import RunSettings
from twistkit.solve.options import BuildPolicy
from twistkit.solve.solution import Solution

if TYPE_CHECKING:
    from twistkit.models.perturbations import Perturbations

__all__ = ["SolverKind", "Integrable", "Solver", "Progress", "equispaced", "on_times"]

#: A progress callback: receives the time reached.
Progress = Callable[[float], None]


class SolverKind(enum.StrEnum):
    """The kind of equation a solver integrates.

    Examples
    --------
    >>> SolverKind.SDE == "sde"
    True
    """

    ODE = "ode"
    SDE = "sde"
    DDE = "dde"


@runtime_checkable
class Integrable(Protocol):
    """The members of :class:`~twistkit.models.base.Problem` that the solvers use.

    Every model follows it, and so does :class:`~twistkit.solve.forms.FunctionProblem`.

    Attributes
    ----------
    n : int
        Number of unknowns.
    backend : str
        Kernel backend the right-hand side is evaluated with.
    """

    n: int
    backend: str

    def rhs(self, t: float, v: np.ndarray) -> np.ndarray: ...

    def kernel_spec(self) -> KernelSpec | None: ...

    def feedback_split(self) -> FeedbackSplit | None: ...


class Solver(abc.ABC):
    """Base class of every solver (the contract is in the module docstring).

    Subclasses set :attr:`kind` and implement :meth:`solve`; they are frozen dataclasses,
    so a configured copy (:meth:`configure`) never changes the registered object.

    Attributes
    ----------
    kind : SolverKind
        The kind of equation.
    name : str
        The name it is registered under.
    """

    kind: ClassVar[SolverKind] = SolverKind.ODE
    name: str

    def available(self) -> bool:
        """Whether the solver can run here (its libraries import)."""
        return True

    def configure(self, perturbations: Perturbations | None = None,
                  build: BuildPolicy | None = None) -> Solver:
        """This solver for a run with ``perturbations`` (noise, delay) and build policy; the
        solver itself when neither changes it."""
        return self

    def resolve(self, problem: Integrable) -> Solver:
        """The solver that actually integrates ``problem`` (itself unless it hands the
        problem to another, as the compiled DOP853 does for a problem without a kernel)."""
        return self

    def check(self, t_eval: np.ndarray, settings: RunSettings) -> None:
        """Refuse (:class:`~twistkit.errors.ParameterError`) output times and settings this
        solver could not honour, before anything runs: the options :meth:`solve` would build
        for ``t_eval`` are built and validated.  Adaptive ODE solvers accept any increasing
        times."""
        return None

    @abc.abstractmethod
    def solve(self, problem: Integrable, y0: np.ndarray, t_eval: np.ndarray,
              settings: RunSettings, progress: Progress | None = None) -> Solution:
        """Integrate ``problem`` from ``y0`` at ``t_eval[0]``; the states at ``t_eval``."""

    def __call__(self, problem: Integrable, y0: np.ndarray, t_eval: np.ndarray,
                 settings: RunSettings, progress: Progress | None = None) -> Solution:
        return self.solve(problem, y0, t_eval, settings, progress)


def equispaced(t_eval: np.ndarray) -> tuple[float, float, float]:
    """``(t0, span, every)`` of output times on a fixed grid (the fixed-step solvers).

    Examples
    --------
    >>> equispaced(np.array([2.0, 3.0, 4.0]))
    (2.0, 2.0, 1.0)
    """
    t_eval = np.asarray(t_eval, dtype=float)
    if t_eval.ndim != 1 or t_eval.size < 2:
        raise ParameterError("t_eval", t_eval.shape, "at least two output times")
    t0, span = float(t_eval[0]), float(t_eval[-1] - t_eval[0])
    return t0, span, float(t_eval[1] - t_eval[0])


def on_times(sol: Solution, t0: float, t_eval: np.ndarray, name: str, value: Any) -> Solution:
    """``sol`` (computed from time 0) shifted to start at ``t0``, its times those of
    ``t_eval``; refused (``ParameterError`` naming ``name``) when they are not on the grid."""
    t = sol.t + t0
    ref = np.asarray(t_eval, dtype=float)[: t.size]
    if t.size and np.max(np.abs(t - ref)) > 1e-9 * max(1.0, abs(float(ref[-1]))):
        raise ParameterError(name, value, "output times on the step grid (save_every and "
                             "t_end multiples of dt)", "inconsistent")
    return dataclasses.replace(sol, t=ref.copy() if t.size else t)
