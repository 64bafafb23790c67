"""The linear algebra of continuation, a pluggable object: dense or matrix-free.

Every linear-algebra object offers the same four operations on the equations of a branch
(:class:`~twistkit.continuation.problem.RelativeEquilibriumProblem`), which the algorithms
(:mod:`~twistkit.continuation.palc`, :mod:`~twistkit.continuation.newton`) and the event
detectors reach only through it (:class:`LinearAlgebra`):

* ``newton``: Newton on the bordered system (pseudo-arclength hyperplane, prescribed
  amplitude or fixed parameter);
* ``tangent``: the unit tangent of the branch;
* ``spectrum``: the leading co-moving eigenvalues, the translation mode removed (the test
  functions of the bifurcation detector and the stability of every point);
* ``floquet``: Floquet multipliers of a rotating wave (the period-doubling and torus
  test functions).

:class:`~.dense.DenseLinearAlgebra` forms ``N x N`` Jacobians (LU, LAPACK);
:class:`~.matrix_free.MatrixFreeLinearAlgebra` uses only Jacobian-vector products
(GMRES with a circulant preconditioner, Lanczos / Arnoldi on the Bloch blocks).
:func:`linear_algebra_for` picks one by size: dense up to :data:`CROSSOVER_N` unknowns,
matrix-free above.
"""

from __future__ import annotations

import contextlib
from typing import Any, Protocol

import numpy as np

from twistkit.errors import ParameterError

__all__ = ["LinearAlgebra", "DenseJacobianError", "LINEAR_ALGEBRA_CHOICES", "CROSSOVER_N",
           "linear_algebra_for", "check_linear_algebra"]

#: Values of the ``linear_algebra`` option.
LINEAR_ALGEBRA_CHOICES = ("auto", "dense", "matrix-free")

#: Unknowns (KM nodes or CL collocation points) up to which ``auto`` picks the dense linear
#: algebra.  Measured on the fig:5a4 branch of the KM (q = 2, kappa = 0.4, sigma = 0,
#: b3 = 0.5, 21 user points, the whole continuation both ways in turn,
#: ``benchmarks/bench_continuation_agreement.py``): at n = 1000 the dense path is faster
#: (8.1 s against 10.6 s on a shared machine), at n = 2000 the matrix-free one (4.5 s
#: against 4.9 s of CPU time); the dense point costs ``O((n / l)^3)`` on the Bloch blocks,
#: the matrix-free one ``O(n)`` per product.  The crossover lies between the two; the
#: dense path is exact to rounding, so ties go to it.
CROSSOVER_N = 1500


class DenseJacobianError(RuntimeError):
    """A dense ``N x N`` Jacobian was asked for on the matrix-free path."""


class LinearAlgebra(Protocol):
    """What continuation asks of its linear algebra (module docstring)."""

    #: Whether the object forms no ``N x N`` matrix.
    matrix_free: bool
    #: Its value of the ``linear_algebra`` option.
    name: str

    def newton(self, rep: Any, y0: np.ndarray, newton: Any, border: Any = None,
               factors: Any = None, fold: tuple[int, int] | None = None) -> Any:
        """Newton on ``G = 0`` and the border equation (fixed ``p`` without one)."""
        ...

    def tangent(self, rep: Any, y: np.ndarray, prev: np.ndarray,
                fold: tuple[int, int] | None) -> tuple[np.ndarray, Any]:
        """Unit tangent at ``y`` oriented like ``prev``, and factors for the next corrector
        (``None`` if there are none)."""
        ...

    def spectrum(self, rep: Any, x: np.ndarray, p: float) -> Any:
        """The co-moving :class:`~twistkit.continuation.points.Spectrum` at ``(x, p)``."""
        ...

    def floquet(self, rep: Any, x: np.ndarray, p: float, blocks: list[int] | None = None
                ) -> Any:
        """Floquet multipliers of a rotating wave, ``None`` for an equilibrium."""
        ...

    def estimates(self) -> contextlib.AbstractContextManager[None]:
        """A context within which :meth:`spectrum` may return a cheaper estimate (for the
        traced points of a branch; the dense path computes in full)."""
        ...


def check_linear_algebra(choice: str) -> str:
    """``choice`` if it is one of :data:`LINEAR_ALGEBRA_CHOICES`, else
    :class:`~twistkit.errors.ParameterError`.

    Examples
    --------
    >>> check_linear_algebra("auto")
    'auto'
    """
    if choice not in LINEAR_ALGEBRA_CHOICES:
        raise ParameterError("linear_algebra", choice, "auto, dense or matrix-free")
    return choice


def linear_algebra_for(choice: str, n: int) -> LinearAlgebra:
    """The linear-algebra object of the option value ``choice`` for ``n`` unknowns:
    ``"auto"`` is dense up to :data:`CROSSOVER_N` and matrix-free above.

    Examples
    --------
    >>> linear_algebra_for("auto", 200).name, linear_algebra_for("auto", 10**5).name
    ('dense', 'matrix-free')
    """
    from twistkit.continuation.linalg.dense import DenseLinearAlgebra
    from twistkit.continuation.linalg.matrix_free import MatrixFreeLinearAlgebra

    check_linear_algebra(choice)
    if choice == "auto":
        choice = "dense" if n <= CROSSOVER_N else "matrix-free"
    return DenseLinearAlgebra() if choice == "dense" else MatrixFreeLinearAlgebra()
