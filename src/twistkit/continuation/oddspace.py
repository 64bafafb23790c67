"""Branches on the fixed subspace of the ring's reflection: half the unknowns.

At sigma = 0 the field of a ring commutes with the reflection ``x -> 2 x_c - x`` of its
nodes combined with ``v -> -v``; the branches bifurcating from a twisted state are odd
under it (``v_k' = -v_k``) with ``c = 0``.  Newton's method and the tangents along such a
branch need only one node of each pair ``{k, k'}``: :class:`OddEquations` are the branch
equations there (about ``N / 2`` unknowns, so a dense LU costs an eighth; a mode-``l``
branch, which also repeats after ``N / l`` nodes, is folded to one period as well), and
:func:`odd_subspace` says where they apply (the state odd, ``c = 0``, the Jacobian
commuting with the reflection, checked on a probe vector).  Fold curves in ``b3``
(:func:`~.foldcurve.trace_fold_curve`) and one-parameter branches
(:mod:`~.driver`) are traced on it; the spectra and test functions of their points are
computed from the full Jacobian (split into its even and odd parts,
:func:`~.problem.rightmost_symmetric`), so an instability that breaks the symmetry is
still seen.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["OddEquations", "odd_subspace", "SYMMETRIC_C"]

#: ``|c|`` below which a branch's state is an equilibrium (as in :mod:`.problem`).
SYMMETRIC_C = 1e-12


def odd_subspace(equations, reflection: Callable[[np.ndarray], np.ndarray | None],
                 x: np.ndarray, p: float) -> tuple[np.ndarray, np.ndarray] | None:
    """``(keep, refl)`` if the point ``x = (v, c)`` at ``p`` of ``equations`` lies on the
    reflection's fixed subspace with ``c = 0`` (``reflection(v)``: the node permutation
    under which ``v`` is odd, or ``None``) and their Jacobian there commutes with the
    reflection, else ``None``.  ``keep`` are the nodes ``k < refl[k]``, one of each pair.

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.continuation.problem import RelativeEquilibriumProblem
    >>> prob = tk.KuramotoProblem(tk.Params(n=12, q=1, kappa=0.4, b1=0.2, b3=0.1),
    ...                           backend="numpy")
    >>> rep = RelativeEquilibriumProblem(prob, "b1", 1)
    >>> refl = (-np.arange(1, 13)) % 12 - 1  # the node at -x_k (x_k = k / 12)
    >>> v = 0.1 * np.sin(2 * np.pi * np.arange(1, 13) / 12)  # odd
    >>> keep, _ = odd_subspace(rep, rep.reflection, np.append(v, 0.0), 0.2)
    >>> keep.tolist()
    [0, 1, 2, 3, 4]
    >>> odd_subspace(rep, rep.reflection, np.append(v + 0.01, 0.0), 0.2) is None
    True
    """
    x = np.asarray(x, dtype=float)
    m = x.size
    if abs(float(x[m - 1])) > SYMMETRIC_C:
        return None
    refl = reflection(x[: m - 1])
    if refl is None:
        return None
    # the equations must commute with the reflection: J maps an odd vector to an odd one
    r = np.zeros(m)
    r[: m - 1] = np.sin(np.arange(1, m))
    r[: m - 1] -= r[: m - 1][refl]
    jr = np.asarray(equations.jacobian(x, float(p))[0]) @ r
    scale = max(float(np.max(np.abs(jr))), 1e-300)
    if float(np.max(np.abs(jr[: m - 1][refl] + jr[: m - 1]))) > 1e-9 * scale or abs(
            float(jr[m - 1])) > 1e-9 * scale:
        return None
    idx = np.arange(refl.size)
    return idx[idx < refl], refl


class OddEquations:
    """The equations of a branch ``x = (v, c)`` restricted to the states odd under a
    reflection of the ring (``v[refl] = -v``, ``c = 0``): the unknowns are ``a = v[keep]``,
    one node of each pair ``{k, refl[k]}`` (a node its own image carries ``v = 0``).  The
    field maps these states to odd ones, so ``G[keep]`` is all of ``G`` there, and the
    Jacobian is ``J[keep][:, keep] - J[keep][:, refl[keep]]``.

    With ``period = m`` the states also repeat after ``m`` of the ``N = l m`` nodes (the
    ``Z_l`` symmetry of a mode-``l`` branch): ``keep`` and the images are then nodes of the
    first period (the reflection taken mod ``m``), the state is the odd period tiled ``l``
    times, and the Jacobian's columns are first summed over the ``l`` copies (Bloch block
    0, ``B = sum_s J[:, s m:(s+1) m]``): ``B[keep][:, keep] - B[keep][:, image]``, about
    ``m / 2`` unknowns.

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.continuation.problem import RelativeEquilibriumProblem
    >>> prob = tk.KuramotoProblem(tk.Params(n=12, q=2, kappa=0.4, b1=0.2), backend="numpy")
    >>> rep = RelativeEquilibriumProblem(prob, "b1", 2)
    >>> refl = (-np.arange(1, 13)) % 12 - 1
    >>> eq = OddEquations(rep, np.array([0, 1]), refl, 13, period=6)
    >>> eq.full(np.array([1.0, 2.0]))[:12].tolist()  # odd about node 2, period 6
    [1.0, 2.0, 0.0, -2.0, -1.0, 0.0, 1.0, 2.0, 0.0, -2.0, -1.0, 0.0]
    """

    def __init__(self, eq, keep: np.ndarray, refl: np.ndarray, size: int,
                 period: int | None = None):
        m = size - 1 if period is None else int(period)
        self.copies = 1 if period is None else (size - 1) // m
        self.period = m
        self.eq, self.keep, self.image, self.size = eq, keep, refl[keep] % m, size
        self.n = r = keep.size
        # the arclength weights: each unknown stands for two nodes in each copy
        self.weights = np.append(2 * self.copies * np.asarray(eq.weights)[keep], 1.0)
        # on an equispaced ring the kept nodes are the first r and their images a
        # descending run: then only r rows of the Jacobian are built, read as views
        self._rows = r if np.array_equal(keep, np.arange(r)) else None
        i0 = int(self.image[0]) if r else 0
        self._cols: tuple[slice, slice] | None = None
        if self._rows is not None and r and np.array_equal(self.image, i0 - np.arange(r)) \
                and i0 - r >= -1:
            self._cols = (slice(0, r), slice(i0, i0 - r if i0 - r >= 0 else None, -1))

    def full(self, a: np.ndarray) -> np.ndarray:
        one = np.zeros(self.period)
        one[self.keep] = a
        one[self.image] = -a
        x = np.zeros(self.size)
        x[: self.period * self.copies] = np.tile(one, self.copies)
        return x

    def residual(self, a: np.ndarray, p: float) -> np.ndarray:
        return np.asarray(self.eq.residual(self.full(a), p))[self.keep]

    def jacobian(self, a: np.ndarray, p: float, rows: int | None = None):
        gx, gp = self.eq.jacobian(self.full(a), p, self._rows)
        gp = np.asarray(gp)[self.keep]
        top = np.asarray(gx)[: self.n] if self._rows is not None else np.asarray(gx)[self.keep]
        if self.copies > 1:  # Bloch block 0: the columns summed over the copies
            m = self.period
            top = top[:, : m * self.copies].reshape(top.shape[0], self.copies, m).sum(axis=1)
        if self._cols is not None:
            return top[:, self._cols[0]] - top[:, self._cols[1]], gp
        return top[:, self.keep] - top[:, self.image], gp

    def fold_period(self, y: np.ndarray) -> int | None:
        return None
