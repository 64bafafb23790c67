"""Branch switching: onto the branch bifurcating from the twisted state, and at a branch point.

At a crossing of the twisted state (mode ``l``) the kernel is spanned by ``cos(2 pi l x)`` and
``sin(2 pi l x)`` (two-dimensional: the modes ``+-l``).  The translation symmetry maps one
onto the other, so the representative ``a sin(2 pi l x)`` is taken, with the phase condition
``<cos(2 pi l x), v> = 0`` that keeps it.  The first two points are solved with the
amplitude ``a`` prescribed instead of the parameter (``a = amplitude0`` and ``2 amplitude0``;
the parameter is an unknown, so sub- and supercritical branches are found alike), starting
from ``v = a sin(2 pi l x)``, ``c = -Im(lambda_l) / (2 pi l)`` (the phase speed of the
critical eigenmode ``exp(2 pi i l x + lambda_l t)``) and ``p = p*``.  Their secant is the
first tangent (:func:`switch_branch`).

At a simple branch point of a traced branch ``[G_x, G_p]`` has a two-dimensional kernel; the
right singular vector of its second smallest singular value, made ``W``-orthogonal to the
traced branch's tangent, is the direction of the other branch (Keller's perpendicular
switch, :func:`switch_secondary`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from twistkit.continuation.base import NewtonOptions, StartPoint
from twistkit.continuation.branches import Event
from twistkit.continuation.linalg import linear_algebra_for
from twistkit.continuation.newton import Border, bordered_newton, periodic_fold
from twistkit.continuation.options import ContinuationOptions
from twistkit.continuation.problem import RelativeEquilibriumProblem
from twistkit.continuation.twisted import twisted_offset, twisted_spectrum
from twistkit.models.base import Problem

__all__ = ["BranchStart", "switch_branch", "switch_secondary"]


@dataclass(frozen=True)
class BranchStart:
    """Where a new branch starts: its equations, the points before the start (part of the
    branch, not traced) and the start point with its tangent."""

    equations: RelativeEquilibriumProblem
    head: tuple[tuple[np.ndarray, float], ...]
    start: StartPoint

    @property
    def points(self) -> list[tuple[np.ndarray, float]]:
        """The head and the start point, ``(x, p)`` each."""
        return [*self.head, (self.start.x, self.start.p)]


def switch_branch(problem: Problem, opts: ContinuationOptions, event: Event
                  ) -> BranchStart | None:
    """The start of the branch bifurcating from the twisted state at ``event`` (module
    docstring); ``None`` if Newton failed.

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.continuation.twisted import first_instability
    >>> prob = tk.ContinuumProblem(tk.Params(q=2, kappa=0.4, b3=0.5), modes=32)
    >>> opts = ContinuationOptions(start=0.6, stop=0.4)
    >>> got = switch_branch(prob, opts, first_instability(prob, opts))
    >>> [round(got.equations.r(x), 3) for x, _ in got.points]
    [0.02, 0.04]
    """
    if event.mode is None:
        raise ValueError("branch switching needs the critical mode of the event")
    sw = opts.switching
    rep = RelativeEquilibriumProblem(problem, opts.param, event.mode, lattice=sw.lattice,
                                     linalg=linear_algebra_for(opts.linear_algebra, problem.n))
    amp0 = float(sw.amplitude0)
    tol = opts.newton.tol
    lam, modes = twisted_spectrum(problem, opts.param, event.value, tol)
    i = int(np.flatnonzero(modes == event.mode)[0])
    c0 = -float(lam[i].imag) / (2 * np.pi * event.mode)
    ang = 2 * np.pi * event.mode * (rep.x_nodes - rep.center)
    # the twisted state there (v = 0, or its uniform lag behind the target)
    lag = twisted_offset(problem, opts.param, event.value, tol)
    pts = []
    guess = np.append(np.append(lag + amp0 * np.sin(ang), c0), event.value)
    row = np.append(np.append(rep.amp_row, 0.0), 0.0)
    newton = dataclasses.replace(opts.newton, maxiter=3 * opts.newton.maxiter)
    for a in (amp0, 2 * amp0):
        # scale the mode-l part only and add the lag (the amplitude does not see it)
        guess[:-2] -= lag
        guess[:-2] *= a / max(rep.amplitude(guess[:-1]), 1e-300)
        guess[:-2] += lag
        got = bordered_newton(rep, guess, newton, Border(row, a),
                              fold=periodic_fold(guess, rep.n, rep.fold_period(guess)))
        if not got.converged:
            return None
        pts.append((got.y[:-1].copy(), float(got.y[-1])))
        guess = got.y.copy()
    (x1, p1), (x2, p2) = pts
    return BranchStart(rep, ((x1, p1),), StartPoint(x2, p2, np.append(x2 - x1, p2 - p1)))


def switch_secondary(rep: RelativeEquilibriumProblem, step_ds: float, newton: NewtonOptions,
                     bp: StartPoint) -> BranchStart | None:
    """The start of the branch crossing the traced one at the branch point ``bp`` (its
    state, parameter and the traced branch's tangent there; module docstring).

    The point ``y + h phi`` is corrected on the hyperplane ``<phi, .>_W = h`` for
    ``h = step_ds`` and ``step_ds / 4``; ``None`` if Newton fails or falls back onto the
    traced branch.
    """
    x, p, tangent = bp.x, bp.p, bp.tangent
    y = np.append(x, p)
    gx, gp = rep.jacobian(x, p)
    full = np.column_stack([gx, gp])
    w = rep.weights
    sq = np.sqrt(w)
    # SVD in the W-weighted coordinates, so "orthogonal" means W-orthogonal
    _, _, vt = np.linalg.svd(full / sq[None, :])
    basis = vt[-2:].T / sq[:, None]
    t = tangent / np.sqrt(np.sum(w * tangent * tangent))
    cand = [b - np.sum(w * b * t) * t for b in basis.T]
    phi = max(cand, key=lambda b: np.sum(w * b * b))
    phi = phi / np.sqrt(np.sum(w * phi * phi))
    for h in (step_ds, step_ds / 4):
        pred = y + h * phi
        row = w * phi
        got = bordered_newton(rep, pred, newton, Border(row, float(row @ pred)))
        if not got.converged:
            continue
        off = got.y - y
        along = np.sum(w * off * t)
        across = np.sqrt(max(np.sum(w * off * off) - along**2, 0.0))
        if across > 0.5 * h:  # really left the traced branch
            return BranchStart(rep, ((x, p),), StartPoint(got.y[:-1], float(got.y[-1]), phi))
    return None
