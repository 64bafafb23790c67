"""What every continuation algorithm shares: the equations it follows, its step and Newton
options, its start point and its result.

A branch is a curve of solutions ``y = (x, p)`` of ``G(x, p) = 0`` with ``G: R^{m+1} -> R^m``
(state ``x`` with its extra unknowns, parameter ``p``).  An *algorithm*
(:class:`ContinuationAlgorithm`, e.g. :class:`~twistkit.continuation.palc.PseudoArclength`)
follows it from a :class:`StartPoint` with a :class:`StepControl` and
:class:`NewtonOptions`, asking a :class:`StopCriterion` at every new point whether the branch
ends there, and returns a :class:`Trace`.  It sees the equations only through
:class:`BranchEquations`.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from twistkit.errors import ParameterError
from twistkit.solve.solution import Status

__all__ = ["BranchEquations", "OwnLinearAlgebra", "StopCriterion", "StepControl",
           "NewtonOptions", "StartPoint",
           "TracePoint", "Trace", "ContinuationAlgorithm", "finite_option", "integer_option",
           "DS_MIN", "DS_MAX", "DS_FLOOR", "PARAMETERS"]

#: Parameters a branch can be continued in (``kappa`` only for the CL).
PARAMETERS = ("b1", "b3", "sigma", "kappa")
#: Default bounds of the adapted arclength step (each moved to ``ds`` when ``ds`` lies
#: outside them, :class:`StepControl`).
DS_MIN = 1e-5
DS_MAX = 0.05
#: Smallest ``ds`` and ``ds_min``: the parameters and amplitudes followed are of order one,
#: and from this step a branch's step grows to ``DS_MAX`` in about 60 fast steps (a step of
#: 1e-300 would never move the parameter in floating point).
DS_FLOOR = 1e-12


def finite_option(name: str, value: Any, allowed: str) -> float:
    """``float(value)``, or :class:`ParameterError` naming ``name`` if it is not a finite
    number.

    Examples
    --------
    >>> finite_option("ds", "0.5", "ds > 0")
    0.5
    """
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, allowed, "not a number") from None
    if not math.isfinite(x):
        raise ParameterError(name, value, allowed, "not finite")
    return x


def integer_option(name: str, value: Any, lowest: int, allowed: str) -> int:
    """``value`` if it is an integer ``>= lowest`` (not a bool), else :class:`ParameterError`.

    Examples
    --------
    >>> integer_option("max_steps", 3, 1, "an integer max_steps >= 1")
    3
    """
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < lowest:
        raise ParameterError(name, value, allowed)
    return int(value)


class BranchEquations(Protocol):
    """The equations ``G(x, p) = 0`` of a branch, as the algorithms see them.

    Attributes
    ----------
    n : int
        Size of the state part of ``x`` (``x`` may carry extra unknowns after it).
    weights : ndarray
        The ``W`` of the arclength norm ``|dy|_W^2 = sum_i W_i dy_i^2`` on ``y = (x, p)``.
    """

    n: int
    weights: np.ndarray

    def residual(self, x: np.ndarray, p: float) -> np.ndarray:
        """``G(x, p)``."""
        ...

    def jacobian(self, x: np.ndarray, p: float, rows: int | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """``(dG/dx, dG/dp)``; with ``rows = m`` only the first ``m`` state rows and the extra
        rows need be filled (the solves on a symmetric subspace read no more)."""
        ...

    def fold_period(self, y: np.ndarray) -> int | None:
        """The period ``m`` (nodes) after which the state part of ``y`` repeats, if the
        linear solves may work on that symmetric subspace, else ``None``."""
        ...


@runtime_checkable
class OwnLinearAlgebra(Protocol):
    """Equations that bring their own linear algebra
    (:class:`~twistkit.continuation.linalg.LinearAlgebra`, dense or matrix-free): Newton and
    the tangent are then solved by it instead of by dense LU of :meth:`jacobian`."""

    linalg: Any


class StopCriterion(Protocol):
    """Asked at every new point of a branch: a non-empty message ends the branch there."""

    def check(self, x: np.ndarray, p: float) -> str | None:
        """Why the branch ends at ``(x, p)``, or ``None`` to go on."""
        ...


@dataclass(frozen=True)
class StepControl:
    """Arclength step control (validated on construction).

    Parameters
    ----------
    ds : float
        Initial arclength step, ``>= DS_FLOOR`` (1e-12; in the norm of
        :attr:`BranchEquations.weights`).  :class:`~.options.ContinuationOptions` bounds it
        (and ``ds_max``) above by the length of the parameter range.
    ds_min, ds_max : float, optional
        Bounds of the adapted step, ``DS_FLOOR <= ds_min <= ds <= ds_max``.  Default
        ``min(DS_MIN, ds)`` and ``max(DS_MAX, ds)``: the default bounds widen to hold ``ds``.
    max_steps : int
        Largest number of steps per branch, ``>= 1``.

    Examples
    --------
    >>> StepControl(ds=0.1).ds_max, StepControl().ds_min
    (0.1, 1e-05)
    """

    ds: float = 0.01
    # None (the default) is replaced by the bound derived from ds in __post_init__
    ds_min: float = None  # type: ignore[assignment]
    ds_max: float = None  # type: ignore[assignment]
    max_steps: int = 400

    def __post_init__(self) -> None:
        ds = finite_option("ds", self.ds, f"ds >= {DS_FLOOR:g}")
        if ds <= 0:
            raise ParameterError("ds", self.ds, f"ds >= {DS_FLOOR:g}")
        if ds < DS_FLOOR:
            raise ParameterError("ds", self.ds, f"ds >= {DS_FLOOR:g}", "too small: the "
                                 "steps would not move the parameter")
        lo = min(DS_MIN, ds) if self.ds_min is None else self.ds_min
        hi = max(DS_MAX, ds) if self.ds_max is None else self.ds_max
        allowed = f"{DS_FLOOR:g} <= ds_min <= ds ({ds:g})"
        ds_min = finite_option("ds_min", lo, allowed)
        if not DS_FLOOR <= ds_min <= ds:
            raise ParameterError("ds_min", lo, allowed)
        ds_max = finite_option("ds_max", hi, f"ds_max >= ds ({ds:g})")
        if ds_max < ds:
            raise ParameterError("ds_max", hi, f"ds_max >= ds ({ds:g})")
        steps = integer_option("max_steps", self.max_steps, 1, "an integer max_steps >= 1")
        for k, v in dict(ds=ds, ds_min=ds_min, ds_max=ds_max, max_steps=steps).items():
            object.__setattr__(self, k, v)


@dataclass(frozen=True)
class NewtonOptions:
    """Newton's settings at every point (validated on construction).

    Parameters
    ----------
    tol : float
        Newton stops when the residual's max-norm is below this, ``0 < tol < 1``.
    maxiter : int
        Iterations per point, ``>= 2``.
    chord : bool
        Reuse the LU factors of the first iterate (chord Newton) while the residual contracts
        fast enough (:func:`~twistkit.continuation.newton.bordered_newton`).

    Examples
    --------
    >>> NewtonOptions().tol
    1e-10
    """

    tol: float = 1e-10
    maxiter: int = 12
    chord: bool = True

    def __post_init__(self) -> None:
        tol = finite_option("tol", self.tol, "0 < tol < 1")
        if not 0 < tol < 1:
            raise ParameterError("tol", self.tol, "0 < tol < 1")
        maxiter = integer_option("maxiter", self.maxiter, 2, "an integer maxiter >= 2")
        object.__setattr__(self, "tol", tol)
        object.__setattr__(self, "maxiter", maxiter)


@dataclass(frozen=True)
class StartPoint:
    """A solution ``(x, p)`` and an approximate tangent ``(dx, dp)`` there."""

    x: np.ndarray
    p: float
    tangent: np.ndarray


@dataclass
class TracePoint:
    """One converged point: state ``x``, parameter ``p``, unit tangent, Newton iterations."""

    x: np.ndarray
    p: float
    tangent: np.ndarray
    iterations: int


@dataclass
class Trace:
    """The points of one branch (the first is the start point) and why it ended:
    ``status`` :attr:`Status.SUCCESS` when a stop criterion or ``max_steps`` ended it,
    :attr:`Status.SOLVER_FAILED` when Newton failed with ``ds >= ds_min`` or a bordered
    matrix was singular."""

    points: list[TracePoint] = field(default_factory=list)
    status: Status = Status.SUCCESS
    message: str = ""


class ContinuationAlgorithm(abc.ABC):
    """A way of following a branch of :class:`BranchEquations`: pseudo-arclength
    (:class:`~twistkit.continuation.palc.PseudoArclength`); a matrix-free corrector or a
    two-parameter curve of events implements the same :meth:`trace`."""

    @abc.abstractmethod
    def trace(self, equations: BranchEquations, start: StartPoint, step: StepControl,
              newton: NewtonOptions, stop: StopCriterion, targets: Sequence[float] = ()
              ) -> Trace:
        """Follow ``equations`` from ``start`` until ``stop`` ends the branch, Newton fails
        or ``step.max_steps`` steps were taken; land on the parameter values ``targets``."""
