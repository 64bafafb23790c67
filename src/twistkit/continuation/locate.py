"""Exact location of folds by Newton on the minimally augmented (bordered) system.

A fold (limit point) of a branch ``G(x, p) = 0`` (``x in R^m``) is a solution where the
Jacobian ``G_x`` is singular.  Following Govaerts (*Numerical Methods for Bifurcations of
Dynamical Equilibria*, 2000), singularity is the zero of one scalar ``g(x, p)`` defined by
the bordered system

.. math::

    \\begin{pmatrix} G_x & b \\\\ c^T & 0 \\end{pmatrix}
    \\begin{pmatrix} v \\\\ g \\end{pmatrix} = \\begin{pmatrix} 0 \\\\ 1 \\end{pmatrix},
    \\qquad
    \\begin{pmatrix} G_x^T & c \\\\ b^T & 0 \\end{pmatrix}
    \\begin{pmatrix} w \\\\ g \\end{pmatrix} = \\begin{pmatrix} 0 \\\\ 1 \\end{pmatrix},

with ``b``, ``c`` approximations of the left and right null vectors (the bordered matrix is
then regular at the fold, and ``g`` has a simple zero there).  Its derivatives are
``g_z = -w^T G_{xz} v`` for every unknown ``z``; they are taken as central differences of
the Jacobian in the direction ``v`` (``G_x(x + h v)^T w``, the symmetry of second
derivatives), two Jacobians per iteration.  Newton on the ``m + 1`` equations
``(G, g) = 0`` in ``(x, p)`` converges quadratically to the fold, independent of the step
size of the trace it starts from; ``b`` and ``c`` are refreshed to ``w`` and ``v`` at each
iteration.

:class:`FoldSystem` gives these equations in the :class:`~.base.BranchEquations` shape, with
a second parameter as the continuation parameter (for curves of folds); :func:`locate_fold`
solves them at fixed second parameter.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from twistkit.continuation.base import BranchEquations, NewtonOptions

__all__ = ["FoldSystem", "FoldResult", "locate_fold", "fold_test", "LOCATE_MAXITER"]

#: Largest number of Newton iterations of :func:`locate_fold`.
LOCATE_MAXITER = 25
#: Relative step of the central differences of the Jacobian along the null vector.
FD_STEP = 1e-5


def _unit(a: np.ndarray) -> np.ndarray:
    return a / max(float(np.linalg.norm(a)), 1e-300)


def fold_test(gx: np.ndarray, b: np.ndarray, c: np.ndarray
              ) -> tuple[float, np.ndarray, np.ndarray]:
    """The test function ``g`` of the bordered matrix ``[[gx, b], [c^T, 0]]`` with its right
    and left null vectors ``v``, ``w`` (module docstring).

    Examples
    --------
    >>> g, v, w = fold_test(np.diag([1.0, 0.0]), np.array([0.0, 1.0]), np.array([0.0, 1.0]))
    >>> float(g), v.tolist()
    (0.0, [0.0, 1.0])
    """
    m = gx.shape[0]
    a = np.zeros((m + 1, m + 1))
    a[:m, :m] = gx
    a[:m, m] = b
    a[m, :m] = c
    lu = sla.lu_factor(a, check_finite=False)
    e = np.zeros(m + 1)
    e[m] = 1.0
    right = sla.lu_solve(lu, e, check_finite=False)
    left = sla.lu_solve(lu, e, trans=1, check_finite=False)
    return float(right[m]), right[:m], left[:m]


def _null_guess(gx: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Right and left approximate null vectors of ``gx`` by two steps of inverse iteration
    from ``c`` (the state part of a tangent near the fold)."""
    lu = sla.lu_factor(gx + 1e-14 * np.abs(gx).max() * np.eye(gx.shape[0]), check_finite=False)
    v, w = _unit(c), _unit(c)
    for _ in range(2):
        v = _unit(sla.lu_solve(lu, v, check_finite=False))
        w = _unit(sla.lu_solve(lu, w, trans=1, check_finite=False))
    return v, w


