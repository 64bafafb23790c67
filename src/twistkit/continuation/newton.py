"""Bordered Newton and the tangent of a branch: the dense linear algebra of continuation.

On ``y = (x, p)`` a point of a branch solves the bordered system

    G(x, p) = 0,      b . y = t            (b, t: a border row and its target),

or ``G(x, p) = 0`` at fixed ``p``.  The tangent ``tau`` solves
``[G_x G_p; W tau_prev] tau = (0, 1)`` and is normalised in the ``W`` norm.  A state with the
``Z_l`` symmetry of a mode-``l`` branch (it repeats after ``m = n / l`` nodes) is solved on
that fixed subspace: the matrix commutes with the shift, so its restriction is the folded
``(m + e) x (m + e)`` matrix (``e`` extra unknowns), about ``l^3`` times cheaper
(:class:`BorderedFactors`).

Reference: H. B. Keller, *Lectures on Numerical Methods in Bifurcation Problems* (1987).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from twistkit.continuation.base import BranchEquations, NewtonOptions, OwnLinearAlgebra

__all__ = ["Border", "NewtonResult", "BorderedFactors", "periodic_fold", "tangent",
           "bordered_tangent", "bordered_newton", "dense_bordered_newton", "newton_loop",
           "forcing_term", "Solver", "solve_at", "wdot", "CHORD_RATE"]

#: A chord step must reduce the residual by at least this factor, else the Jacobian is
#: refreshed (:func:`bordered_newton`).
CHORD_RATE = 0.25


def wdot(a: np.ndarray, b: np.ndarray, w: np.ndarray) -> float:
    """The ``W`` inner product ``sum_i w_i a_i b_i``.

    Examples
    --------
    >>> wdot(np.ones(2), np.array([1.0, 2.0]), np.array([1.0, 0.5]))
    2.0
    """
    return float(np.sum(w * a * b))


class BorderedFactors:
    """LU factors of a bordered matrix, optionally on the fixed subspace of a shift.

    With ``fold = (n, m)`` the first ``n`` unknowns are a state on ``n = l m`` nodes that
    repeats after ``m`` and the right-hand sides have the same symmetry: then the solution
    does too, and only the folded ``(m + e) x (m + e)`` system is factorised; the solution
    is tiled back (module docstring).

    Examples
    --------
    >>> a = np.array([[2.0, 1.0], [1.0, 3.0]])
    >>> BorderedFactors(a).solve(np.array([3.0, 4.0])).round(12).tolist()
    [1.0, 1.0]
    """

    def __init__(self, a: np.ndarray, fold: tuple[int, int] | None = None):
        self.fold = fold
        if fold is not None:
            n, m = fold
            e = a.shape[0] - n
            l = n // m
            red = np.empty((m + e, m + e))
            red[:m, :m] = a[:m, :n].reshape(m, l, m).sum(axis=1)
            red[:m, m:] = a[:m, n:]
            red[m:, :m] = a[n:, :n].reshape(e, l, m).sum(axis=1)
            red[m:, m:] = a[n:, n:]
            a = red
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", sla.LinAlgWarning)
            self.lu = sla.lu_factor(a, check_finite=False)

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """The solution of ``a d = rhs``."""
        if self.fold is None:
            return sla.lu_solve(self.lu, rhs, check_finite=False)
        n, m = self.fold
        d = sla.lu_solve(self.lu, np.concatenate([rhs[:m], rhs[n:]]), check_finite=False)
        return np.concatenate([np.tile(d[:m], n // m), d[m:]])


def periodic_fold(y: np.ndarray, n: int, period: int | None) -> tuple[int, int] | None:
    """``(n, period)`` if the first ``n`` entries of ``y`` repeat after ``period`` (to
    rounding), else ``None``; the fold of :class:`BorderedFactors`.

    Examples
    --------
    >>> periodic_fold(np.array([1.0, 2.0, 1.0, 2.0, 0.5]), 4, 2)
    (4, 2)
    """
    if period is None or period >= n or n % period:
        return None
    v = y[:n]
    scale = max(float(np.max(np.abs(v))), 1e-300)
    ok = float(np.max(np.abs(v.reshape(-1, period) - v[:period]))) <= 1e-12 * scale
    return (n, period) if ok else None


def tangent(gx: np.ndarray, gp: np.ndarray, prev: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Unit tangent (in the ``W`` norm) of ``G = 0`` oriented like ``prev``.

    Examples
    --------
    >>> t = tangent(np.array([[1.0]]), np.array([-1.0]), np.array([1.0, 1.0]), np.ones(2))
    >>> bool(np.allclose(t, [2 ** -0.5, 2 ** -0.5]))
    True
    """
    return bordered_tangent(gx, gp, prev, w)[0]


