"""The feedback-controlled Kuramoto model, eq. (1), and its q-twisted target.

The target orbit is eq. (3), ``hat u_k(t) = 2 pi q k / n + Omega_D^n t`` for nodes
``k = 1..n``, with ``Omega_D^n = omega + (1/n) sum_j w_kj sin(2 pi q (j - k)/n + sigma)``
computed from the actual graph (the unnumbered definition after eq. (3); on the complete
graph with even ``n`` the printed sum over ``|j| <= n kappa`` would count the node at
distance ``n/2`` twice, see the errata page).

The integrated state is the deviation ``v_k = u_k - hat u_k(t)`` (the variables of
eq. (4)).  Its equation is eq. (1) written in the frame of the target:

    dv_k/dt = omega - Omega_D^n + (1/n) sum_j w_kj sin(u_j - u_k + sigma) - b1 v_k - b3 v_k^3,

with ``u_j - u_k = 2 pi q (j - k)/n + v_j - v_k``.  This is the same vector field, but the
integrator's absolute tolerance now bounds the error of the deviation itself, which is what
resolving deviations of ``1e-10`` on phases of size ``2 pi q`` needs.
"""

from __future__ import annotations

from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from twistkit.errors import ParameterError
from twistkit.graphs import Coupling, GraphSpec, make_graph
from twistkit.graphs.coupling_kernels import CouplingKernel
from twistkit.models.base import (
    CouplingLayout,
    FeedbackSplit,
    KernelSpec,
    Symmetry,
    TargetFrame,
    build_kernel_spec,
    feedback_field,
    feedback_jvp,
    jacobian_operator,
    twisted_factor,
)
from twistkit.params import Params
from twistkit.registry import check_backend

if TYPE_CHECKING:  # SciPy's sparse linear algebra loads only when an operator is built
    from scipy.sparse.linalg import LinearOperator

__all__ = ["KuramotoProblem", "paper_initial_deviation"]


def paper_initial_deviation(n: int, seed: int) -> np.ndarray:
    """The paper's initial condition (section 5) as a deviation from the target.

    ``u_k(0)`` is uniform on ``[-pi + 2 pi q k/n, pi + 2 pi q k/n]`` independently for each
    node, i.e. ``v_k(0)`` is uniform on ``[-pi, pi]``.  Drawn with
    ``numpy.random.default_rng(seed)``, so the same seed gives the same array.
    """
    rng = np.random.default_rng(seed)
    return rng.uniform(-np.pi, np.pi, size=n)