class FoldSystem:
    """The minimally augmented fold equations ``(G(x, p1; p2), g(x, p1; p2)) = 0`` in the
    unknowns ``(x, p1)`` with the second parameter ``p2`` as the continuation parameter
    (:class:`~.base.BranchEquations`: its state is ``(x, p1)``, its parameter ``p2``).

    Parameters
    ----------
    at : callable
        ``at(p2)`` returns the :class:`~.base.BranchEquations` of the branch in ``p1`` at
        the second parameter ``p2``.
    b, c : ndarray
        Initial left and right bordering vectors (refreshed by :meth:`refresh`).
    p2 : float
        The second parameter's value used by :func:`locate_fold`.
    span : callable, optional
        ``span(p2, h)``: the two values of the difference quotient in ``p2`` (default
        ``(p2 - h, p2 + h)``; one-sided at the end of a parameter's range).
    reflection : callable, optional
        ``reflection(v)``: the permutation of the nodes under which the state ``v`` is odd,
        or ``None``, for a second parameter that keeps the ring's reflection symmetry (a
        fold curve then works on the fixed subspace, :func:`~.foldcurve.trace_fold_curve`).

    Examples
    --------
    The fold of ``x^2 + p1 - p2 = 0`` is at ``p1 = p2``:

    >>> class Parabola:
    ...     n, weights = 1, np.ones(2)
    ...     def __init__(self, p2): self.p2 = p2
    ...     def residual(self, x, p): return np.array([x[0] ** 2 + p - self.p2])
    ...     def jacobian(self, x, p, rows=None): return np.array([[2 * x[0]]]), np.ones(1)
    ...     def fold_period(self, y): return None
    >>> sys = FoldSystem(Parabola, np.ones(1), np.ones(1), 0.5)
    >>> out = locate_fold(sys, np.array([0.1]), 0.4, NewtonOptions())
    >>> out.converged, round(out.p, 12)
    (True, 0.5)
    """

    def __init__(self, at: Callable[[float], BranchEquations], b: np.ndarray, c: np.ndarray,
                 p2: float = 0.0,
                 span: Callable[[float, float], tuple[float, float]] | None = None,
                 reflection: Callable[[np.ndarray], np.ndarray | None] | None = None):
        self.at = at
        #: ``reflection(v)``: the node permutation under which a state ``v`` is odd where
        #: the second parameter keeps that symmetry (``None``: no such symmetry is used)
        self.reflection = reflection
        self.b = _unit(np.asarray(b, dtype=float))
        self.c = _unit(np.asarray(c, dtype=float))
        self.p2 = float(p2)
        #: the two values ``(lo, hi)`` of a difference quotient in ``p2`` with step ``h``
        self.span = span if span is not None else (lambda p, h: (p - h, p + h))
        self.m = self.b.size
        self.n = self.m + 1
        self._memo: tuple | None = None
        self.weights = np.append(at(self.p2).weights[:-1], [1.0, 1.0])

    def fold_period(self, y: np.ndarray) -> int | None:
        return None

    def refresh(self, x: np.ndarray, p1: float, p2: float) -> None:
        """Bordering vectors: the null vectors ``w``, ``v`` at ``(x, p1; p2)``."""
        gx = np.array(self.at(p2).jacobian(x, p1)[0])
        _, v, w = fold_test(gx, self.b, self.c)
        self.b, self.c = _unit(w), _unit(v)

    def _parts(self, y: np.ndarray, p2: float):
        eq = self.at(p2)
        x, p1 = y[:-1], float(y[-1])
        gx, gp = eq.jacobian(x, p1)
        gx, gp = np.array(gx), np.array(gp)
        g, v, w = self._test(gx, (np.asarray(y, float).tobytes(), float(p2)))
        h = FD_STEP * max(1.0, float(np.max(np.abs(x)))) / max(float(np.max(np.abs(v))),
                                                               1e-300)
        gxp, gpp = eq.jacobian(x + h * v, p1)
        gxp, gpp = np.array(gxp), np.array(gpp)
        gxm, gpm = eq.jacobian(x - h * v, p1)
        gx_x = -((gxp.T @ w) - (np.asarray(gxm).T @ w)) / (2 * h)
        g_p1 = -float(w @ (gpp - np.asarray(gpm))) / (2 * h)
        return eq, gx, gp, g, v, w, gx_x, g_p1

    def _test(self, gx: np.ndarray, key: tuple) -> tuple[float, np.ndarray, np.ndarray]:
        """:func:`fold_test` of ``gx`` with the current borders, remembered for ``key``."""
        key = (key, self.b.tobytes(), self.c.tobytes())
        if self._memo is not None and self._memo[0] == key:
            return self._memo[1]
        got = fold_test(gx, self.b, self.c)
        self._memo = (key, got)
        return got

    def residual(self, y: np.ndarray, p2: float) -> np.ndarray:
        eq = self.at(p2)
        x, p1 = y[:-1], float(y[-1])
        gx = np.asarray(eq.jacobian(x, p1)[0])
        g = self._test(gx, (y.tobytes(), float(p2)))[0]
        return np.append(eq.residual(x, p1), g)

    def jacobian(self, y: np.ndarray, p2: float, rows: int | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """``d(G, g)/d(x, p1)`` and ``d(G, g)/dp2`` (the latter by central differences)."""
        eq, gx, gp, g, v, w, gx_x, g_p1 = self._parts(y, p2)
        m = self.m
        a = np.zeros((m + 1, m + 1))
        a[:m, :m] = gx
        a[:m, m] = gp
        a[m, :m] = gx_x
        a[m, m] = g_p1
        # d/dp2: G_p2 and g_p2 = -w^T G_{x p2} v by differences of G and G_x v (no solve)
        lo, hi = self.span(p2, 1e-6 * max(1.0, abs(p2)))
        x, p1 = y[:-1], float(y[-1])
        e_hi, e_lo = self.at(hi), self.at(lo)
        d_g = (np.asarray(e_hi.residual(x, p1)) - np.asarray(e_lo.residual(x, p1))) / (hi - lo)
        d_gx_v = (np.asarray(e_hi.jacobian(x, p1)[0]) @ v
                  - np.asarray(e_lo.jacobian(x, p1)[0]) @ v) / (hi - lo)
        return a, np.append(d_g, -float(w @ d_gx_v))


@dataclass(frozen=True)
class FoldResult:
    """A located fold: state ``x``, parameter ``p``, whether Newton converged, iterations."""

    x: np.ndarray
    p: float
    converged: bool
    iterations: int


def locate_fold(system: FoldSystem, x0: np.ndarray, p0: float, newton: NewtonOptions,
                tangent: np.ndarray | None = None) -> FoldResult:
    """Newton on ``(G, g) = 0`` in ``(x, p)`` at the system's second parameter, from
    ``(x0, p0)`` (module docstring).

    ``tangent`` (the branch's tangent near the fold, state part first) seeds the bordering
    vectors by inverse iteration.  Converged when ``max |G| <= newton.tol`` and the
    parameter's update is below ``1e-12 (1 + |p|)``.

    Examples
    --------
    See :class:`FoldSystem`.
    """
    p2 = system.p2
    y = np.append(np.asarray(x0, dtype=float), float(p0))
    eq = system.at(p2)
    if tangent is not None:
        gx = np.array(eq.jacobian(y[:-1], y[-1])[0])
        system.c, system.b = _null_guess(gx, np.asarray(tangent, dtype=float)[: system.m])
    system.refresh(y[:-1], y[-1], p2)
    m = system.m
    for it in range(1, LOCATE_MAXITER + 1):
        _, gx, gp, g, v, w, gx_x, g_p1 = system._parts(y, p2)
        a = np.zeros((m + 1, m + 1))
        a[:m, :m] = gx
        a[:m, m] = gp
        a[m, :m] = gx_x
        a[m, m] = g_p1
        rhs = -np.append(eq.residual(y[:-1], y[-1]), g)
        try:
            d = np.linalg.solve(a, rhs)
        except np.linalg.LinAlgError:
            return FoldResult(y[:-1], float(y[-1]), False, it)
        if not np.all(np.isfinite(d)):
            return FoldResult(y[:-1], float(y[-1]), False, it)
        y = y + d
        system.b, system.c = _unit(w), _unit(v)
        res = float(np.max(np.abs(eq.residual(y[:-1], y[-1]))))
        if res <= newton.tol and abs(d[-1]) <= 1e-12 * (1 + abs(y[-1])):
            return FoldResult(y[:-1], float(y[-1]), True, it)
    return FoldResult(y[:-1], float(y[-1]), False, LOCATE_MAXITER)
