"""Continuum limit on a general graphon ``W(x, y)`` by Nystrom quadrature, and its networks.

For a graphon that is not translation invariant (e.g. ``1 - max(x, y)`` or a stochastic
block graphon) the CL eq. (6),

    du/dt(x) = omega + int_0^1 W(x, y) sin(u(y) - u(x) + sigma) dy + b1 (hat u - u)
               + b3 (hat u - u)^3,

is no longer diagonal in Fourier space.  The Nystrom method replaces the integral by the
midpoint rule on ``M`` nodes ``x_i = (i + 1/2)/M`` (weights ``1/M``), which is the KM on the
weighted graph ``w_ij = W(x_i, x_j)``: one dense BLAS product per evaluation, O(M^2)
(:class:`GraphonContinuumProblem`).  The midpoint rule is ``O(M^-2)`` for a ``W`` that is
smooth on each side of the diagonal (a kink on ``x = y`` such as ``1 - max(x, y)``'s is
integrated with the same order); a jump off the node lattice is ``O(1/M)``.

The twisted state is then not an exact solution: the target rotates with
``Omega = omega + int int W(x, y) sin(2 pi q (y - x) + sigma) dy dx`` (the node average, as
:class:`~twistkit.model.KuramotoProblem` does for non-circulant graphs) and
``target_residual = max_i |omega + (twisted sum)_i - Omega|`` is reported, as for random
graphs.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.graphs.couplings import Coupling, DenseCoupling, LowRankCoupling, low_rank_factors
from twistkit.graphs.graphons import parse_graphon
from twistkit.models.base import (
    FeedbackSplit,
    KernelSpec,
    Symmetry,
    TargetFrame,
    feedback_field,
    feedback_jvp,
    jacobian_operator,
)
from twistkit.params import Params
from twistkit.registry import check_backend

if TYPE_CHECKING:  # SciPy's sparse linear algebra loads only when an operator is built
    from scipy.sparse.linalg import LinearOperator

__all__ = ["GraphonContinuumProblem"]


class GraphonContinuumProblem(TargetFrame):
    """The CL on a graphon by Nystrom (midpoint) quadrature on ``modes`` nodes.

    Parameters
    ----------
    params : Params
        Model parameters (``n`` and ``kappa`` are not used).
    graphon : Graphon or str
        The graphon (or an expression in ``x, y``, :func:`parse_graphon`).
    modes : int
        Number of quadrature nodes ``M >= 8``.
    low_rank : bool or None
        Use a rank-``r`` factorisation of the Nystrom matrix (:func:`low_rank_factors`,
        O(M r) per product) when one exists with ``r <= M/8``: ``None`` (default) if found,
        ``True`` requires it, ``False`` keeps the dense BLAS product.

    Examples
    --------
    >>> import twistkit as tk
    >>> prob = GraphonContinuumProblem(tk.Params(q=1, b1=0.1), "1 - max(x, y)", modes=64)
    >>> prob.rhs(0.0, np.zeros(64)).shape
    (64,)
    """

    node_offset = 0.5  # nodes at x_i = (i + 1/2) / M
    space = "x"
    continuous_parameters: tuple[str, ...] = ("b1", "b3", "sigma", "omega")

    def __init__(self, params: Params, graphon: Any, modes: int = 512,
                 low_rank: bool | None = None, backend: str | None = None):
        self.backend = check_backend(backend)
        if isinstance(modes, bool) or not isinstance(modes, int | np.integer) or modes < 8:
            raise ParameterError("modes", modes, "an integer modes >= 8")
        if modes <= 2 * params.q:
            raise ParameterError("modes", modes, f"modes > 2 q (q = {params.q})")
        self.graphon = parse_graphon(graphon)
        self.params = params
        self.modes = self.n = int(modes)
        self.x = (np.arange(self.modes) + 0.5) / self.modes
        self.theta = 2 * np.pi * params.q * self.x
        w = self.graphon(self.x[:, None], self.x[None, :])
        if not np.all(np.isfinite(w)) or w.min() < 0:
            raise ParameterError("graphon", self.graphon.name, "finite values W >= 0",
                                 "invalid on the nodes")
        #: The Nystrom operator: ``(1/M) sum_j W(x_i, x_j) z_j``.
        self.coupling: Coupling = DenseCoupling(w, circulant=False)
        if low_rank is not False:
            factors = low_rank_factors(w)
            if factors is not None:
                self.coupling = LowRankCoupling(*factors)
            elif low_rank:
                raise ParameterError("low_rank", True, "a graphon of numerical rank <= M/8",
                                     "not low rank")
        sums = self.coupling.twisted_sums(params.q, params.sigma)
        self.Omega = self.Omega_D = float(params.omega + np.mean(sums))
        self.target_residual = float(np.max(np.abs(params.omega + sums - self.Omega)))
        #: ``omega - Omega``: the constant term of the vector field in the target frame.
        self.drift = params.omega - self.Omega
        self._eis = np.exp(1j * params.sigma)
        self.symmetry = Symmetry("none", reflection=False, offset=0)

    def rhs(self, t: float, v: np.ndarray) -> np.ndarray:
        """``dv/dt`` of the deviation from the target (works on ``(..., M)`` arrays)."""
        p = self.params
        z = np.exp(1j * (self.theta + v))
        return feedback_field(v, z, self.coupling.apply(z), self._eis, self.drift, p.b1, p.b3)

    def jvp(self, v: np.ndarray, dv: np.ndarray) -> np.ndarray:
        """``J(v) dv`` by two Nystrom products (:func:`~twistkit.models.base.feedback_jvp`)."""
        p = self.params
        z = np.exp(1j * (self.theta + v))
        return feedback_jvp(v, z, self.coupling.apply(z), self.coupling.apply(z * dv), dv,
                            self._eis, p.b1, p.b3)

    def jacobian(self, v: np.ndarray | None = None, rows: int | None = None) -> np.ndarray:
        """Dense Jacobian at ``v`` (default the target), column by column from :meth:`jvp`;
        ``rows`` (default all): only the first ``rows`` rows."""
        v = np.zeros(self.n) if v is None else np.asarray(v, dtype=float)
        jac = np.stack([self.jvp(v, e) for e in np.eye(self.n)], axis=1)
        return jac if rows is None else jac[: int(rows)]

    def jacobian_operator(self, v: np.ndarray | None = None) -> LinearOperator:
        """The Jacobian at ``v`` as a matrix-free operator."""
        return jacobian_operator(self, v)

    def circulant_row(self) -> np.ndarray | None:
        """Not circulant in general (the graphon need not be translation invariant)."""
        return None

    def with_params(self, params: Params) -> GraphonContinuumProblem:
        """The same graphon and quadrature at other parameters."""
        return GraphonContinuumProblem(params, self.graphon, self.modes, backend=self.backend)

    def coords(self) -> dict:
        """Dataset coordinates: the Nystrom nodes ``x_i = (i + 1/2) / M``."""
        return {"x": self.x}

    def initial_deviation(self, seed: int) -> np.ndarray:
        """Uniform on ``[-pi, pi]`` per node (pass a smooth ``v0`` for convergence studies)."""
        return np.random.default_rng(seed).uniform(-np.pi, np.pi, size=self.modes)

    def kernel_spec(self) -> KernelSpec | None:
        """No compiled kernel: the dense (or low-rank) product goes through BLAS."""
        return None

    def describe(self) -> dict:
        return {
            "model": "graphon-cl",
            "modes": self.modes,
            "graphon": self.graphon.describe(),
            "operator": self.coupling.describe(),
            "Omega": self.Omega,
            "target_residual": self.target_residual,
            "target_exact": False,
        }

    # ---- solver door (twistkit.solve) -------------------------------------------------
    def feedback_split(self) -> FeedbackSplit | None:
        """``None``: one piece for the solvers (its kernel or its ``rhs``)."""
        return None
    # ---- end of the solver door
