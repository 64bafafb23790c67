"""Graphs by name: :data:`GRAPH_KINDS`, :class:`GraphSpec`, :func:`graph_spec` and
:func:`make_graph`.

The factory over :mod:`~twistkit.graphs.couplings` (deterministic operators),
:mod:`~twistkit.graphs.graphons` (random graphs drawn from graphons) and
:mod:`~twistkit.graphs.adjacency` (weight matrices and files).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

from twistkit.errors import ParameterError
from twistkit.graphs import adjacency as _adjacency
from twistkit.graphs import graphons as _graphons
from twistkit.graphs.couplings import CompleteCoupling, Coupling, RingCoupling, ring_radius

__all__ = ["GRAPH_KINDS", "GraphSpec", "graph_spec", "make_graph"]

GRAPH_KINDS = ("ring", "complete", "w-random", "sparse-random", "adjacency")


@dataclass(frozen=True)
class GraphSpec:
    """A graph by name and options, independent of ``n`` (built by :meth:`build`).

    Sweeps over ``n`` (the convergence study, the CLI) carry a spec and build the graph for
    each size.  ``kind`` is one of :data:`GRAPH_KINDS`; see :func:`make_graph` for the rest.
    The options are validated together when the spec is made: ``sparsity`` belongs to
    ``sparse-random`` (and is required there), ``adjacency`` to ``adjacency`` (required
    there); a :class:`~twistkit.errors.ParameterError` names the option (``graph`` for the
    kind).

    Parameters
    ----------
    kind : str
        ``"ring"``, ``"complete"``, ``"w-random"``, ``"sparse-random"`` or ``"adjacency"``.
    graph_seed : int
        Seed of the random graphs.
    sparsity : float, optional
        ``gamma`` of ``alpha_n = n^-gamma`` for ``sparse-random``.
    adjacency : str, optional
        Path of an adjacency file for ``adjacency``.
    graphon : Graphon or callable, optional
        The graphon of the random graphs (default: the paper's nearest-neighbour one).
    adjacency_sha256 : str, optional
        SHA-256 of the adjacency file's contents; default: the file's, read once when the
        spec is made.  Every :meth:`build` reads the file again and refuses contents with
        another digest, so the graphs of one spec (the points of a sweep) are one graph.

    Examples
    --------
    >>> spec = GraphSpec("w-random", graph_seed=1)
    >>> g = spec.build(200, 0.4)
    >>> g.n, g.describe()["kind"]
    (200, 'w-random')
    >>> GraphSpec("ring", sparsity=0.3)  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: sparsity = 0.3 is not applicable; allowed: only with a sparse-random graph
    """

    kind: str = "ring"
    graph_seed: int = 0
    sparsity: float | None = None
    adjacency: str | None = None
    graphon: Any = None
    adjacency_sha256: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in GRAPH_KINDS:
            raise ParameterError("graph", self.kind, "one of " + ", ".join(GRAPH_KINDS),
                                 "unknown")
        object.__setattr__(self, "graph_seed", _graphons.check_seed(self.graph_seed))
        if self.kind == "adjacency" and self.adjacency is None:
            raise ParameterError("adjacency", None, "a file for an adjacency graph", "missing")
        if self.adjacency is not None and self.kind != "adjacency":
            raise ParameterError("graph", self.kind, "adjacency with an adjacency file",
                                 "inconsistent")
        if self.kind == "sparse-random":
            object.__setattr__(self, "sparsity", _graphons.check_sparsity(self.sparsity))
        elif self.sparsity is not None:
            raise ParameterError("sparsity", self.sparsity, "only with a sparse-random graph",
                                 "not applicable")
        if isinstance(self.adjacency, str | os.PathLike) and self.adjacency_sha256 is None:
            object.__setattr__(self, "adjacency_sha256",
                               _adjacency.adjacency_file_digest(self.adjacency))

    def build(self, n: int, kappa: float) -> Coupling:
        if self.kind == "adjacency" and self.adjacency is not None:
            return _adjacency.adjacency_coupling(self.adjacency, n, sha256=self.adjacency_sha256)
        return make_graph(
            self.kind,
            n,
            kappa,
            graph_seed=self.graph_seed,
            sparsity=self.sparsity,
            adjacency=self.adjacency,
            graphon=self.graphon,
        )

    def describe(self) -> dict:
        d: dict[str, Any] = {"kind": self.kind}
        if self.kind in ("w-random", "sparse-random"):
            d["graph_seed"] = self.graph_seed
        if self.kind == "sparse-random":
            d["sparsity"] = self.sparsity
        if self.adjacency is not None:
            d["adjacency"] = str(self.adjacency)
        if self.adjacency_sha256 is not None:
            d["adjacency_sha256"] = self.adjacency_sha256
        if self.graphon is not None:
            d["graphon"] = getattr(self.graphon, "name", "callable")
        return d


def graph_spec(kind: str = "ring", *, graph_seed: Any = 0, sparsity: float | None = None,
               adjacency: Any = None) -> str | GraphSpec:
    """The graph ``kind`` with its options, validated by :class:`GraphSpec`: the plain name
    for ``ring`` and ``complete`` (their graphs have no options), the spec otherwise.

    Parameters
    ----------
    kind : str
        One of :data:`GRAPH_KINDS`.
    graph_seed : int
        Seed of the random graphs (``>= 0``).
    sparsity : float, optional
        ``gamma`` of ``sparse-random`` (required there, refused elsewhere).
    adjacency : str or path, optional
        The file of ``adjacency`` (required there, refused elsewhere).

    Returns
    -------
    str or GraphSpec
        What :class:`~twistkit.models.spec.ModelSpec` takes as its ``graph``.

    Examples
    --------
    >>> graph_spec("ring")
    'ring'
    >>> graph_spec("sparse-random", sparsity=0.3).describe()
    {'kind': 'sparse-random', 'graph_seed': 0, 'sparsity': 0.3}
    >>> graph_spec("adjacency")  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: adjacency = None is missing; allowed: a file for an adjacency graph
    """
    spec = GraphSpec(kind, graph_seed=graph_seed, sparsity=sparsity, adjacency=adjacency)
    return spec.kind if spec.kind in ("ring", "complete") else spec


def make_graph(
    kind: str | GraphSpec,
    n: int,
    kappa: float,
    *,
    graph_seed: int = 0,
    sparsity: float | None = None,
    adjacency: Any = None,
    graphon: Any = None,
) -> Coupling:
    """Build a graph by name.

    ``ring`` is the ``floor(n kappa)``-nearest-neighbour graph; it becomes the complete graph
    automatically when its window covers every node (``kappa = 1/2``).  ``complete`` requires
    ``kappa = 1/2``.

    ``w-random``: edge ``j -> k`` independently with probability ``<W>_kj`` (the cell
    average of section 1.2), seeded by ``graph_seed``.  ``sparse-random``: probability
    ``alpha_n <W>_kj`` with ``alpha_n = n^(-sparsity)``, ``0 < sparsity < 1/2``, weight
    ``1/alpha_n``.  The graphon ``W`` is the paper's nearest-neighbour graphon of width
    ``kappa`` unless ``graphon`` (a :class:`twistkit.graphs.Graphon` or a callable
    ``W(x, y)``) is given.  ``adjacency``: a weight matrix (array / SciPy sparse) or a file
    (``.npz``, ``.mtx`` or an edge list), see :func:`twistkit.graphs.read_adjacency`.
    ``kind`` may also be a :class:`GraphSpec`.

    Parameters
    ----------
    kind : str or GraphSpec
        One of :data:`GRAPH_KINDS`, or a spec (then the options below are ignored).
    n : int
        Number of nodes.
    kappa : float
        Neighbourhood size (the ring's width and the default graphon's).
    graph_seed : int
        Seed of the random graphs.
    sparsity : float, optional
        ``gamma`` for ``sparse-random``.
    adjacency : str, path, array or sparse matrix, optional
        The weights for ``adjacency``.
    graphon : Graphon or callable, optional
        The graphon of the random graphs.

    Returns
    -------
    Coupling
        The operator (``RingCoupling``, ``CompleteCoupling``, ``SparseCoupling``, ...).

    Examples
    --------
    >>> make_graph("ring", 100, 0.4).describe()["kind"]
    'ring'
    >>> make_graph("ring", 100, 0.5).describe()["kind"]      # the window covers every node
    'complete'
    >>> g = make_graph("sparse-random", 500, 0.4, graph_seed=2, sparsity=0.3)
    >>> g.n, g.circulant
    (500, False)
    """
    if isinstance(kind, GraphSpec):
        return kind.build(n, kappa)
    if kind in ("w-random", "sparse-random", "adjacency"):
        if kind == "adjacency":
            if adjacency is None:
                raise ParameterError("adjacency", None, "a file or matrix for an adjacency graph",
                                     "missing")
            return _adjacency.adjacency_coupling(adjacency, n)
        return _graphons.random_graph(
            n,
            kappa,
            graph_seed=graph_seed,
            sparsity=sparsity if kind == "sparse-random" else None,
            graphon=graphon,
            require_sparsity=kind == "sparse-random",
        )
    if kind == "ring":
        p = ring_radius(n, kappa)
        if 2 * p + 1 >= n:
            return CompleteCoupling(n)
        return RingCoupling(n, kappa)
    if kind == "complete":
        if kappa != 0.5:
            raise ParameterError(
                "kappa", kappa, "kappa = 1/2 on the complete graph (the ring otherwise)"
            )
        return CompleteCoupling(n)
    raise ParameterError("graph", kind, "one of " + ", ".join(GRAPH_KINDS), "unknown")