def bordered_tangent(gx: np.ndarray, gp: np.ndarray, prev: np.ndarray, w: np.ndarray,
                     fold: tuple[int, int] | None = None
                     ) -> tuple[np.ndarray, BorderedFactors]:
    """:func:`tangent` and the LU factors of its bordered matrix (reused by the next
    corrector as its chord matrix); ``fold`` as for :class:`BorderedFactors`.

    Examples
    --------
    >>> t, lu = bordered_tangent(np.array([[1.0]]), np.array([-1.0]), np.ones(2), np.ones(2))
    >>> bool(np.allclose(t, [2 ** -0.5, 2 ** -0.5]))
    True
    """
    m = gx.shape[0]
    a = np.zeros((m + 1, m + 1))
    a[:m, :m] = gx
    a[:m, m] = gp
    a[m] = w * prev
    rhs = np.zeros(m + 1)
    rhs[m] = 1.0
    lu = BorderedFactors(a, fold)
    t = lu.solve(rhs)
    if not np.all(np.isfinite(t)):
        raise sla.LinAlgError("singular bordered matrix in the tangent")
    return t / np.sqrt(wdot(t, t, w)), lu


@dataclass(frozen=True)
class Border:
    """The border equation ``row . y = target`` that closes ``G(x, p) = 0`` on ``y = (x, p)``
    (a pseudo-arclength hyperplane, or a prescribed amplitude)."""

    row: np.ndarray
    target: float


@dataclass
class NewtonResult:
    """The last iterate ``y = (x, p)``, the iterations taken and whether Newton converged."""

    y: np.ndarray
    iterations: int
    converged: bool


def bordered_newton(equations: BranchEquations, y0: np.ndarray, newton: NewtonOptions,
                    border: Border | None = None, *, factors: BorderedFactors | None = None,
                    fold: tuple[int, int] | None = None) -> NewtonResult:
    """Newton on ``[G(x, p); row . y - target] = 0``, or on ``G(x, p) = 0`` at the fixed ``p``
    of ``y0`` when ``border`` is ``None``.

    With ``newton.chord`` the LU factorisation of the first iterate's matrix is reused
    (chord / simplified Newton) and refreshed only when the residual contracts by less than
    ``CHORD_RATE`` per step; the fixed point is the same, so only the cost changes (one
    Jacobian and one LU per converged point near a good predictor).  ``factors`` (those of
    a nearby matrix of the same system, e.g. the tangent's bordered matrix at the previous
    point) replace the first factorisation.  ``fold`` (see :class:`BorderedFactors`) solves
    on the symmetric subspace when ``y0`` has the symmetry; ``equations.jacobian`` is then
    called with ``rows = m``.  Divergence (non-finite values, a singular matrix or a growing
    residual) returns ``converged = False``.

    Examples
    --------
    >>> class Square:
    ...     n, weights = 1, np.ones(2)
    ...     def residual(self, x, p): return np.array([x[0] ** 2 - p])
    ...     def jacobian(self, x, p, rows=None):
    ...         return np.array([[2 * x[0]]]), np.array([-1.0])
    ...     def fold_period(self, y): return None
    >>> out = bordered_newton(Square(), np.array([1.0, 2.0]), NewtonOptions(tol=1e-12,
    ...                                                                     maxiter=20))
    >>> out.converged, round(float(out.y[0]), 12)
    (True, 1.414213562373)
    """
    if isinstance(equations, OwnLinearAlgebra):  # dense or matrix-free, their own
        return equations.linalg.newton(equations, y0, newton, border, factors, fold)
    return dense_bordered_newton(equations, y0, newton, border, factors, fold)


def dense_bordered_newton(equations: BranchEquations, y0: np.ndarray, newton: NewtonOptions,
                          border: Border | None = None, factors: BorderedFactors | None = None,
                          fold: tuple[int, int] | None = None) -> NewtonResult:
    """:func:`bordered_newton` with dense LU factors (its docstring).

    Examples
    --------
    >>> class Line:
    ...     n, weights = 1, np.ones(2)
    ...     def residual(self, x, p): return np.array([x[0] - p])
    ...     def jacobian(self, x, p, rows=None): return np.array([[1.0]]), np.array([-1.0])
    ...     def fold_period(self, y): return None
    >>> dense_bordered_newton(Line(), np.array([0.0, 2.0]), NewtonOptions()).y.tolist()
    [2.0, 2.0]
    """
    m = np.asarray(y0).size - 1
    rows = None if fold is None else fold[1]

    def linearise(y: np.ndarray) -> Solver | None:
        gx, gp = equations.jacobian(y[:-1], y[-1], rows=rows)
        if border is None:
            a = gx
        else:
            a = np.zeros((m + 1, m + 1))
            a[:m, :m] = gx
            a[:m, m] = gp
            a[m] = border.row
        try:
            lu = BorderedFactors(a, fold)
        except (sla.LinAlgError, ValueError):
            return None
        return lambda rhs, forcing: lu.solve(rhs)

    first = None if factors is None else (lambda rhs, forcing: factors.solve(rhs))
    return newton_loop(equations, y0, newton, border, linearise, first)


#: A linear solver of one Newton iteration: ``solver(rhs, forcing)`` is the update ``d`` of
#: ``M d = rhs`` (to the relative residual ``forcing`` where the solver is iterative), or
#: ``None`` if the solve failed.
Solver = Callable[[np.ndarray, float], "np.ndarray | None"]

