"""Which model to build: :class:`ModelSpec` and :func:`make_problem`.

The only place that maps a model name to a model class; everything above the models layer
holds a :class:`ModelSpec` (or a problem built from one) and never switches on the name.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.graphs import GRAPH_KINDS, Coupling, GraphSpec, RingCoupling, make_graph
from twistkit.graphs.coupling_kernels import kernel_graph, parse_kernel
from twistkit.guards import require_memory
from twistkit.models.base import Problem
from twistkit.models.continuum import ContinuumProblem
from twistkit.models.initial import InitialCondition, parse_initial
from twistkit.models.network import KuramotoProblem
from twistkit.models.perturbations import Perturbations, PerturbedProblem
from twistkit.params import Params
from twistkit.registry import check_backend

__all__ = ["MODELS", "ModelSpec", "make_problem"]

#: Model names: the network eq. (1) on a graph, and its continuum limit eq. (6).
MODELS = ("km", "cl")


def _graph_name(graph: Any) -> Any:
    """The kind of ``graph`` as the messages show it (a built coupling as itself)."""
    return graph.kind if isinstance(graph, GraphSpec) else graph


def _check_graph(graph: Any) -> str | GraphSpec | Coupling:
    if isinstance(graph, Coupling | GraphSpec):
        return graph
    if isinstance(graph, str):
        if graph not in GRAPH_KINDS:
            raise ParameterError("graph", graph, "one of " + ", ".join(GRAPH_KINDS), "unknown")
        if graph in ("ring", "complete"):
            return graph
        return GraphSpec(graph)
    raise ParameterError("graph", type(graph).__name__,
                         "a graph kind, a twistkit.graphs.GraphSpec or a Coupling")


@dataclass(frozen=True)
class ModelSpec:
    """The model a run integrates, validated once.

    Parameters
    ----------
    model : {"km", "cl"}
        The network on a graph (eq. (1) of the paper) or the continuum limit (eq. (6) of the paper).
    graph : str, GraphSpec or Coupling
        KM graph: a kind of :data:`twistkit.graphs.GRAPH_KINDS` (``"ring"``, the default,
        is the ``floor(n kappa)``-nearest-neighbour ring), a
        :class:`~twistkit.graphs.GraphSpec`, or a built :class:`~twistkit.graphs.Coupling`.
        The CL takes the paper's graphon of any kind but ``"adjacency"``; on the complete
        graph ``kappa = 1/2`` (:meth:`check`, :meth:`build`).
    modes : int
        CL collocation points, ``>= 8`` (and ``> 2 q``, checked by :meth:`check`).
    backend : str, optional
        Kernel backend (``"numba"``, ``"numpy"``; default numba when it imports).
    kernel : CouplingKernel or str, optional
        A translation-invariant coupling kernel W(x) (:mod:`twistkit.graphs.coupling_kernels`:
        ``box:K``, ``exp:L``, ``cos:A``, ``power:A`` or an expression in ``x``) instead of the
        paper's box of half-width ``kappa``: the KM runs on its weighted ring, the CL with
        its Fourier multipliers (``graph`` must be ``"ring"``).
    perturbations : Perturbations, optional
        Heterogeneous frequencies, noise, delay, partial control
        (:mod:`twistkit.models.perturbations`); ``None`` or the defaults: the paper's model.
        Heterogeneity and partial control are KM-only; :meth:`build` then returns a
        :class:`~twistkit.models.perturbations.PerturbedProblem`.  Noise and delay do not
        change the problem; the experiments choose the integrator from them.
    init : InitialCondition or str, optional
        Where every run of the model starts (:mod:`twistkit.models.initial`: ``paper``,
        ``uniform``, ``gaussian:EPS``, ``twisted:Q``, ``file:PATH``, ``profile:EXPR``;
        parsed by :func:`~twistkit.models.initial.parse_initial`).  ``None`` or ``paper``:
        the paper's random initial condition of the run's seed (held as ``None``).

    Examples
    --------
    >>> import twistkit as tk
    >>> spec = ModelSpec("cl", modes=64)
    >>> prob = spec.build(tk.Params(q=2, kappa=0.4, b1=0.6, b3=0.5))
    >>> prob.n, prob.describe()["model"]
    (64, 'cl')
    """

    model: str = "km"
    graph: Any = "ring"
    modes: int = 256
    backend: str | None = None
    kernel: Any = None
    perturbations: Perturbations | None = None
    init: InitialCondition | None = None

    def __post_init__(self) -> None:
        init = parse_initial(self.init)
        object.__setattr__(self, "init", None if init.kind == "paper" else init)
        if self.model not in MODELS:
            raise ParameterError("model", self.model, " or ".join(MODELS), "unknown")
        if self.model == "cl" and _graph_name(self.graph) == "adjacency":
            raise ParameterError("graph", "adjacency", "the paper's graphon (ring, complete, "
                                 "w-random, sparse-random) with model cl", "not applicable")
        object.__setattr__(self, "graph", _check_graph(self.graph))
        m = self.modes
        if isinstance(m, bool) or not isinstance(m, int | np.integer) or m < 8:
            raise ParameterError("modes", m, "an integer modes >= 8")
        object.__setattr__(self, "modes", int(m))
        object.__setattr__(self, "backend", check_backend(self.backend))
        if self.kernel is not None:
            object.__setattr__(self, "kernel", parse_kernel(self.kernel))
            if self.graph != "ring":
                raise ParameterError("graph", _graph_name(self.graph), "ring (the kernel's "
                                     "weighted ring) with a kernel", "inconsistent")
        pert = self.perturbations
        if pert is not None:
            if not isinstance(pert, Perturbations):
                raise ParameterError("perturbations", type(pert).__name__,
                                     "a twistkit.models.perturbations.Perturbations")
            if pert.trivial:
                object.__setattr__(self, "perturbations", None)
            elif pert.noise > 0 and pert.delay > 0:
                raise ParameterError("delay", pert.delay, "delay = 0 with noise (the SDE and "
                                     "DDE integrators are not combined)", "not supported")
            elif self.model == "cl" and pert.changes_model:
                raise ParameterError("model", self.model, "km for heterogeneous frequencies "
                                     "and partial control", "not supported")

    @property
    def is_network(self) -> bool:
        return self.model == "km"

    @property
    def initial(self) -> InitialCondition:
        """The initial condition (``paper`` when none was given)."""
        return parse_initial(self.init)

    def check(self, params: Params) -> None:
        """Validate the combination with ``params`` without building the problem.

        KM: the graph must be buildable for ``(n, kappa)`` (built and discarded); CL:
        ``modes > 2 q``.  Both: the problem must fit in memory (:meth:`memory_bytes`), the
        complete graph has ``kappa = 1/2`` and the initial condition fits the size.
        """
        self._check_complete(params)
        size_name = "n" if self.model == "km" else "modes"
        require_memory(size_name, self.size(params), self.memory_bytes(params),
                       "the problem")
        if self.model == "km" and self.kernel is not None:
            if params.target == "continuum" and not self.kernel.is_box:
                raise ParameterError("target", params.target, "network with a kernel other "
                                     "than the box", "not supported")
        elif self.model == "km":
            if not isinstance(self.graph, Coupling):
                check_neighbours(make_graph(self.graph, params.n, params.kappa))
            elif self.graph.n != params.n:
                raise ParameterError("n", params.n, f"n = {self.graph.n} (the graph's size)")
            else:
                check_neighbours(self.graph)
        elif self.modes <= 2 * params.q:
            raise ParameterError("modes", self.modes, f"modes > 2 q (q = {params.q})")
        if self.perturbations is not None and self.model == "km":
            self.perturbations.offsets(params.n)  # length of given offsets
            self.perturbations.mask(params.n)  # the control set at n
        if self.init is not None:  # twisted:Q and file:PATH fit the size of the run
            self.init.check_size(self.size(params))

    def _check_complete(self, params: Params) -> None:
        """The complete graph (also the continuum limit's, W = 1) has ``kappa = 1/2``."""
        if _graph_name(self.graph) == "complete" and params.kappa != 0.5:
            raise ParameterError("kappa", params.kappa, "kappa = 1/2 on the complete graph")

    def memory_bytes(self, params: Params, outputs: int = 0) -> float:
        """Estimated bytes of the problem and one integration with ``outputs`` stored states.

        The integrator holds about 24 rows of the state's size (the compiled DOP853's 16
        stages, the state, the candidate and the cos/sin work rows); random graphs hold their
        edges (12 bytes each: value and column index), at most ``n^2`` for ``w-random``
        and ``n^(2 - gamma)`` for ``sparse-random``; the continuum's box kernel works by FFT.
        """
        size = float(self.size(params))
        total = 8.0 * size * (24 + outputs)
        kind = getattr(self.graph, "kind", self.graph) if self.model == "km" else None
        if kind == "w-random":
            total += 12.0 * size * size
        elif kind == "sparse-random":
            gamma = getattr(self.graph, "sparsity", None) or 0.0
            total += 12.0 * size ** (2.0 - gamma)
        return total

    def size(self, params: Params) -> int:
        """Number of unknowns of the problem for ``params``."""
        return params.n if self.model == "km" else self.modes

    def space(self) -> str:
        """Name of the spatial dimension of the states (``node`` or ``x``)."""
        return "node" if self.model == "km" else "x"

    def build(self, params: Params) -> Problem:
        """The problem at ``params`` (:class:`KuramotoProblem` or :class:`ContinuumProblem`;
        a :class:`PerturbedProblem` around it with frequency offsets or a partial control
        set)."""
        self._check_complete(params)
        size_name = "n" if self.model == "km" else "modes"
        require_memory(size_name, self.size(params), self.memory_bytes(params),
                       "the problem")
        base = self._build(params)
        pert = self.perturbations
        if pert is None or not pert.changes_model:
            return base
        offsets = pert.offsets(base.n)
        mask = pert.mask(base.n)
        if offsets is None and bool(mask.all()):
            return base
        return PerturbedProblem(base, offsets, mask)

    def _build(self, params: Params) -> Problem:
        if self.model == "km":
            if self.kernel is None:
                graph = self.graph
                if not isinstance(graph, Coupling):
                    graph = make_graph(graph, params.n, params.kappa)
                check_neighbours(graph)
                return KuramotoProblem(params, graph, self.backend)
            self.check(params)
            return KuramotoProblem(params, kernel_graph(self.kernel, params.n), self.backend,
                                   kernel=self.kernel)
        return ContinuumProblem(params, self.modes, self.backend, kernel=self.kernel)

    def describe(self) -> dict[str, Any]:
        """JSON form (sweep configurations, provenance)."""
        g = self.graph
        graph: Any
        if isinstance(g, str):
            graph = g
        elif isinstance(g, GraphSpec):
            graph = g.describe()
        else:
            graph = g.describe()
        out = {"model": self.model, "graph": graph,
               "modes": self.modes if self.model == "cl" else None, "backend": self.backend}
        if self.kernel is not None:
            out["kernel"] = self.kernel.text
        if self.perturbations is not None:  # absent by default: stored hashes keep their value
            out["perturbations"] = self.perturbations.describe()
        return out


def check_neighbours(graph: Coupling) -> None:
    """Refuse a ring without neighbours (``floor(n kappa) < 1``: uncoupled oscillators), the
    one line every command prints for it (:meth:`ModelSpec.check` and
    :meth:`ModelSpec.build`; a :class:`KuramotoProblem` built directly may be uncoupled).

    Examples
    --------
    >>> check_neighbours(make_graph("ring", 50, 0.01))
    Traceback (most recent call last):
    ...
    twistkit.errors.ParameterError: kappa = 0.01 is out of range; allowed: kappa >= 1/n (at \
least one neighbour per side; n = 50)
    """
    if isinstance(graph, RingCoupling) and graph.p < 1:
        raise ParameterError("kappa", graph.kappa,
                             f"kappa >= 1/n (at least one neighbour per side; n = {graph.n})")


def make_problem(params: Params, spec: ModelSpec | None = None) -> Problem:
    """Build the problem of ``spec`` (default: the KM on the ring) at ``params``.

    Parameters
    ----------
    params : Params
        Model parameters.
    spec : ModelSpec, optional
        The model (default ``ModelSpec()``, the KM on the ring).

    Returns
    -------
    Problem
        ``spec.build(params)``.

    Examples
    --------
    >>> import twistkit as tk
    >>> make_problem(tk.Params(n=50, q=1, kappa=0.2)).n
    50
    """
    return (spec or ModelSpec()).build(params)
