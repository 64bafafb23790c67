"""Exact location of folds on the matrix-free path: Newton on the minimally augmented system
with bordered Krylov solves.

The equations are those of :mod:`twistkit.continuation.locate` (Govaerts 2000): at a fold of
``G(x, p) = 0`` (``x = (v, c)``, ``m = n + 1`` unknowns) the Jacobian ``G_x`` is singular,
which is the zero of the scalar ``g`` of the bordered system

    [[G_x, b], [c^T, 0]] (phi, g) = (0, 1),      [[G_x^T, c], [b^T, 0]] (psi, g) = (0, 1),

regular at the fold when ``b`` and ``c`` approximate the left and right null vectors.  Both
systems are solved by GMRES on the bordered operator: ``G_x`` is itself ``A = dF/dv + c D``
bordered by the phase condition, so each is ``A`` (or ``A^T``,
:meth:`~.operators.Linearisation.transpose`) with two border columns and rows, precondi-
tioned by the block elimination with the circulant ``P`` (``P^T`` for the transpose: the
conjugate symbol).  The derivatives ``g_z = -psi^T G_{xz} phi`` are analytic for the state
(three coupling products, :func:`fold_gradient`) and for ``b1`` / ``b3``, central
differences of ``A phi`` in the parameter otherwise.  Newton on ``(G, g) = 0`` in
``(x, p)`` solves ``[[G_x, G_p], [g_x, g_p]] d = -(G, g)``, the pseudo-arclength operator
with the border row ``(g_x, g_p)``, by the same preconditioned GMRES; ``b`` and ``c`` are
refreshed to ``psi`` and ``phi`` at every iteration.  The fold's parameter is an extremum
along the branch, so an error ``e`` of ``g`` moves it by ``O(e^2)`` only.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from twistkit.continuation.base import NewtonOptions
from twistkit.continuation.jacobian import spectral_derivative
from twistkit.continuation.linalg.operators import (
    CirculantInverse,
    Linearisation,
    bordered_operator,
    bordered_preconditioner,
    circulant_symbol,
)
from twistkit.continuation.locate import LOCATE_MAXITER, FoldResult
from twistkit.continuation.newton import Border

__all__ = ["fold_test", "fold_gradient", "locate_fold", "TEST_RTOL", "REFRESHES"]

#: Relative residual of the GMRES solves of the test function ``g`` and its null vectors.
TEST_RTOL = 1e-11
#: Refreshes of the bordering vectors before Newton starts (from the branch's tangent).
REFRESHES = 2
#: Relative step of the central differences in the parameter (not ``b1`` / ``b3``).
PARAM_STEP = 1e-6


def _unit(a: np.ndarray) -> np.ndarray:
    return a / max(float(np.linalg.norm(a)), 1e-300)


def fold_test(la: Any, rep: Any, y: np.ndarray, b: np.ndarray, c: np.ndarray
              ) -> tuple[float, np.ndarray, np.ndarray] | None:
    """``(g, phi, psi)`` at ``y = (v, c, p)`` with the borders ``b``, ``c`` (module
    docstring) by two preconditioned GMRES solves of the matrix-free linear algebra ``la``;
    ``None`` if a solve fails.

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.continuation.linalg.matrix_free import MatrixFreeLinearAlgebra
    >>> from twistkit.continuation.problem import RelativeEquilibriumProblem
    >>> prob = tk.KuramotoProblem(tk.Params(n=40, q=2, kappa=0.4, b1=0.4), backend="numpy")
    >>> la = MatrixFreeLinearAlgebra()
    >>> rep = RelativeEquilibriumProblem(prob, "b1", 2, linalg=la)
    >>> b = np.append(np.sin(4 * np.pi * rep.x_nodes), 0.0)
    >>> g, phi, psi = fold_test(la, rep, np.zeros(42), b, b)
    >>> phi.shape, bool(np.isfinite(g))
    ((41,), True)
    """
    n = rep.n
    v, cc, p = y[:n], float(y[n]), float(y[n + 1])
    lin = Linearisation(rep, v, cc, p)
    dvv = spectral_derivative(v)
    sym = circulant_symbol(rep, v, cc, p)
    corner = np.array([[0.0, b[n]], [c[n], 0.0]])
    cols = np.column_stack([dvv, b[:n]])
    rows = np.vstack([rep.phase_row, c[:n]])
    rhs = np.zeros(n + 2)
    rhs[-1] = 1.0
    right = la._solve(bordered_operator(lin, cols, rows, corner),
                      bordered_preconditioner(CirculantInverse(sym), cols, rows, corner),
                      rhs, 0.0, TEST_RTOL)
    tcols = np.column_stack([rep.phase_row, c[:n]])
    trows = np.vstack([dvv, b[:n]])
    tcorner = corner.T
    left = la._solve(bordered_operator(lin.transpose, tcols, trows, tcorner),
                     bordered_preconditioner(CirculantInverse(np.conj(sym)), tcols, trows,
                                             tcorner), rhs, 0.0, TEST_RTOL)
    if right is None or left is None:
        return None
    return float(right[-1]), right[:-1], left[:-1]


def fold_gradient(rep: Any, y: np.ndarray, phi: np.ndarray, psi: np.ndarray
                  ) -> np.ndarray:
    """``(g_x, g_p)`` with ``g_z = -psi^T G_{xz} phi`` at ``y = (v, c, p)`` (module
    docstring), a vector of ``n + 2``.

    With ``z = exp(i (theta + v))``, ``a = exp(i sigma) conj(z)`` and ``A^T w = Re(z S(a w))
    - delta w - c D w``, the derivative of ``A^T w`` along ``phi = (u, e)`` is
    ``Re(i u z S(a w)) + Re(z S(-i a u w)) - delta' w - e D w`` with
    ``delta' = Re(-i a u S(z)) + Re(a S(i z u)) + 6 b3 v u``; the phase-condition row does
    not depend on ``x`` and the column ``D v`` contributes ``(D u) . w``.

    Examples
    --------
    See :func:`locate_fold`.
    """
    n = rep.n
    v, cc, p = y[:n], float(y[n]), float(y[n + 1])
    u, e = phi[:n], float(phi[n])
    w = psi[:n]
    lin = Linearisation(rep, v, cc, p)
    z, a, apply = lin.z, lin.a, lin.apply
    prob = rep.model_at(p)
    _, d3 = rep._gain_shift(p)
    b3 = prob.params.b3 + d3
    ddelta = (np.real(-1j * a * u * apply(z)) + np.real(a * apply(1j * z * u))
              + 6.0 * b3 * v * u)
    dat = (np.real(1j * u * z * apply(a * w)) + np.real(z * apply(-1j * a * u * w))
           - ddelta * w)
    dat -= e * spectral_derivative(w)
    gx = -np.append(dat, float(spectral_derivative(u) @ w))
    if rep.param == "b1":  # G_p = -v: G_xp phi = -u
        gp = float(w @ u)
    elif rep.param == "b3":  # G_p = -v^3: G_xp phi = -3 v^2 u
        gp = float(w @ (3.0 * v * v * u))
    else:
        h = PARAM_STEP * max(1.0, abs(p))
        hi, lo = Linearisation(rep, v, cc, p + h), Linearisation(rep, v, cc, p - h)
        gp = -float(w @ (hi(u) - lo(u))) / (2 * h)
    return np.append(gx, gp)


def locate_fold(la: Any, rep: Any, x0: np.ndarray, p0: float, newton: NewtonOptions,
                tangent: np.ndarray) -> FoldResult:
    """Newton on ``(G, g) = 0`` in ``(x, p)`` from ``(x0, p0)`` with the matrix-free linear
    algebra ``la`` (module docstring).

    ``tangent`` (the branch's unit tangent near the fold, ``(x, p)``) gives the first
    bordering vectors, refreshed :data:`REFRESHES` times.  Converged when
    ``max |G| <= newton.tol`` and the parameter's update is below ``1e-12 (1 + |p|)``, as
    :func:`twistkit.continuation.locate.locate_fold`.

    Examples
    --------
    The subcritical branch of the KM (q = 1, b3 = 0) turns at a fold:

    >>> import twistkit as tk
    >>> from twistkit.continuation.linalg.matrix_free import MatrixFreeLinearAlgebra
    >>> from twistkit.continuation.problem import RelativeEquilibriumProblem
    >>> prob = tk.KuramotoProblem(tk.Params(n=60, q=1, kappa=0.4, b3=0.0), backend="numpy")
    >>> la = MatrixFreeLinearAlgebra()
    >>> rep = RelativeEquilibriumProblem(prob, "b1", 1, linalg=la)
    >>> x0 = np.append(0.9 * np.sin(2 * np.pi * rep.x_nodes), 0.0)
    >>> y = la.newton(rep, np.append(x0, 0.3), NewtonOptions(maxiter=30)).y
    >>> tau = np.append(np.sin(2 * np.pi * rep.x_nodes), [0.0, 0.0])
    >>> out = locate_fold(la, rep, y[:-1], float(y[-1]), NewtonOptions(tol=1e-12), tau)
    >>> out.converged, round(out.p, 6)
    (True, 0.311879)
    """
    n = rep.n
    y = np.append(np.asarray(x0, dtype=float), float(p0))
    b = c = _unit(np.asarray(tangent, dtype=float)[: n + 1])
    for _ in range(REFRESHES):
        got = fold_test(la, rep, y, b, c)
        if got is None:
            return FoldResult(y[:-1], float(y[-1]), False, 0)
        b, c = _unit(got[2]), _unit(got[1])
    for it in range(1, LOCATE_MAXITER + 1):
        got = fold_test(la, rep, y, b, c)
        if got is None:
            return FoldResult(y[:-1], float(y[-1]), False, it)
        g, phi, psi = got
        grad = fold_gradient(rep, y, phi, psi)
        op, pre = la._system(rep, y, Border(grad, 0.0))
        rhs = -np.append(rep.residual(y[:-1], y[-1]), g)
        d = la._solve(op, pre, rhs, 0.01 * newton.tol)
        if d is None:
            return FoldResult(y[:-1], float(y[-1]), False, it)
        y = y + d
        b, c = _unit(psi), _unit(phi)
        res = float(np.max(np.abs(rep.residual(y[:-1], y[-1]))))
        if not np.isfinite(res):
            return FoldResult(y[:-1], float(y[-1]), False, it)
        if res <= newton.tol and abs(d[-1]) <= 1e-12 * (1 + abs(y[-1])):
            return FoldResult(y[:-1], float(y[-1]), True, it)
    return FoldResult(y[:-1], float(y[-1]), False, LOCATE_MAXITER)
