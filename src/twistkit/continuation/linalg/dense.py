"""Dense linear algebra of continuation: LU of the bordered Jacobian (on the fixed subspace
of the ``Z_l`` symmetry) and LAPACK eigenvalues of the Bloch blocks, as before the choice
existed (:mod:`twistkit.continuation.newton`, :meth:`.problem.RelativeEquilibriumProblem.
dense_spectrum`)."""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import numpy as np

from twistkit.continuation.base import NewtonOptions
from twistkit.continuation.floquet import Multipliers
from twistkit.continuation.newton import (
    Border,
    BorderedFactors,
    NewtonResult,
    bordered_tangent,
    dense_bordered_newton,
)

__all__ = ["DenseLinearAlgebra"]


@dataclass(frozen=True)
class DenseLinearAlgebra:
    """Dense LU and LAPACK eigenvalues: ``O(N^2)`` memory and ``O(N^3)`` work per point
    (``N / l`` on the symmetric subspace), exact to rounding.

    Examples
    --------
    >>> DenseLinearAlgebra().matrix_free, DenseLinearAlgebra().name
    (False, 'dense')
    """

    matrix_free = False
    name = "dense"

    def newton(self, rep, y0: np.ndarray, newton: NewtonOptions, border: Border | None = None,
               factors: BorderedFactors | None = None, fold: tuple[int, int] | None = None
               ) -> NewtonResult:
        """Bordered Newton with LU factors (:func:`~.newton.dense_bordered_newton`)."""
        return dense_bordered_newton(rep, y0, newton, border, factors, fold)

    def tangent(self, rep, y: np.ndarray, prev: np.ndarray, fold: tuple[int, int] | None
                ) -> tuple[np.ndarray, BorderedFactors]:
        """Unit tangent and the LU factors of its bordered matrix
        (:func:`~.newton.bordered_tangent`)."""
        gx, gp = rep.jacobian(y[:-1], y[-1], rows=None if fold is None else fold[1])
        return bordered_tangent(gx, gp, prev, rep.weights, fold)

    def spectrum(self, rep, x: np.ndarray, p: float):
        """The co-moving spectrum by dense eigensolvers (:meth:`dense_spectrum`)."""
        return rep.dense_spectrum(x, p)

    def floquet(self, rep, x: np.ndarray, p: float, blocks: list[int] | None = None
                ) -> Multipliers | None:
        """Floquet multipliers from the dense Bloch blocks."""
        return rep.dense_floquet(x, p, blocks)

    def estimates(self) -> contextlib.AbstractContextManager[None]:
        """No estimates: the dense spectrum is exact and as cheap either way."""
        return contextlib.nullcontext()
