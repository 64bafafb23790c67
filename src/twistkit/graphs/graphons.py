"""Graphons and the random dense and sparse graphs drawn from them.

Section 1.2 of the paper builds the weights of the network from a graphon ``W(x, y)`` on
``I^2 = [0, 1]^2`` by the cell averages

    <W>_kj = n^2 int_{I_k x I_j} W(x, y) dx dy,    I_k = [(k-1)/n, k/n),

with ``x`` the position of the receiving node ``k`` and ``y`` that of the sender ``j``
(``w_kj`` is the weight of the edge ``j -> k``).  Random graphs are drawn from the cell
averages (refs IY23, Y24c of the paper):

* ``w-random`` (random dense): edge ``j -> k`` independently with probability ``<W>_kj``,
  weight 1;
* ``sparse-random``: edge ``j -> k`` independently with probability ``alpha_n <W>_kj``,
  ``alpha_n = n^(-gamma)``, ``0 < gamma < 1/2``, weight ``1/alpha_n`` (so the expected
  weight is ``<W>_kj`` again).

Edges are independent for every ordered pair, so the graphs are directed.

Cell averages
-------------
:class:`NearestNeighbourGraphon` (the paper's ``W``: 1 iff the cyclic distance of ``x`` and
``y`` is at most ``kappa``) has exact cell averages: ``y - x = (d + tau)/n`` on the cell of
offset ``d = j - k``, where ``tau`` has the triangular density ``1 - |tau|`` on ``(-1, 1)``,
so ``<W>_kj`` is a difference of the triangular CDF (:meth:`~NearestNeighbourGraphon.
offset_averages`).  It is 1 except on the (at most two per side) boundary offsets.

A general :class:`Graphon` wraps a vectorised callable ``W(x, y)`` and integrates it by
tensor Gauss-Legendre quadrature with ``order`` points per direction on every cell.  Cells
are first split at the declared ``breakpoints`` (in ``x`` and in ``y``), so:

* a ``W`` that is smooth on each rectangle between breakpoints is integrated with error
  ``O(h^(2 order))``, ``h = 1/n`` (exact for polynomials of degree ``2 order - 1`` in each
  variable);
* a piecewise-constant ``W`` on the rectangles between its breakpoints
  (``piecewise_constant=True`` uses one point per sub-rectangle) is integrated exactly, to
  rounding;
* a jump that is *not* on a declared breakpoint (a diagonal edge such as the
  nearest-neighbour graphon's) is integrated with an ``O(1/order)`` error on the cells it
  crosses only; the tests measure this against the exact averages.

Generation cost
---------------
For the nearest-neighbour graphon the probabilities depend on the offset only and are
constant on the band; edges are drawn offset by offset and, for ``sparse-random``, by
geometric skipping inside the band, so time and memory are O(nnz + n).  For ``w-random`` the
probability-1 band is not drawn at all: it is a deterministic :class:`~twistkit.graphs.
WindowCoupling` (O(n) products) plus O(n) random boundary edges in a
:class:`~twistkit.graphs.SparseCoupling`; that is why ``w-random`` of the paper's ``W`` is
nearly the ring.  A general graphon needs its ``n^2`` cell averages: they are computed and
sampled in row blocks, O(n^2) time but O(nnz + n * block) memory.

Adjacency files are read in :mod:`twistkit.graphs.adjacency`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.expressions import parse_expr
from twistkit.graphs.couplings import (
    Coupling,
    DenseCoupling,
    SparseCoupling,
    SumCoupling,
    WindowCoupling,
)

__all__ = [
    "Graphon",
    "NearestNeighbourGraphon",
    "as_graphon",
    "random_graph",
    "w_random_graph",
    "sparse_random_graph",
    "bernoulli_positions",
    "check_seed",
    "check_sparsity",
    "parse_graphon",
    "graphon_network",
    "GRAPHON_NETWORKS",
]

_SNAP = 1e-14


def _triangular_cdf(a: np.ndarray) -> np.ndarray:
    """CDF of ``tau = t - s`` for independent uniform ``s, t`` on ``[0, 1)``."""
    a = np.clip(np.asarray(a, dtype=float), -1.0, 1.0)
    return np.where(a <= 0, 0.5 * (1 + a) ** 2, 1 - 0.5 * (1 - a) ** 2)


class Graphon:
    """A graphon ``W(x, y) >= 0`` on ``[0, 1]^2`` given by a vectorised callable.

    Parameters
    ----------
    func : callable
        ``func(x, y)`` on broadcastable arrays; ``x`` is the receiving node's position.
    name : str
        Label stored in the graph's description.
    breakpoints : sequence of float, optional
        Coordinates in ``(0, 1)`` where ``W`` may jump (in ``x`` or in ``y``); cells are
        split there before the quadrature.
    piecewise_constant : bool
        Declare ``W`` constant on every rectangle between breakpoints: one quadrature point
        per sub-rectangle, exact.
    order : int
        Gauss-Legendre points per direction on every (sub-)cell (default 4).

    Examples
    --------
    >>> import numpy as np
    >>> from twistkit.graphs import make_graph
    >>> W = Graphon(lambda x, y: 0.5 + 0.4 * np.cos(2 * np.pi * (x - y)), name="cosine")
    >>> g = make_graph("w-random", 300, 0.4, graph_seed=1, graphon=W)
    >>> g.n, g.describe()["kind"]
    (300, 'w-random')
    """

    def __init__(
        self,
        func: Callable[[np.ndarray, np.ndarray], Any],
        *,
        name: str = "graphon",
        breakpoints: Any = None,
        piecewise_constant: bool = False,
        order: int = 4,
    ):
        if not callable(func):
            raise ParameterError("graphon", func, "a callable W(x, y)", "not callable")
        if isinstance(order, bool) or not isinstance(order, int | np.integer) or order < 1:
            raise ParameterError("order", order, "an integer order >= 1")
        bps = np.unique(np.asarray([] if breakpoints is None else breakpoints, dtype=float))
        if bps.size and (not np.all(np.isfinite(bps)) or bps.min() < 0 or bps.max() > 1):
            raise ParameterError("breakpoints", list(bps), "numbers in [0, 1]")
        self.func = func
        self.name = name
        self.breakpoints = bps[(bps > 0) & (bps < 1)]
        self.piecewise_constant = bool(piecewise_constant)
        self.order = int(order)

    def __call__(self, x: Any, y: Any) -> np.ndarray:
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        try:
            val = np.asarray(self.func(x, y), dtype=float)
        except (TypeError, ValueError):
            val = np.vectorize(lambda a, b: float(self.func(a, b)))(x, y)
        return np.broadcast_to(val, x.shape)

    def describe(self) -> dict:
        return {
            "name": self.name,
            "breakpoints": [float(b) for b in self.breakpoints],
            "piecewise_constant": self.piecewise_constant,
            "order": self.order,
        }

    # ------------------------------------------------------------------ quadrature
    def cell_rule(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Nodes and weights ``(n, Q)`` of the 1D rule on each cell (weights sum to 1)."""
        edges = np.arange(n + 1) / n
        bps = self.breakpoints
        on_edge = np.isclose(bps * n, np.round(bps * n), rtol=0, atol=1e-12)
        inner = bps[~on_edge]
        bounds = np.union1d(edges, inner)
        lo, hi = bounds[:-1], bounds[1:]
        cell = np.minimum(np.floor((lo + hi) / 2 * n).astype(int), n - 1)
        g = 1 if self.piecewise_constant else self.order
        gx, gw = np.polynomial.legendre.leggauss(g)
        nodes = lo[:, None] + (hi - lo)[:, None] * (gx[None, :] + 1) / 2
        weights = (hi - lo)[:, None] * gw[None, :] / 2 * n
        counts = np.bincount(cell, minlength=n)
        maxp = int(counts.max())
        start = np.concatenate([[0], np.cumsum(counts)[:-1]])
        slot = np.arange(len(cell)) - start[cell]
        x = np.repeat(((np.arange(n) + 0.5) / n)[:, None], maxp * g, axis=1)
        w = np.zeros((n, maxp * g))
        cols = slot[:, None] * g + np.arange(g)[None, :]
        x[cell[:, None], cols] = nodes
        w[cell[:, None], cols] = weights
        return x, w

    def cell_averages(self, n: int, rows: Any = None) -> np.ndarray:
        """``<W>_kj`` for the rows ``rows`` (0-based indices, default all) and every ``j``."""
        x, w = self.cell_rule(n)
        rows = np.arange(n) if rows is None else np.asarray(rows)
        out = np.empty((len(rows), n))
        q = x.shape[1]
        block = max(1, int(4_000_000 // max(1, q * q * n)))
        for r0 in range(0, len(rows), block):
            r = rows[r0 : r0 + block]
            vals = self(x[r][:, :, None, None], x[None, None, :, :])
            tmp = np.einsum("ra,rajb->rjb", w[r], vals)
            out[r0 : r0 + block] = np.einsum("rjb,jb->rj", tmp, w)
        if not np.all(np.isfinite(out)):
            raise ParameterError("graphon", self.name, "finite values", "not finite")
        if out.min(initial=0.0) < 0:
            raise ParameterError("graphon", self.name, "values W(x, y) >= 0", "negative")
        return out


class NearestNeighbourGraphon(Graphon):
    """The paper's ``W``: 1 iff ``|x - y| <= kappa`` or ``|x - y| >= 1 - kappa`` (section 1.3).

    Its cell averages are exact (:meth:`offset_averages`); the generic quadrature of
    :class:`Graphon` is kept for cross-checks (``Graphon.cell_averages(self, ...)``).

    Parameters
    ----------
    kappa : float
        Width, ``0 < kappa <= 1/2``.
    order : int
        Gauss-Legendre points of the generic quadrature.

    Examples
    --------
    >>> W = NearestNeighbourGraphon(0.25)
    >>> W.offset_averages(8).tolist()       # offsets d = 0..7 of an 8-node graph
    [1.0, 1.0, 0.5, 0.0, 0.0, 0.0, 0.5, 1.0]
    """

    def __init__(self, kappa: float, order: int = 4):
        if not (0 < kappa <= 0.5):
            raise ParameterError("kappa", kappa, "0 < kappa <= 1/2")
        self.kappa = float(kappa)

        def w(x: np.ndarray, y: np.ndarray) -> np.ndarray:
            d = np.abs(x - y)
            return ((d <= self.kappa) | (d >= 1 - self.kappa)).astype(float)

        super().__init__(w, name=f"nearest-neighbour(kappa={self.kappa:g})", order=order)

    def offset_averages(self, n: int) -> np.ndarray:
        """``<W>_{k, k+d}`` for offsets ``d = 0..n-1`` (it depends on ``d`` only).

        With ``c = n kappa`` and ``tau`` triangular on ``(-1, 1)`` (CDF ``F``):
        ``P(|d + tau| <= c) + P(|d + tau| >= n - c)
        = F(c - d) - F(-c - d) + 1 - F(n - c - d) + F(c - n - d)``.
        Values within ``1e-14`` of 0 or 1 are snapped (``n kappa`` is rounded in floating
        point).
        """
        c = n * self.kappa
        d = np.arange(n, dtype=float)
        f = _triangular_cdf
        p = f(c - d) - f(-c - d) + 1 - f(n - c - d) + f(c - n - d)
        if self.kappa == 0.5:
            p = np.ones(n)
        p[p < _SNAP] = 0.0
        p[p > 1 - _SNAP] = 1.0
        return p

    def cell_averages(self, n: int, rows: Any = None) -> np.ndarray:
        rows = np.arange(n) if rows is None else np.asarray(rows)
        p = self.offset_averages(n)
        d = (np.arange(n)[None, :] - rows[:, None]) % n
        return p[d]

    def describe(self) -> dict:
        return {"name": self.name, "kappa": self.kappa, "exact": True}


def as_graphon(graphon: Any, kappa: float) -> Graphon:
    """A :class:`Graphon` from ``None`` (the paper's ``W``), a Graphon or a callable."""
    if graphon is None:
        return NearestNeighbourGraphon(kappa)
    if isinstance(graphon, Graphon):
        return graphon
    if callable(graphon):
        return Graphon(graphon, name=getattr(graphon, "__name__", "callable"))
    raise ParameterError("graphon", graphon, "a Graphon or a callable W(x, y)", "unknown")


# --------------------------------------------------------------------------- random graphs
def bernoulli_positions(rng: np.random.Generator, total: int, p: float) -> np.ndarray:
    """Indices of the successes among ``total`` independent Bernoulli(``p``) trials.

    Geometric skipping: the gaps between successes are Geometric(``p``), so the work is
    O(number of successes), not O(total).
    """
    if total <= 0 or p <= 0:
        return np.empty(0, dtype=np.int64)
    if p >= 1:
        return np.arange(total, dtype=np.int64)
    out = []
    pos = -1
    while True:
        remaining = total - 1 - pos
        m = int(remaining * p + 6 * math.sqrt(remaining * p + 1) + 16)
        cand = pos + np.cumsum(rng.geometric(p, size=m).astype(np.int64))
        out.append(cand[cand < total])
        if cand[-1] >= total:
            break
        pos = int(cand[-1])
    return np.concatenate(out)


def check_seed(seed: Any) -> int:
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        try:
            val = int(str(seed))
        except ValueError:
            raise ParameterError("graph_seed", seed, "an integer seed >= 0", "not an integer") \
                from None
        if val < 0 or str(val) != str(seed).strip():
            raise ParameterError("graph_seed", seed, "an integer seed >= 0")
        return val
    return int(seed)


def check_sparsity(sparsity: Any) -> float:
    """Validate ``gamma`` of ``alpha_n = n^(-gamma)``: ``0 < gamma < 1/2``."""
    allowed = "0 < sparsity < 1/2 (alpha_n = n^-sparsity)"
    if sparsity is None:
        raise ParameterError("sparsity", None, allowed + " for sparse-random graphs", "missing")
    try:
        g = float(sparsity)
    except (TypeError, ValueError):
        raise ParameterError("sparsity", sparsity, allowed, "not a number") from None
    if not (0 < g < 0.5):
        raise ParameterError("sparsity", sparsity, allowed)
    return g


def random_graph(
    n: int,
    kappa: float,
    *,
    graph_seed: int = 0,
    sparsity: float | None = None,
    graphon: Any = None,
    require_sparsity: bool = False,
) -> Coupling:
    """A ``w-random`` (``sparsity=None``) or ``sparse-random`` graph on ``n`` nodes.

    See the module docstring.  Deterministic for a given ``graph_seed``
    (``numpy.random.default_rng``).
    """
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 3:
        raise ParameterError("n", n, "an integer n >= 3")
    n = int(n)
    seed = check_seed(graph_seed)
    gamma = check_sparsity(sparsity) if (require_sparsity or sparsity is not None) else None
    alpha = 1.0 if gamma is None else float(n) ** (-gamma)
    kind = "w-random" if gamma is None else "sparse-random"
    g = as_graphon(graphon, kappa)
    rng = np.random.default_rng(seed)
    info: dict[str, Any] = {"graph_seed": seed, "graphon": g.describe()}
    if gamma is not None:
        info.update(sparsity=gamma, alpha_n=alpha, weight=1.0 / alpha)
    if isinstance(g, NearestNeighbourGraphon):
        return _nn_random(n, g, alpha, rng, kind, info)
    return _generic_random(n, g, alpha, rng, kind, info)


def _csr(n: int, rows: np.ndarray, cols: np.ndarray, weight: float):
    import scipy.sparse as sp

    data = np.full(rows.shape, weight)
    return sp.csr_matrix((data, (rows, cols)), shape=(n, n))


def _nn_random(
    n: int, g: NearestNeighbourGraphon, alpha: float, rng: np.random.Generator,
    kind: str, info: dict,
) -> Coupling:
    p = g.offset_averages(n)
    d = np.arange(n)
    full = p == 1.0
    # Radius of the probability-1 window {0..r} U {n-r..n-1} (r = -1: empty).
    r = -1
    while r + 1 <= (n - 1) // 2 and full[r + 1] and full[(n - r - 1) % n]:
        r += 1
    in_window = np.zeros(n, dtype=bool)
    if r >= 0:
        in_window[: r + 1] = True
    if r > 0:
        in_window[n - r :] = True
    rows_list, cols_list = [], []
    if alpha < 1.0:
        band = d[in_window]
        pos = bernoulli_positions(rng, n * band.size, alpha)
        k, i = np.divmod(pos, band.size)
        rows_list.append(k)
        cols_list.append((k + band[i]) % n)
    rest = d[(~in_window) & (p > 0)]
    for off in rest:
        prob = alpha * p[off]
        k = bernoulli_positions(rng, n, prob)
        rows_list.append(k)
        cols_list.append((k + off) % n)
    rows = np.concatenate(rows_list) if rows_list else np.empty(0, dtype=np.int64)
    cols = np.concatenate(cols_list) if cols_list else np.empty(0, dtype=np.int64)
    info = {**info, "random_offsets": int(rest.size)}
    sparse = SparseCoupling(_csr(n, rows, cols, 1.0 / alpha), kind=kind, info=info)
    if alpha < 1.0 or r < 0:
        return sparse
    window = WindowCoupling(n, r)
    return SumCoupling([window, sparse], kind=kind, info={**info, "window_radius": r})


def _generic_random(
    n: int, g: Graphon, alpha: float, rng: np.random.Generator, kind: str, info: dict
) -> Coupling:
    block = max(1, min(n, 2_000_000 // n))
    rows_list, cols_list = [], []
    for r0 in range(0, n, block):
        rows = np.arange(r0, min(n, r0 + block))
        prob = alpha * g.cell_averages(n, rows)
        if prob.max(initial=0.0) > 1 + 1e-12:
            raise ParameterError(
                "graphon", g.name, "alpha_n <W>_kj <= 1 (edge probabilities)",
                f"too large (max {prob.max():.3g})",
            )
        k, j = np.nonzero(rng.random(prob.shape) < prob)
        rows_list.append(k + r0)
        cols_list.append(j)
    rows = np.concatenate(rows_list)
    cols = np.concatenate(cols_list)
    return SparseCoupling(_csr(n, rows, cols, 1.0 / alpha), kind=kind, info=info)


def w_random_graph(n: int, kappa: float, graph_seed: int = 0, graphon: Any = None) -> Coupling:
    """Random dense graph: edge ``j -> k`` with probability ``<W>_kj``."""
    return random_graph(n, kappa, graph_seed=graph_seed, graphon=graphon)


def sparse_random_graph(
    n: int, kappa: float, sparsity: float, graph_seed: int = 0, graphon: Any = None
) -> Coupling:
    """Random sparse graph: probability ``n^-sparsity <W>_kj``, weight ``n^sparsity``."""
    return random_graph(
        n, kappa, graph_seed=graph_seed, sparsity=sparsity, graphon=graphon,
        require_sparsity=True,
    )


#: Network families built from a graphon by :func:`graphon_network`.
GRAPHON_NETWORKS = ("weighted", "w-random", "sparse-random")


def parse_graphon(text: Any) -> Graphon:
    """A :class:`~twistkit.graphs.graphons.Graphon` from an expression in ``x`` and ``y``.

    ``x`` is the receiving node's position; the expression goes through the safe parser
    (:func:`twistkit.expressions.parse_expr`, no ``eval``) and is validated on a 257 x 257 grid:
    finite, ``>= 0`` and not identically zero (:class:`~twistkit.errors.ParameterError`).
    A Graphon is returned unchanged.

    Examples
    --------
    >>> g = parse_graphon("1 - max(x, y)")
    >>> float(g(0.25, 0.5))
    0.5
    """
    if isinstance(text, Graphon):
        return text
    if not isinstance(text, str):
        raise ParameterError("graphon", text, "an expression in x and y", "not an expression")
    t = text.strip()

    def func(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return parse_expr(t, "graphon", variables={"x": x, "y": y})

    grid = np.linspace(0.0, 1.0, 257)
    vals = func(grid[:, None], grid[None, :])
    allowed = "a graphon W(x, y) >= 0, finite and not identically zero on [0, 1]^2"
    if vals.min() < 0:
        raise ParameterError("graphon", text, allowed, f"negative somewhere (min {vals.min():.3g})")
    if not np.any(vals > 0):
        raise ParameterError("graphon", text, allowed, "identically zero")
    return Graphon(func, name=t)


def graphon_network(graphon: Any, n: int, kind: str = "weighted", graph_seed: int = 0,
                    sparsity: float | None = None):
    """A network on ``n`` nodes from a graphon: ``weighted`` (``w_kj = <W>_kj``, dense),
    ``w-random`` (edge ``j -> k`` with probability ``<W>_kj``; needs ``W <= 1``) or
    ``sparse-random`` (probability ``n^-sparsity <W>_kj``, weight ``n^sparsity``)."""
    g = parse_graphon(graphon)
    if kind == "weighted":
        cpl = DenseCoupling(g.cell_averages(int(n)), circulant=False)
        cpl.kind = "graphon-weighted"
        cpl.info = {"graphon": g.describe()}
        return cpl
    if kind == "w-random":
        return random_graph(int(n), 0.5, graph_seed=graph_seed, graphon=g)
    if kind == "sparse-random":
        return random_graph(int(n), 0.5, graph_seed=graph_seed, graphon=g, sparsity=sparsity,
                            require_sparsity=True)
    raise ParameterError("graph", kind, "weighted, w-random or sparse-random with a graphon",
                         "unknown")
