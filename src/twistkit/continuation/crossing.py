"""The twisted state's crossing of one mode as equations in a second parameter, and the
model at a value of that parameter (shared by :mod:`.curves` and :mod:`.codim2`).

At the twisted state ``v = 0`` the linearisation is circulant: each Fourier mode ``l`` is its
own block, so the minimally augmented system of the crossing of mode ``l`` is the scalar
equation ``Re lambda_l(b1; p2) = 0`` of the exact spectrum
(:func:`~twistkit.continuation.twisted.twisted_spectrum`); the gain enters it only as
``-b1``.
"""

from __future__ import annotations

import numpy as np

from twistkit.continuation.problem import RelativeEquilibriumProblem
from twistkit.continuation.twisted import twisted_spectrum
from twistkit.models.base import Problem

__all__ = ["TwistedCrossing", "problem_at", "step_span", "CubicShift", "ModelFamily"]


def problem_at(problem: Problem, name: str, value: float) -> Problem:
    """``problem`` with the second parameter ``name`` at ``value`` (``delay`` is not a model
    parameter: the problem itself)."""
    if name == "delay":
        return problem
    return problem.with_params(problem.params.replace(**{name: float(value)}))


def step_span(name: str, p: float, h: float) -> tuple[float, float]:
    """The two values of a difference quotient in ``name`` around ``p``: ``p -+ h``, made
    one-sided at the ends of the parameter's range (b3 >= 0, kappa <= 1/2)."""
    if name in ("b3", "delay") and p - h < 0:
        return p, p + h
    if name == "kappa" and p + h > 0.5:
        return p - h, p
    return p - h, p + h


class TwistedCrossing:
    """``Re lambda_l(b1; p2) = 0``: the crossing of mode ``l`` of the twisted state, as
    :class:`~.base.BranchEquations` with state ``(b1,)`` and parameter ``p2``.

    Examples
    --------
    >>> import twistkit as tk
    >>> eq = TwistedCrossing(tk.ContinuumProblem(tk.Params(q=1, kappa=0.4), modes=32),
    ...                      "sigma", 1)
    >>> abs(float(eq.residual(np.array([eq.critical(0.0)]), 0.0)[0])) < 1e-14
    True
    """

    n = 1
    weights = np.ones(2)

    def __init__(self, problem: Problem, param2: str, mode: int):
        self.problem, self.param2, self.mode = problem, param2, int(mode)
        self._memo: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    def eigenvalue(self, b1: float, p2: float, mode: int | None = None) -> complex:
        """``lambda_l(b1; p2)`` of the twisted state ``v = 0``: ``lambda_l(0; p2) - b1``."""
        lam, modes = self._spectrum(p2)
        l = self.mode if mode is None else mode
        return complex(lam[int(np.flatnonzero(modes == l)[0])]) - b1

    def _spectrum(self, p2: float) -> tuple[np.ndarray, np.ndarray]:
        key = float(p2)
        got = self._memo.get(key)
        if got is None:
            if len(self._memo) > 16:
                self._memo.clear()
            prob = problem_at(self.problem, self.param2, key)
            got = self._memo[key] = twisted_spectrum(prob, "b1", 0.0)
        return got

    def critical(self, p2: float, mode: int | None = None) -> float:
        """``b1`` where mode ``mode`` crosses at ``p2`` (the twisted state ``v = 0``: the gain
        enters the spectrum only as ``-b1``)."""
        return self.eigenvalue(0.0, p2, mode).real

    def residual(self, x: np.ndarray, p: float) -> np.ndarray:
        return np.array([self.eigenvalue(float(x[0]), p).real])

    def jacobian(self, x: np.ndarray, p: float, rows: int | None = None):
        h1, h2 = 1e-6, 1e-6 * max(1.0, abs(p))
        b = float(x[0])
        d1 = (self.eigenvalue(b + h1, p).real - self.eigenvalue(b - h1, p).real) / (2 * h1)
        lo, hi = step_span(self.param2, p, h2)
        d2 = (self.eigenvalue(b, hi).real - self.eigenvalue(b, lo).real) / (hi - lo)
        return np.array([[d1]]), np.array([d2])

    def fold_period(self, y: np.ndarray) -> int | None:
        return None

    def rival(self, p2: float) -> tuple[float, int]:
        """The largest crossing gain of the other modes at ``p2`` and its mode."""
        lam, modes = self._spectrum(p2)
        l = np.minimum(modes, self.problem.n - modes)
        keep = (l != 0) & (l != self.mode)
        i = int(np.argmax(np.where(keep, lam.real, -np.inf)))
        return float(lam[i].real), int(l[i])


class CubicShift:
    """The equations of ``rep`` (built at ``b3 = b3_0``) at another ``b3``: the cubic gain
    enters the field only as ``-(b3 - b3_0) v^3``, also outside ``b3 >= 0`` (a predictor
    may step there)."""

    def __init__(self, rep: RelativeEquilibriumProblem, shift: float):
        self.rep, self.shift = rep, float(shift)
        self.n, self.weights = rep.n, rep.weights

    def residual(self, x: np.ndarray, p: float) -> np.ndarray:
        out = np.array(self.rep.residual(x, p))
        out[:-1] -= self.shift * x[:-1] ** 3
        return out

    def jacobian(self, x: np.ndarray, p: float, rows: int | None = None):
        gx, gp = self.rep.jacobian(x, p, rows)
        gx = np.array(gx)
        k = self.n if rows is None else int(rows)
        gx[np.arange(k), np.arange(k)] -= 3 * self.shift * x[:k] ** 2
        return gx, gp

    def fold_period(self, y: np.ndarray) -> int | None:
        return None


class ModelFamily:
    """The bifurcating branch's equations in ``b1`` at each value of the second parameter
    (a few cached: the finite differences in ``p2`` ask for neighbouring values; in ``b3``
    one set of equations with the cubic gain shifted, :class:`CubicShift`)."""

    def __init__(self, problem: Problem, param2: str, mode: int, lattice: str):
        self.problem, self.param2, self.mode, self.lattice = problem, param2, mode, lattice
        self._cache: dict[float, RelativeEquilibriumProblem] = {}
        self._base = RelativeEquilibriumProblem(problem, "b1", mode, lattice=lattice)

    def __call__(self, p2: float):
        p2 = float(p2)
        if self.param2 == "b3":
            return CubicShift(self._base, p2 - self.problem.params.b3)
        rep = self._cache.get(p2)
        if rep is None:
            if len(self._cache) > 6:
                self._cache.clear()
            rep = RelativeEquilibriumProblem(problem_at(self.problem, self.param2, p2), "b1",
                                             self.mode, lattice=self.lattice)
            self._cache[p2] = rep
        return rep

    def reflection(self, v: np.ndarray) -> np.ndarray | None:
        """The node permutation of a reflection of the ring under which ``v`` is odd, where
        the second parameter keeps that symmetry (``b3``: the cubic gain is odd in ``v``),
        else ``None`` (a fold curve in ``b3`` may then work on the fixed subspace)."""
        return self._base.reflection(v) if self.param2 == "b3" else None