#: Bounds of the forcing term of inexact Newton (:func:`newton_loop`).
FORCING_MAX = 1e-2
FORCING_MIN = 1e-7


def forcing_term(res: float, prev: float, tol: float) -> float:
    """The relative accuracy the next linear solve needs (Eisenstat and Walker 1996, choice
    2, safeguarded): ``0.9 (res / prev)^2``, at least what reaches ``tol`` in one more step
    (``0.5 tol / res``), within ``[FORCING_MIN, FORCING_MAX]``; ``FORCING_MIN`` at the first
    iteration and after an exact zero.  Exact solvers ignore it.

    Examples
    --------
    >>> forcing_term(1e-6, 1e-3, 1e-10)
    5e-05
    >>> forcing_term(1e-9, 0.0, 1e-10) == FORCING_MIN  # no history to go by
    True
    """
    if not np.isfinite(prev) or prev <= 0:
        return FORCING_MIN
    eta = max(0.9 * (res / prev) ** 2, 0.5 * tol / max(res, 1e-300))
    return float(min(FORCING_MAX, max(FORCING_MIN, eta)))


def newton_loop(equations: BranchEquations, y0: np.ndarray, newton: NewtonOptions,
                border: Border | None, linearise: Callable[[np.ndarray], Solver | None],
                first: Solver | None = None) -> NewtonResult:
    """The Newton iteration of :func:`bordered_newton` over a linear algebra:
    ``linearise(y)`` returns the :data:`Solver` of the (bordered) Jacobian at ``y`` (dense
    LU, or preconditioned GMRES), ``None`` if it cannot.

    With ``newton.chord`` a solver is reused while the residual contracts by at least
    ``CHORD_RATE`` (``first``, a nearby matrix's, replaces the first linearisation); each
    solve is asked for the relative accuracy :func:`forcing_term`.  Converged when
    ``max |G| <= newton.tol`` and the last update is below ``1e3 tol + 1e-6``; non-finite
    values, a failed solve or a growing residual end it unconverged.

    Examples
    --------
    >>> class Line:
    ...     n, weights = 1, np.ones(2)
    ...     def residual(self, x, p): return np.array([x[0] - p])
    >>> solve = lambda y: (lambda rhs, forcing: rhs)  # the Jacobian at fixed p is 1
    >>> newton_loop(Line(), np.array([0.0, 2.0]), NewtonOptions(), None, solve).y.tolist()
    [2.0, 2.0]
    """
    tol = newton.tol
    y = np.array(y0, dtype=float)
    prev = np.inf  # the residual after the previous iteration
    solver = first if newton.chord else None
    g = equations.residual(y[:-1], y[-1])
    # the residuals at the iterate and at the one before it (the forcing term's history)
    cur, older = (float(np.max(np.abs(g))) if np.all(np.isfinite(g)) else np.inf), np.inf
    for it in range(1, newton.maxiter + 1):
        if not np.all(np.isfinite(g)):
            return NewtonResult(y, it, False)
        if solver is None:
            solver = linearise(y)
            if solver is None:
                return NewtonResult(y, it, False)
        rhs = -g if border is None else -np.append(g, border.row @ y - border.target)
        d = solver(rhs, forcing_term(cur, older, tol))
        if d is None or not np.all(np.isfinite(d)):
            return NewtonResult(y, it, False)
        dy = np.append(d, 0.0) if border is None else d
        y = y + dy
        g = equations.residual(y[:-1], y[-1])
        res = float(np.max(np.abs(g)))
        if not np.isfinite(res) or (it > 3 and res > 10 * prev):
            return NewtonResult(y, it, False)
        if res <= tol and np.max(np.abs(dy)) <= 1e3 * tol + 1e-6:
            return NewtonResult(y, it, True)
        if not newton.chord or res > CHORD_RATE * prev:
            solver = None  # slow contraction: a fresh Jacobian
        prev = res
        older, cur = cur, res
    return NewtonResult(y, newton.maxiter, False)


def solve_at(equations: BranchEquations, x0: np.ndarray, p: float, newton: NewtonOptions
             ) -> np.ndarray | None:
    """Newton at the fixed parameter ``p`` from ``x0`` (on the symmetric subspace when ``x0``
    has the symmetry); ``None`` if it does not converge.

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.continuation.problem import RelativeEquilibriumProblem
    >>> prob = tk.ContinuumProblem(tk.Params(q=2, kappa=0.4, b3=0.5), modes=32)
    >>> rep = RelativeEquilibriumProblem(prob, "b1", 2)
    >>> x = solve_at(rep, np.append(0.3 * np.sin(4 * np.pi * prob.x), 0.0), 0.5,
    ...              NewtonOptions())
    >>> round(rep.r(x), 3)
    0.272
    """
    y0 = np.append(x0, p)
    out = bordered_newton(equations, y0, newton,
                          fold=periodic_fold(y0, equations.n, equations.fold_period(y0)))
    return out.y[:-1] if out.converged else None
