"""Pseudo-arclength along a curve of folds with one LU factorisation per point.

The unknowns are ``z = (x, p1, p2)``; the equations ``G(x, p1; p2) = 0``, ``g = 0`` (the
test function of :class:`~.locate.FoldSystem`) and the arclength condition.  With the
borders ``b``, ``c`` fixed along a step, the bordered matrix's inverse is expressed through
the regular ``P = G_x + b c^T``:

.. math::

    u = P^{-1} b, \\qquad g = 1 - 1 / (c^T u), \\qquad v = (1 - g) u, \\qquad
    w = (1 - g) P^{-T} c,

and the extended Jacobian ``A = [[G_x, G_p1, G_p2], [g_x, g_p1, g_p2], [t^T]]`` is
``A_P - (b, 0, 0)(c, 0, 0)^T`` with ``A_P`` solved by ``P``'s factors and a 2 x 2 Schur
complement, the rank-one difference by Sherman-Morrison.  The factors are those at the
predictor (``O(h^2)`` from the point the corrector finds): the corrector is a chord Newton
on them, and at the point they give its tangent and the next step's borders (the null
vectors ``w``, ``v``) to that order.  At the corrector's iterates ``g`` is evaluated to a
ten-thousandth of the last residual, ``P u = b`` being solved by iterative refinement
preconditioned with the same factors.  One LU factorisation and three Jacobians per point
besides one Jacobian per iteration, where a dense pseudo-arclength step on the minimally
augmented system needs several of each.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from twistkit.continuation.base import NewtonOptions, StepControl
from twistkit.continuation.locate import FD_STEP, FoldSystem
from twistkit.continuation.oddspace import OddEquations, odd_subspace
from twistkit.errors import ParameterError


def _unit(a: np.ndarray) -> np.ndarray:
    return a / max(float(np.linalg.norm(a)), 1e-300)

__all__ = ["FoldCurvePoint", "trace_fold_curve"]

#: A corrector that converged in at most this many chord iterations lets the step grow.
FAST_ITERS = 8
#: Iterative-refinement steps for ``P(z) u = b`` at a corrector iterate.
REFINE_STEPS = 30


@dataclass
class FoldCurvePoint:
    """One point of a fold curve: ``y = (x, p1)``, the second parameter and the unit
    tangent in ``(x, p1, p2)``."""

    y: np.ndarray
    p2: float
    tangent: np.ndarray


class _Frame:
    """The factors at a point ``z0`` (module docstring)."""

    def __init__(self, system: FoldSystem, z: np.ndarray, prev: np.ndarray,
                 weights: np.ndarray):
        m = system.m
        self.system, self.m = system, m
        x, p1, p2 = z[:m], float(z[m]), float(z[m + 1])
        eq = system.at(p2)
        gx, gp1 = eq.jacobian(x, p1)
        gx, gp1 = np.array(gx), np.array(gp1)
        b, c = system.b, system.c
        self.b, self.c = b, c
        self.lu = sla.lu_factor(gx + np.outer(b, c), check_finite=False)
        u = self.solve(b)
        g = 1.0 - 1.0 / float(c @ u)
        v = (1.0 - g) * u
        w = (1.0 - g) * sla.lu_solve(self.lu, c, trans=1, check_finite=False)
        # the second parameter's derivatives first: at the same (x, p1) the equations of a
        # neighbouring p2 may reuse the Jacobian just built
        lo, hi = system.span(p2, 1e-6 * max(1.0, abs(p2)))
        e_hi, e_lo = system.at(hi), system.at(lo)
        gp2 = (np.asarray(e_hi.residual(x, p1)) - np.asarray(e_lo.residual(x, p1))) / (hi - lo)
        g_p2 = -float(w @ ((np.asarray(e_hi.jacobian(x, p1)[0]) @ v
                            - np.asarray(e_lo.jacobian(x, p1)[0]) @ v) / (hi - lo)))
        h = FD_STEP * max(1.0, float(np.max(np.abs(x)))) / max(float(np.max(np.abs(v))),
                                                               1e-300)
        jp, gpp = eq.jacobian(x + h * v, p1)
        g_x = np.asarray(jp).T @ w
        gpp = np.array(gpp)
        jm, gpm = eq.jacobian(x - h * v, p1)
        g_x = -(g_x - np.asarray(jm).T @ w) / (2 * h)
        g_p1 = -float(w @ (gpp - np.asarray(gpm))) / (2 * h)
        self.v, self.w = v, w
        # the extended matrix: state columns gx, parameter columns E, rows F^T, corner D
        tw = weights * prev
        self.E = np.column_stack([gp1, gp2])
        self.F = np.column_stack([g_x, tw[:m]])
        self.D = np.array([[g_p1, g_p2], [tw[m], tw[m + 1]]])
        self.PE = np.column_stack([self.solve(self.E[:, 0]), self.solve(self.E[:, 1])])
        self.S = self.D - self.F.T @ self.PE
        ub = np.zeros(m + 2)
        ub[:m] = b
        self.yU = self._solve_p(ub)
        self.den = 1.0 - float(c @ self.yU[:m])

    def solve(self, r: np.ndarray) -> np.ndarray:
        return sla.lu_solve(self.lu, r, check_finite=False)

    def _solve_p(self, r: np.ndarray) -> np.ndarray:
        m = self.m
        pr = self.solve(r[:m])
        sp = np.linalg.solve(self.S, r[m:] - self.F.T @ pr)
        return np.concatenate([pr - self.PE @ sp, sp])

    def step(self, r: np.ndarray) -> np.ndarray:
        """``A^{-1} r`` (module docstring)."""
        y = self._solve_p(r)
        return y + self.yU * (float(self.c @ y[: self.m]) / self.den)

    def test(self, gx: np.ndarray, rtol: float = 1e-14) -> float:
        """``g`` at a Jacobian ``gx`` near the frame's: ``P u = b`` by refinement, until the
        update is below ``rtol`` relative to ``u``; ``inf`` where the refinement does not
        contract (the corrector then rejects the step)."""
        b, c = self.b, self.c
        u = self.solve(b)
        last = np.inf
        for _ in range(REFINE_STEPS):
            r = b - (gx @ u + b * float(c @ u))
            du = self.solve(r)
            u = u + du
            size = float(np.max(np.abs(du)))
            if size <= rtol * max(float(np.max(np.abs(u))), 1e-300):
                break
            if not size < last:  # no contraction: ``gx`` is too far from the frame's
                return np.inf
            last = size
        return 1.0 - 1.0 / float(c @ u)


def _residual(system: FoldSystem, frame: _Frame, z: np.ndarray, rtol: float
              ) -> tuple[np.ndarray, float]:
    m = system.m
    x, p1, p2 = z[:m], float(z[m]), float(z[m + 1])
    eq = system.at(p2)
    gres = np.asarray(eq.residual(x, p1))
    g = frame.test(np.asarray(eq.jacobian(x, p1)[0]), rtol)
    return gres, g


def _odd_reduction(system: FoldSystem, y0: np.ndarray, p2: float):
    """``(keep, refl)`` if the fold ``y0 = (v, c, p1)`` is odd under a reflection of the
    ring with ``c = 0`` (``system.reflection(v)`` gives the permutation) and the Jacobian
    there commutes with it, else ``None`` (:func:`~.oddspace.odd_subspace`).  A system has
    ``reflection`` only where the second parameter keeps the symmetry (``b3``: the cubic
    gain is odd), so the whole curve stays in the fixed subspace."""
    if system.reflection is None:
        return None
    m = system.m
    return odd_subspace(system.at(p2), system.reflection, np.asarray(y0[:m]), float(y0[m]))


def _reduced(system: FoldSystem, keep: np.ndarray, refl: np.ndarray) -> FoldSystem:
    size = system.m
    red = FoldSystem(lambda p2: OddEquations(system.at(p2), keep, refl, size),
                     system.b[keep], system.c[keep], system.p2, system.span)
    return red


def trace_fold_curve(system: FoldSystem, y0: np.ndarray, p2: float, sign: float,
                     step: StepControl, newton: NewtonOptions, stop) -> tuple[list, str]:
    """Follow the fold curve from the fold ``y0 = (x, p1)`` at ``p2`` towards ``sign`` in
    the second parameter; ``stop(y, p2)`` returns a message to end it.  Returns the points
    (:class:`FoldCurvePoint`, the first the start) and why the curve ended.

    Examples
    --------
    The folds of ``x^2 + p1 - p2 = 0`` lie on ``p1 = p2``:

    >>> class Parabola:
    ...     n, weights = 1, np.ones(2)
    ...     def __init__(self, p2): self.p2 = p2
    ...     def residual(self, x, p): return np.array([x[0] ** 2 + p - self.p2])
    ...     def jacobian(self, x, p, rows=None): return np.array([[2 * x[0]]]), np.ones(1)
    ...     def fold_period(self, y): return None
    >>> sys = FoldSystem(Parabola, np.ones(1), np.ones(1), 0.0)
    >>> pts, why = trace_fold_curve(sys, np.array([0.0, 0.0]), 0.0, 1.0,
    ...                             StepControl(ds=0.1, max_steps=5), NewtonOptions(),
    ...                             lambda y, p: None)
    >>> len(pts), bool(max(abs(p.y[1] - p.p2) for p in pts) < 1e-10)
    (6, True)
    """
    sym = _odd_reduction(system, np.asarray(y0, float), p2)
    if sym is None:
        return _trace(system, np.asarray(y0, float), p2, sign, step, newton, stop)
    # on the reflection's fixed subspace: half the unknowns, the even modes (the ring's
    # translation among them) left out
    keep, refl = sym
    red = _reduced(system, keep, refl)
    size = system.m

    def full(a: np.ndarray) -> np.ndarray:
        x = np.zeros(size)
        x[keep], x[refl[keep]] = a, -a
        return x

    y0 = np.asarray(y0, float)
    pts, why = _trace(red, np.append(y0[keep], y0[-1]), p2, sign, step, newton,
                      lambda y, q: stop(np.append(full(y[:-1]), y[-1]), q))
    system.b = _unit(full(red.b))
    system.c = _unit(full(red.c))
    return [FoldCurvePoint(np.append(full(t.y[:-1]), t.y[-1]), t.p2,
                           np.concatenate([full(t.tangent[:-2]), t.tangent[-2:]]))
            for t in pts], why


def _trace(system: FoldSystem, y0: np.ndarray, p2: float, sign: float, step: StepControl,
           newton: NewtonOptions, stop) -> tuple[list, str]:
    m = system.m
    wts = np.append(system.weights[:-1], system.weights[-1])
    z = np.append(np.asarray(y0, float), float(p2))
    prev = np.zeros(m + 2)
    prev[-1] = sign
    frame = _Frame(system, z, prev, wts)
    e = np.zeros(m + 2)
    e[-1] = 1.0
    tau = frame.step(e)
    tau /= np.sqrt(float(np.sum(wts * tau * tau)))
    pts = [FoldCurvePoint(z[:-1].copy(), float(z[-1]), tau)]
    system.b = frame.w / max(float(np.linalg.norm(frame.w)), 1e-300)
    system.c = frame.v / max(float(np.linalg.norm(frame.v)), 1e-300)
    h = step.ds
    for _ in range(step.max_steps):
        while True:
            pred = z + h * tau
            frame = _Frame(system, pred, tau, wts)
            got = _correct(system, frame, pred, tau, wts, newton)
            if got is not None:
                break
            h /= 2
            if h < step.ds_min:
                return pts, f"Newton did not converge with ds >= ds_min at p2 = {z[-1]:.6g}"
        z, iters = got
        # the predictor's frame is O(h^2) from the point: its null vectors are the next
        # step's borders, its tangent the point's to that order
        system.b = frame.w / max(float(np.linalg.norm(frame.w)), 1e-300)
        system.c = frame.v / max(float(np.linalg.norm(frame.v)), 1e-300)
        new = frame.step(e)
        tau = new / np.sqrt(float(np.sum(wts * new * new)))
        pts.append(FoldCurvePoint(z[:-1].copy(), float(z[-1]), tau))
        why = stop(z[:-1], float(z[-1]))
        if why:
            return pts, why
        if iters <= FAST_ITERS:
            h = min(1.5 * h, step.ds_max)
    return pts, f"max_steps ({step.max_steps}) reached"


def _correct(system: FoldSystem, frame: _Frame, pred: np.ndarray, tau: np.ndarray,
             wts: np.ndarray, newton: NewtonOptions) -> tuple[np.ndarray, int] | None:
    """Chord Newton from the predictor ``pred`` on the frame's factors."""
    z = pred.copy()
    row = wts * tau
    prev = np.inf
    for it in range(1, 3 * newton.maxiter + 1):
        # g to a ten-thousandth of the last residual: the early iterates need no more
        try:
            gres, g = _residual(system, frame, z, min(1e-8, max(1e-14, 1e-4 * prev)))
        except ParameterError:  # an iterate left the model's range (kappa > 1/2): no step
            return None
        res = max(float(np.max(np.abs(gres))), abs(g))
        if not np.isfinite(res) or (it > 3 and res > 10 * prev):
            return None
        r = np.concatenate([gres, [g, float(row @ (z - pred))]])
        dz = frame.step(-r)
        z = z + dz
        if res <= newton.tol and float(np.max(np.abs(dz))) <= 1e3 * newton.tol + 1e-9:
            return z, it
        prev = res
    return None
