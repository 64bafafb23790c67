"""Graphs: coupling operators, graphons and random graphs, adjacency files, the factory.

Every graph is a :class:`Coupling` with one operation, ``apply(z) = (1/n) W z``
(:mod:`~twistkit.graphs.couplings`); :func:`make_graph` builds one by name
(:mod:`~twistkit.graphs.factory`) from the deterministic operators, the random graphs of
:mod:`~twistkit.graphs.graphons` or a weight matrix / file (:mod:`~twistkit.graphs.adjacency`).
"""

from __future__ import annotations

from twistkit.graphs.adjacency import (
    adjacency_coupling,
    coupling_from_matrix,
    read_adjacency,
    validate_adjacency,
)
from twistkit.graphs.coupling_kernels import (
    CouplingKernel,
    box_multiplier,
    kernel_from_args,
    kernel_graph,
    parse_kernel,
)
from twistkit.graphs.couplings import (
    CirculantCoupling,
    CompleteCoupling,
    Coupling,
    DenseCoupling,
    LowRankCoupling,
    RingCoupling,
    SparseCoupling,
    SumCoupling,
    WindowCoupling,
    low_rank_factors,
    ring_radius,
)
from twistkit.graphs.factory import GRAPH_KINDS, GraphSpec, graph_spec, make_graph
from twistkit.graphs.graphons import (
    Graphon,
    NearestNeighbourGraphon,
    as_graphon,
    bernoulli_positions,
    check_seed,
    check_sparsity,
    graphon_network,
    parse_graphon,
    random_graph,
    sparse_random_graph,
    w_random_graph,
)

__all__ = [
    "CouplingKernel",
    "box_multiplier",
    "kernel_from_args",
    "kernel_graph",
    "parse_kernel",
    "CirculantCoupling",
    "LowRankCoupling",
    "low_rank_factors",
    "graphon_network",
    "parse_graphon",
    "Coupling",
    "RingCoupling",
    "CompleteCoupling",
    "DenseCoupling",
    "WindowCoupling",
    "SparseCoupling",
    "SumCoupling",
    "ring_radius",
    "GRAPH_KINDS",
    "GraphSpec",
    "graph_spec",
    "make_graph",
    "Graphon",
    "NearestNeighbourGraphon",
    "as_graphon",
    "bernoulli_positions",
    "check_seed",
    "check_sparsity",
    "random_graph",
    "w_random_graph",
    "sparse_random_graph",
    "read_adjacency",
    "validate_adjacency",
    "adjacency_coupling",
    "coupling_from_matrix",
]
