"""Pseudo-arclength continuation (Keller): tangent predictor, Newton on the bordered system.

For ``G(x, p) = 0`` with ``x in R^m`` the branch is followed in arclength ``s`` with the
(weighted) norm ``|(dx, dp)|_W^2 = sum_i W_i dx_i^2 + W_p dp^2``.  One step from a point
``y_0 = (x_0, p_0)`` with unit tangent ``tau_0``:

1. predictor ``y_pred = y_0 + ds tau_0``;
2. corrector: Newton on the bordered system
   ``[G(y); <tau_0, y - y_pred>_W] = 0`` with matrix ``[[G_x, G_p], [W tau_0]^T]``
   (dense LU), until ``max |G| <= tol``;
3. new tangent: ``[[G_x, G_p], [W tau_0]^T] tau = [0, 1]``, normalised (this keeps the
   orientation, so folds are passed);
4. step control: ``ds`` grows by 1.5 after a fast corrector (``<= FAST_ITERS`` chord
   iterations), is halved
   and the step retried after a failure, and the branch ends when ``ds < ds_min``.

Reference: H. B. Keller, *Lectures on Numerical Methods in Bifurcation Problems* (1987);
the same scheme as BifurcationKit.jl's ``PALC`` with a ``Secant``/``Bordered`` tangent.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

__all__ = ["PalcPoint", "PalcResult", "bordered_newton", "tangent", "pseudo_arclength"]


@dataclass
class PalcPoint:
    """One converged point: state ``x``, parameter ``p``, unit tangent, Newton iterations."""

    x: np.ndarray
    p: float
    tangent: np.ndarray
    iterations: int


@dataclass
class PalcResult:
    """Points of one branch and why it ended (``status`` ``"done"`` or ``"failed"``)."""

    points: list[PalcPoint] = field(default_factory=list)
    status: str = "done"
    message: str = ""


def _wdot(a: np.ndarray, b: np.ndarray, w: np.ndarray) -> float:
    return float(np.sum(w * a * b))


class _Factor:
    """LU factors of a bordered matrix, optionally on the fixed subspace of a shift.

    With ``fold = (n, m)`` the first ``n`` unknowns are a state on ``n = l m`` nodes that
    repeats after ``m`` (the ``Z_l`` symmetry of a mode-``l`` branch) and the right-hand
    sides have the same symmetry: then the solution does too, and only the folded
    ``(m + e) x (m + e)`` system is factorised (``e`` extra unknowns), about ``l^3`` times
    cheaper; the solution is tiled back (equivariant linear algebra: the matrix commutes
    with the shift, so its restriction to the fixed subspace is the folded matrix).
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
        if self.fold is None:
            return sla.lu_solve(self.lu, rhs, check_finite=False)
        n, m = self.fold
        d = sla.lu_solve(self.lu, np.concatenate([rhs[:m], rhs[n:]]), check_finite=False)
        return np.concatenate([np.tile(d[:m], n // m), d[m:]])


def periodic_fold(y: np.ndarray, n: int, period: int | None) -> tuple[int, int] | None:
    """``(n, period)`` if the first ``n`` entries of ``y`` repeat after ``period`` (to
    rounding), else ``None``; the fold of :class:`_Factor`."""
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
    >>> import numpy as np
    >>> t = tangent(np.array([[1.0]]), np.array([-1.0]), np.array([1.0, 1.0]), np.ones(2))
    >>> bool(np.allclose(t, [2 ** -0.5, 2 ** -0.5]))
    True
    """
    return _tangent_lu(gx, gp, prev, w)[0]


def _tangent_lu(gx, gp, prev, w, fold=None):
    """:func:`tangent` and the LU factors of its bordered matrix (reused by the next
    corrector as its chord matrix); ``fold`` as for :class:`_Factor`."""
    m = gx.shape[0]
    a = np.zeros((m + 1, m + 1))
    a[:m, :m] = gx
    a[:m, m] = gp
    a[m] = w * prev
    rhs = np.zeros(m + 1)
    rhs[m] = 1.0
    lu = _Factor(a, fold)
    t = lu.solve(rhs)
    if not np.all(np.isfinite(t)):
        raise sla.LinAlgError("singular bordered matrix in the tangent")
    return t / np.sqrt(_wdot(t, t, w)), lu


def bordered_newton(
    residual: Callable, jacobian: Callable, y0: np.ndarray, row: np.ndarray | None,
    target: float, *, tol: float, maxiter: int, fixed_p: bool = False, chord: bool = True,
    lu0: _Factor | None = None, fold: tuple[int, int] | None = None,
) -> tuple[np.ndarray, int, bool]:
    """Newton on ``[G(x, p); row . y - target] = 0`` (or on ``G(x, p) = 0`` at fixed ``p``).

    ``y = (x, p)``.  With ``chord`` (default) the LU factorisation of the first iterate's
    matrix is reused (chord / simplified Newton) and refreshed only when the residual
    contracts by less than ``CHORD_RATE`` per step; the fixed point is the same, so only
    the cost changes (one Jacobian and one LU per converged point near a good predictor).
    ``lu0`` (the factors of a nearby matrix of the same system, e.g. the tangent's
    bordered matrix at the previous point) replaces the first factorisation.  ``fold``
    (see :class:`_Factor`) solves on the symmetric subspace when ``y0`` has the symmetry;
    ``jacobian`` is then called with ``rows = m`` (only the first period's state rows are
    read, see :meth:`~.problem.RelativeEquilibriumProblem.jacobian`).
    Returns ``(y, iterations, converged)``; divergence (non-finite values, a singular
    matrix or a growing residual) returns ``converged = False``.

    Examples
    --------
    >>> import numpy as np
    >>> res = lambda x, p: np.array([x[0] ** 2 - p])
    >>> jac = lambda x, p: (np.array([[2 * x[0]]]), np.array([-1.0]))
    >>> y, its, ok = bordered_newton(res, jac, np.array([1.0, 2.0]), None, 0.0, tol=1e-12,
    ...                              maxiter=20, fixed_p=True)
    >>> bool(ok), round(float(y[0]), 12)
    (True, 1.414213562373)
    """
    y = np.array(y0, dtype=float)
    m = y.size - 1
    prev = np.inf
    lu = lu0 if chord else None
    g = residual(y[:-1], y[-1])
    for it in range(1, maxiter + 1):
        x, p = y[:-1], y[-1]
        if not np.all(np.isfinite(g)):
            return y, it, False
        if lu is None:
            gx, gp = jacobian(x, p) if fold is None else jacobian(x, p, rows=fold[1])
            if fixed_p:
                a = gx
            else:
                a = np.zeros((m + 1, m + 1))
                a[:m, :m] = gx
                a[:m, m] = gp
                a[m] = row
            try:
                lu = _Factor(a, fold)
            except (sla.LinAlgError, ValueError):
                return y, it, False
        rhs = -g if fixed_p else -np.append(g, row @ y - target)
        d = lu.solve(rhs)
        if not np.all(np.isfinite(d)):
            return y, it, False
        dy = np.append(d, 0.0) if fixed_p else d
        y = y + dy
        g = residual(y[:-1], y[-1])
        res = float(np.max(np.abs(g)))
        if not np.isfinite(res) or (it > 3 and res > 10 * prev):
            return y, it, False
        if res <= tol and np.max(np.abs(dy)) <= 1e3 * tol + 1e-6:
            return y, it, True
        if not chord or res > CHORD_RATE * prev:
            lu = None  # slow contraction: a fresh Jacobian
        prev = res
    return y, maxiter, False


#: A chord step must reduce the residual by at least this factor, else the Jacobian is
#: refreshed (``bordered_newton``).
CHORD_RATE = 0.25
#: A corrector that converged in at most this many (chord) iterations lets ``ds`` grow.
FAST_ITERS = 5


def pseudo_arclength(
    problem, x0: np.ndarray, p0: float, tangent0: np.ndarray, *, ds: float, ds_min: float,
    ds_max: float, max_steps: int, tol: float, maxiter: int,
    stop: Callable[[np.ndarray, float], str | None], targets: Sequence[float] = (),
) -> PalcResult:
    """Follow ``problem``'s branch from ``(x0, p0)`` along ``tangent0`` (module docstring).

    Parameters
    ----------
    problem
        Has ``residual(x, p)``, ``jacobian(x, p) -> (G_x, G_p)`` and ``weights`` (the ``W``
        of the norm, length ``m + 1``).
    x0, p0, tangent0
        A solution and an approximate tangent (re-oriented and normalised here).
    ds, ds_min, ds_max, max_steps, tol, maxiter
        Step control and Newton settings (:class:`~.options.ContinuationOptions`).
    stop
        Called at each new point; a non-empty string ends the branch with that message.
    targets
        Parameter values to land on (AUTO's user points): a step whose predictor would pass
        one is shortened so that the predictor's parameter is that value, and corrected at
        that fixed parameter (when the branch is not near a fold, ``|tau_p| >= LAND_MIN``;
        if that Newton fails the ordinary step is taken).  Such points have ``p`` exactly
        equal to the target, so they need no separate solve.

    Returns
    -------
    PalcResult
        The first point is ``(x0, p0)``.

    Examples
    --------
    A circle ``x^2 + p^2 = 1`` followed from ``(1, 0)`` passes the fold at ``p = 1``:

    >>> import numpy as np
    >>> class Circle:
    ...     weights = np.ones(2)
    ...     def residual(self, x, p): return np.array([x[0] ** 2 + p ** 2 - 1])
    ...     def jacobian(self, x, p): return np.array([[2 * x[0]]]), np.array([2 * p])
    >>> res = pseudo_arclength(Circle(), np.array([1.0]), 0.0, np.array([0.0, 1.0]), ds=0.1,
    ...     ds_min=1e-6, ds_max=0.2, max_steps=20, tol=1e-12, maxiter=10,
    ...     stop=lambda x, p: "left" if x[0] < -0.5 else None)
    >>> res.message, bool(max(pt.p for pt in res.points) > 0.99)
    ('left', True)
    """
    w = problem.weights
    y = np.append(np.asarray(x0, dtype=float), float(p0))
    period = getattr(problem, "fold_period", lambda y: None)

    def fold_of(yy):
        return periodic_fold(yy, yy.size - 2, period(yy)) if yy.size > 2 else None

    def jac(yy, fold):
        return problem.jacobian(yy[:-1], yy[-1]) if fold is None else \
            problem.jacobian(yy[:-1], yy[-1], rows=fold[1])

    fold = fold_of(y) if fold_of(np.asarray(tangent0, float)) else None
    gx, gp = jac(y, fold)
    tau, lu = _tangent_lu(gx, gp, np.asarray(tangent0, dtype=float), w, fold)
    out = PalcResult(points=[PalcPoint(y[:-1].copy(), float(y[-1]), tau, 0)])
    marks = np.sort(np.asarray(targets, dtype=float))
    h = ds
    for _ in range(max_steps):
        while True:
            pred = y + h * tau
            fold = fold_of(y) if fold_of(tau) else None
            ynew, its, ok = _land(problem, y, tau, pred, marks, w, tol, maxiter, fold)
            if ok:
                break
            row = w * tau
            ynew, its, ok = bordered_newton(
                problem.residual, problem.jacobian, pred, row, float(row @ pred), tol=tol,
                maxiter=maxiter, lu0=lu if lu is not None and lu.fold == fold else None,
                fold=fold,
            )
            if ok:
                break
            lu = None
            h /= 2
            if h < ds_min:
                out.status = "failed"
                out.message = f"Newton did not converge with ds >= ds_min at p = {y[-1]:.6g}"
                return out
        fold = fold_of(ynew) if fold_of(tau) else None
        gx, gp = jac(ynew, fold)
        try:
            tau, lu = _tangent_lu(gx, gp, tau, w, fold)
        except sla.LinAlgError:
            out.status = "failed"
            out.message = f"singular bordered matrix at p = {ynew[-1]:.6g}"
            return out
        y = ynew
        out.points.append(PalcPoint(y[:-1].copy(), float(y[-1]), tau, its))
        why = stop(y[:-1], float(y[-1]))
        if why:
            out.message = why
            return out
        if its <= FAST_ITERS:
            h = min(1.5 * h, ds_max)
    out.message = f"max_steps ({max_steps}) reached"
    return out


#: Smallest ``|tau_p| sqrt(W_p)`` (the parameter's share of the unit tangent) at which a
#: step lands on a target at fixed parameter (near a fold it would be ill-posed).
LAND_MIN = 0.2


def _land(problem, y, tau, pred, marks, w, tol, maxiter, fold=None):
    """Correct at the first target between ``y`` and the predictor ``pred`` (fixed ``p``);
    ``(y, 0, False)`` if there is none, the branch is near a fold, or Newton fails."""
    p0, p1 = float(y[-1]), float(pred[-1])
    if marks.size == 0 or abs(tau[-1]) * np.sqrt(w[-1]) < LAND_MIN or p0 == p1:
        return y, 0, False
    lo, hi = min(p0, p1), max(p0, p1)
    inside = marks[(marks >= lo) & (marks <= hi) & (marks != p0)]
    if inside.size == 0:
        return y, 0, False
    a = float(inside[np.argmin(np.abs(inside - p0))])
    guess = y + (a - p0) / tau[-1] * tau
    guess[-1] = a
    ynew, its, ok = bordered_newton(problem.residual, problem.jacobian, guess, None, 0.0,
                                    tol=tol, maxiter=maxiter, fixed_p=True, fold=fold)
    return ynew, its, ok
