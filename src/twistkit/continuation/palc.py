"""Pseudo-arclength continuation (Keller): tangent predictor, Newton on the bordered system.

For ``G(x, p) = 0`` with ``x in R^m`` the branch is followed in arclength ``s`` with the
(weighted) norm ``|(dx, dp)|_W^2 = sum_i W_i dx_i^2 + W_p dp^2``.  One step from a point
``y_0 = (x_0, p_0)`` with unit tangent ``tau_0``:

1. predictor ``y_pred = y_0 + ds tau_0``;
2. corrector: Newton on the bordered system
   ``[G(y); <tau_0, y - y_pred>_W] = 0`` with matrix ``[[G_x, G_p], [W tau_0]^T]``
   (dense LU, :func:`~twistkit.continuation.newton.bordered_newton`), until
   ``max |G| <= tol``;
3. new tangent: ``[[G_x, G_p], [W tau_0]^T] tau = [0, 1]``, normalised (this keeps the
   orientation, so folds are passed);
4. step control: ``ds`` grows by ``growth`` after a fast corrector (``<= fast_iters`` chord
   iterations), is halved and the step retried after a failure, and the branch ends when
   ``ds < ds_min``.

Reference: H. B. Keller, *Lectures on Numerical Methods in Bifurcation Problems* (1987);
the same scheme as BifurcationKit.jl's ``PALC`` with a ``Secant``/``Bordered`` tangent.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from twistkit.continuation.base import (
    BranchEquations,
    ContinuationAlgorithm,
    NewtonOptions,
    OwnLinearAlgebra,
    StartPoint,
    StepControl,
    StopCriterion,
    Trace,
    TracePoint,
    finite_option,
    integer_option,
)
from twistkit.continuation.newton import (
    Border,
    BorderedFactors,
    NewtonResult,
    bordered_newton,
    bordered_tangent,
    periodic_fold,
)
from twistkit.errors import ParameterError
from twistkit.solve.solution import Status

__all__ = ["PseudoArclength", "pseudo_arclength"]


@dataclass(frozen=True)
class PseudoArclength(ContinuationAlgorithm):
    """Pseudo-arclength continuation (module docstring), validated on construction.

    Parameters
    ----------
    growth : float
        Factor by which ``ds`` grows after a fast corrector, ``>= 1``.
    fast_iters : int
        A corrector that converged in at most this many (chord) iterations is fast, ``>= 0``.
    land_min : float
        Smallest ``|tau_p| sqrt(W_p)`` (the parameter's share of the unit tangent) at which a
        step lands on a target parameter value at fixed parameter (near a fold that solve
        would be ill-posed), ``0 < land_min <= 1``.

    Examples
    --------
    A circle ``x^2 + p^2 = 1`` followed from ``(1, 0)`` passes the fold at ``p = 1``:

    >>> import numpy as np
    >>> from twistkit.continuation.base import NewtonOptions, StartPoint, StepControl
    >>> class Circle:
    ...     n, weights = 1, np.ones(2)
    ...     def residual(self, x, p): return np.array([x[0] ** 2 + p ** 2 - 1])
    ...     def jacobian(self, x, p, rows=None):
    ...         return np.array([[2 * x[0]]]), np.array([2 * p])
    ...     def fold_period(self, y): return None
    >>> class Left:
    ...     def check(self, x, p): return "left" if x[0] < -0.5 else None
    >>> res = PseudoArclength().trace(
    ...     Circle(), StartPoint(np.array([1.0]), 0.0, np.array([0.0, 1.0])),
    ...     StepControl(ds=0.1, ds_min=1e-6, ds_max=0.2, max_steps=20),
    ...     NewtonOptions(tol=1e-12, maxiter=10), Left())
    >>> res.message, bool(max(pt.p for pt in res.points) > 0.99)
    ('left', True)
    """

    growth: float = 1.5
    fast_iters: int = 5
    land_min: float = 0.2

    def __post_init__(self) -> None:
        growth = finite_option("growth", self.growth, "growth >= 1")
        if growth < 1:
            raise ParameterError("growth", self.growth, "growth >= 1")
        integer_option("fast_iters", self.fast_iters, 0, "an integer fast_iters >= 0")
        land = finite_option("land_min", self.land_min, "0 < land_min <= 1")
        if not 0 < land <= 1:
            raise ParameterError("land_min", self.land_min, "0 < land_min <= 1")
        object.__setattr__(self, "growth", growth)
        object.__setattr__(self, "land_min", land)

    def trace(self, equations: BranchEquations, start: StartPoint, step: StepControl,
              newton: NewtonOptions, stop: StopCriterion, targets: Sequence[float] = ()
              ) -> Trace:
        """Follow ``equations`` from ``start`` (module docstring).

        ``start.tangent`` is re-oriented and normalised here.  ``stop.check`` is called at
        each new point; a non-empty message ends the branch with it.  ``targets`` are
        parameter values to land on (AUTO's user points): a step whose predictor would pass
        one is shortened so that the predictor's parameter is that value, and corrected at
        that fixed parameter (when the branch is not near a fold, ``|tau_p| >= land_min``;
        if that Newton fails the ordinary step is taken).  Such points have ``p`` exactly
        equal to the target.  The first point of the :class:`~.base.Trace` is the start.
        """
        w = equations.weights
        y = np.append(np.asarray(start.x, dtype=float), float(start.p))

        def fold_of(yy: np.ndarray) -> tuple[int, int] | None:
            return periodic_fold(yy, equations.n, equations.fold_period(yy))

        def tangent_at(yy: np.ndarray, prev: np.ndarray, fold: tuple[int, int] | None):
            if isinstance(equations, OwnLinearAlgebra):  # their own linear algebra
                return equations.linalg.tangent(equations, yy, prev, fold)
            gx, gp = equations.jacobian(yy[:-1], yy[-1], rows=None if fold is None else fold[1])
            return bordered_tangent(gx, gp, prev, w, fold)

        tangent0 = np.asarray(start.tangent, dtype=float)
        fold = fold_of(y) if fold_of(tangent0) else None
        lu: BorderedFactors | None
        tau, lu = tangent_at(y, tangent0, fold)
        out = Trace(points=[TracePoint(y[:-1].copy(), float(y[-1]), tau, 0)])
        marks = np.sort(np.asarray(targets, dtype=float))
        h = step.ds
        for _ in range(step.max_steps):
            while True:
                pred = y + h * tau
                fold = fold_of(y) if fold_of(tau) else None
                got = self._land(equations, y, tau, pred, marks, newton, fold)
                if got is not None and got.converged:
                    break
                row = w * tau
                got = bordered_newton(
                    equations, pred, newton, Border(row, float(row @ pred)),
                    factors=lu if lu is not None and lu.fold == fold else None, fold=fold,
                )
                if got.converged:
                    break
                lu = None
                h /= 2
                if h < step.ds_min:
                    out.status = Status.SOLVER_FAILED
                    out.message = f"Newton did not converge with ds >= ds_min at p = {y[-1]:.6g}"
                    return out
            ynew = got.y
            fold = fold_of(ynew) if fold_of(tau) else None
            try:
                tau, lu = tangent_at(ynew, tau, fold)
            except sla.LinAlgError:
                out.status = Status.SOLVER_FAILED
                out.message = f"singular bordered matrix at p = {ynew[-1]:.6g}"
                return out
            y = ynew
            out.points.append(TracePoint(y[:-1].copy(), float(y[-1]), tau, got.iterations))
            why = stop.check(y[:-1], float(y[-1]))
            if why:
                out.message = why
                return out
            if got.iterations <= self.fast_iters:
                h = min(self.growth * h, step.ds_max)
        out.message = f"max_steps ({step.max_steps}) reached"
        return out

    def _land(self, equations: BranchEquations, y: np.ndarray, tau: np.ndarray,
              pred: np.ndarray, marks: np.ndarray, newton: NewtonOptions,
              fold: tuple[int, int] | None) -> NewtonResult | None:
        """Newton at the first target between ``y`` and the predictor ``pred`` (fixed
        ``p``); ``None`` if there is none or the branch is near a fold."""
        p0, p1 = float(y[-1]), float(pred[-1])
        w = equations.weights
        if marks.size == 0 or abs(tau[-1]) * np.sqrt(w[-1]) < self.land_min or p0 == p1:
            return None
        lo, hi = min(p0, p1), max(p0, p1)
        inside = marks[(marks >= lo) & (marks <= hi) & (marks != p0)]
        if inside.size == 0:
            return None
        a = float(inside[np.argmin(np.abs(inside - p0))])
        guess = y + (a - p0) / tau[-1] * tau
        guess[-1] = a
        return bordered_newton(equations, guess, newton, fold=fold)


def pseudo_arclength(equations: BranchEquations, start: StartPoint, step: StepControl,
                     newton: NewtonOptions, stop: StopCriterion, targets: Sequence[float] = ()
                     ) -> Trace:
    """:meth:`PseudoArclength.trace` with the default :class:`PseudoArclength`.

    Examples
    --------
    >>> import numpy as np
    >>> from twistkit.continuation.base import NewtonOptions, StartPoint, StepControl
    >>> class Line:  # x = p
    ...     n, weights = 1, np.ones(2)
    ...     def residual(self, x, p): return np.array([x[0] - p])
    ...     def jacobian(self, x, p, rows=None): return np.array([[1.0]]), np.array([-1.0])
    ...     def fold_period(self, y): return None
    >>> class Never:
    ...     def check(self, x, p): return None
    >>> res = pseudo_arclength(Line(), StartPoint(np.zeros(1), 0.0, np.ones(2)),
    ...                        StepControl(max_steps=3), NewtonOptions(), Never())
    >>> len(res.points), res.message
    (4, 'max_steps (3) reached')
    """
    return PseudoArclength().trace(equations, start, step, newton, stop, targets)