class KuramotoProblem(TargetFrame):
    r"""The Kuramoto model with feedback on a graph, with its target orbit and Jacobian.

    $n$ oscillators with phases $u_k$, coupled through the weights $w_{kj}$ of the graph
    and driven towards the target orbit $\hat u_k(t) = 2\pi q k/n + \Omega t$:

    $$\dot u_k = \omega + \frac1n \sum_{j} w_{kj} \sin(u_j - u_k + \sigma)
      + b_1 (\hat u_k - u_k) + b_3 (\hat u_k - u_k)^3 ,$$

    integrated as the deviation $v_k = u_k - \hat u_k$ from the target (eq. (4) of the
    paper).

    Parameters
    ----------
    params : Params
        Model parameters (``n`` is taken from here).
    graph : Coupling, str or GraphSpec, optional
        The coupling operator, or a graph kind / :class:`~twistkit.graphs.GraphSpec` for
        :func:`twistkit.graphs.make_graph`.
        Default: the nearest-neighbour ring (complete at ``kappa = 1/2``).
    backend : str or None
        Kernel backend the solvers evaluate :meth:`rhs` with (``"numba"``, ``"numpy"``;
        default numba when it imports): :func:`twistkit.solve.kernels.make_rhs`.
        :meth:`rhs` itself is the NumPy reference.
    kernel : CouplingKernel, optional
        A translation-invariant coupling kernel: the KM runs on its weighted ring.

    Examples
    --------
    >>> import numpy as np
    >>> import twistkit as tk
    >>> prob = KuramotoProblem(tk.Params(n=100, q=2, kappa=0.4, b1=0.6, b3=0.5))
    >>> prob.n, prob.describe()["model"]
    (100, 'km')
    >>> bool(np.abs(prob.rhs(0.0, np.zeros(100))).max() < 1e-12)   # the target is a solution
    True
    """

    node_offset = 1
    space = "node"
    #: Parameters that vary continuously in this model (continuation, sweeps of one branch);
    #: ``kappa`` enters the network only through ``floor(n kappa)``.
    continuous_parameters: tuple[str, ...] = ("b1", "b3", "sigma", "omega")

    def __init__(
        self,
        params: Params,
        graph: Coupling | str | GraphSpec = "ring",
        backend: str | None = None,
        kernel: CouplingKernel | None = None,
    ):
        self.backend = check_backend(backend)
        #: The coupling kernel the graph was built from (:func:`kernel_graph`), if any.
        self.kernel = kernel
        self.params = params
        if not isinstance(graph, Coupling):
            graph = make_graph(graph, params.n, params.kappa)
        if graph.n != params.n:
            raise ValueError(f"graph has {graph.n} nodes but params.n = {params.n}")
        self.graph = graph
        self.n = params.n
        # theta (the property below), the node indices k and positions x are built when
        # asked for, not kept beside a large run's state (24 bytes per node): the compiled
        # kernels generate theta themselves
        self._theta: np.ndarray | None = None
        sums = graph.twisted_sums(params.q, params.sigma)
        #: Omega_D^n of eq. (3), from the actual graph (node average if not circulant).
        self.Omega_network = float(params.omega + np.mean(sums))
        #: Rotation speed of the target orbit: Omega_D^n, or the CL's Omega (params.target).
        self.Omega_D = self.Omega_network if params.target == "network" else params.Omega
        #: Residual of the target orbit in eq. (1): max_k |d hat u_k/dt - f_k(hat u)|;
        #: zero (to rounding) on circulant graphs with the network target.
        if sums.ndim == 1 and sums.strides == (0,):  # one value at every node (circulant)
            sums = sums[:1]
        self.target_residual = float(np.max(np.abs(params.omega + sums - self.Omega_D)))
        #: ``omega - Omega_D``: the constant term of the vector field in the target frame.
        self.drift = params.omega - self.Omega_D
        self._eis = np.exp(1j * params.sigma)
        self._dense: np.ndarray | None = None
        self.symmetry = Symmetry(
            "ring-shift" if graph.circulant else "none",
            reflection=bool(params.sigma == 0 and graph.circulant),
            period=self.n,
            offset=self.node_offset,
        )

    @cached_property
    def k(self) -> np.ndarray:
        """Node indices ``1, ..., n`` (built on first use)."""
        return np.arange(1, self.n + 1)

    @cached_property
    def x(self) -> np.ndarray:
        """Node positions ``x_k = k / n`` on the circle [0, 1) (built on first use)."""
        return self.k / self.n

    # ------------------------------------------------------------------ vector field
    def rhs(self, t: float, v: np.ndarray) -> np.ndarray:
        """``dv/dt`` of the deviation from the target (NumPy; works on ``(..., n)`` arrays)."""
        p = self.params
        z = np.exp(1j * (self.theta + v))
        return feedback_field(v, z, self.graph.apply(z), self._eis, self.drift, p.b1, p.b3)

    def jvp(self, v: np.ndarray, dv: np.ndarray) -> np.ndarray:
        """``J(v) dv`` by two coupling products (:func:`~twistkit.models.base.feedback_jvp`)."""
        p = self.params
        z = np.exp(1j * (self.theta + v))
        return feedback_jvp(v, z, self.graph.apply(z), self.graph.apply(z * dv), dv,
                            self._eis, p.b1, p.b3)

    def jacobian_operator(self, v: np.ndarray | None = None) -> LinearOperator:
        """The Jacobian at ``v`` as a matrix-free :class:`~scipy.sparse.linalg.LinearOperator`
        (O(n) per product on the ring)."""
        return jacobian_operator(self, v)

    def coupling_sums(self, u: np.ndarray) -> np.ndarray:
        """``(1/n) sum_j w_kj sin(u_j - u_k + sigma)`` for phases ``u``."""
        z = np.exp(1j * np.asarray(u))
        return np.imag(np.conj(z) * self.graph.apply(z) * self._eis)

    def phase_rhs(self, t: float, u: np.ndarray) -> np.ndarray:
        """Eq. (1) literally, in the phases ``u`` (used to cross-check :meth:`rhs`)."""
        p = self.params
        e = self.target(t) - u
        return p.omega + self.coupling_sums(u) + p.b1 * e + p.b3 * e**3

    # ------------------------------------------------------------------ target orbit
    # target(t) = 2 pi q k/n + Omega_D^n t, to_phase, from_phase: see TargetFrame.

    def initial_deviation(self, seed: int) -> np.ndarray:
        """The paper's random initial condition, see :func:`paper_initial_deviation`."""
        return paper_initial_deviation(self.n, seed)

    # ------------------------------------------------------------------ linearisation
    def jacobian(self, v: np.ndarray | None = None, rows: int | None = None) -> np.ndarray:
        """Dense Jacobian ``d(dv/dt)/dv`` at ``v`` (default: the twisted state ``v = 0``).

        ``J_kj = (1/n) w_kj cos(u_j - u_k + sigma)`` for ``j != k`` and
        ``J_kk = -(1/n) sum_{j != k} w_kj cos(u_j - u_k + sigma) - b1 - 3 b3 v_k^2``.
        O(n^2) memory: meant for tests and moderate ``n``; the exact circulant spectrum is in
        :mod:`twistkit.theory.spectrum`.  ``rows`` (default all): only the first ``rows`` rows,
        shape ``(rows, n)`` (the continuation's symmetry-reduced solves need no more).
        """
        p = self.params
        v = np.zeros(self.n) if v is None else np.asarray(v, dtype=float)
        k = self.n if rows is None else int(rows)
        u = self.theta + v
        if self._dense is None:
            self._dense = self.graph.dense()
        w = self._dense[:k]
        # cos(u_j - u_k + sigma) = Re(e^{-i(u_k - sigma/2)} e^{i(u_j + sigma/2)}): a rank-2
        # product (one pass over the k x n result) instead of n^2 cosines
        half = np.exp(0.5j * p.sigma)
        zj = np.exp(1j * u) * half  # e^{i(u_j + sigma/2)}
        zk = np.conj(zj[:k]) * half * half  # e^{-i(u_k - sigma/2)}
        left = np.empty((k, 2))
        left[:, 0] = zk.real
        left[:, 1] = zk.imag
        left *= 1.0 / self.n
        right = np.empty((2, self.n))
        right[0] = zj.real
        right[1] = -zj.imag
        jac = left @ right
        jac *= w
        diag = (np.arange(k), np.arange(k))
        jac[diag] = 0.0
        jac[diag] = -jac.sum(axis=1) - p.b1 - 3 * p.b3 * v[:k] ** 2
        return jac

    @property
    def theta(self) -> np.ndarray:  # type: ignore[override]
        """The q-twisted target's offsets ``theta_k = 2 pi q k / n``, ``k = 1..n``, built on
        first use (in place: ``(k * 2 pi q) / n`` with ``2 pi q`` from
        :func:`~twistkit.models.base.twisted_factor`, the two roundings the compiled kernels
        repeat when they generate it; see :class:`~twistkit.models.base.KernelSpec`)."""
        if self._theta is None:
            theta = np.arange(1, self.n + 1, dtype=float)
            theta *= twisted_factor(self.params.q)
            theta /= self.n
            self._theta = theta
        return self._theta

    def kernel_spec(self) -> KernelSpec | None:
        """The graph's compiled form (ring window, total sum, circulant row or dense matrix)
        with ``scale = 1/n``; ``None`` for graphs without one (sparse, window, sums)."""
        form = self.graph.compiled_form()
        if form is None:
            return None
        kind, p, w = form
        # the one-value form: the kernels generate theta (8 bytes per node less to keep and
        # to read at every evaluation)
        return build_kernel_spec(CouplingLayout(kind, self.n, p=p, w=w), 1.0 / self.n,
                                 self.drift, self.params,
                                 np.array([twisted_factor(self.params.q)]))

    def coords(self) -> dict:
        """Dataset coordinates of the unknowns: ``node = 1..n`` and ``x = node / n``."""
        return {"node": self.k, "x": ("node", self.x)}

    def circulant_row(self) -> np.ndarray | None:
        """Offset weights ``w(d)`` (``S_k = (1/n) sum_d w(d) z_{k+d}``) of a circulant graph,
        for the exact spectrum of the twisted state
        (:func:`twistkit.theory.spectrum.circulant_eigenvalues`); ``None`` otherwise."""
        return self.graph.offset_weights() if self.graph.circulant else None

    def with_params(self, params: Params) -> KuramotoProblem:
        """The same network (graph, backend, kernel) at other parameters (same ``n`` and
        ``kappa``: the graph is kept)."""
        if params.n != self.n or params.kappa != self.params.kappa:
            raise ParameterError("kappa" if params.n == self.n else "n",
                                 params.kappa if params.n == self.n else params.n,
                                 "the graph's own n and kappa", "changes the graph")
        out = KuramotoProblem(params, self.graph, self.backend, self.kernel)
        out._dense = self._dense
        return out

    def describe(self) -> dict:
        return {
            "model": "km",
            "backend": self.backend,
            "graph": self.graph.describe(),
            "Omega_D": self.Omega_D,
            "Omega_network": self.Omega_network,
            "target": self.params.target,
            "target_residual": self.target_residual,
            "target_exact": bool(self.graph.circulant and self.params.target == "network"),
            "symmetry": self.symmetry.kind,
            **({"kernel": self.kernel.describe()} if self.kernel is not None else {}),
        }

    # ---- solver door (twistkit.solve) -------------------------------------------------
    def feedback_split(self) -> FeedbackSplit | None:
        """``None``: one piece for the solvers (its kernel or its ``rhs``)."""
        return None
    # ---- end of the solver door
