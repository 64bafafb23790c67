"""Graphs beyond the ring: coupling operators vs the dense reference, graphons, random graphs."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp

from twistkit.cli import main
from twistkit.errors import ParameterError
from twistkit.graphs import (
    DenseCoupling,
    Graphon,
    GraphSpec,
    NearestNeighbourGraphon,
    SparseCoupling,
    SumCoupling,
    WindowCoupling,
    bernoulli_positions,
    make_graph,
    random_graph,
    sparse_random_graph,
    w_random_graph,
)
from twistkit.models.network import KuramotoProblem
from twistkit.params import Params

RNG = np.random.default_rng(12345)


def _z(n, m=None):
    shape = (n,) if m is None else (m, n)
    return np.exp(1j * RNG.uniform(0, 2 * np.pi, size=shape)) * RNG.uniform(0.5, 2, size=shape)


def _dense_ref(w, z):
    return np.einsum("kj,...j->...k", w.astype(complex), z) / w.shape[0]


# ------------------------------------------------------------------ operators vs dense
@pytest.mark.parametrize("n,p", [(11, -1), (11, 0), (11, 2), (12, 5), (12, 6), (9, 4)])
def test_window_matches_dense(n, p):
    g = WindowCoupling(n, p)
    w = g.dense()
    d = (np.arange(n)[None, :] - np.arange(n)[:, None]) % n
    cyc = np.minimum(d, n - d)
    np.testing.assert_array_equal(w, (cyc <= p).astype(float))
    z = _z(n, 3)
    np.testing.assert_allclose(g.apply(z), _dense_ref(w, z), atol=1e-13)
    assert g.circulant


def test_window_equals_ring_and_sparse_dense_agree():
    n = 40
    ring = make_graph("ring", n, 0.3)
    np.testing.assert_array_equal(WindowCoupling(n, ring.p).dense(), ring.dense())
    w = ring.dense()
    z = _z(n, 4)
    for g in (SparseCoupling(w), DenseCoupling(w)):
        np.testing.assert_allclose(g.apply(z), ring.apply(z), atol=1e-13)
        np.testing.assert_allclose(g.apply(z[0]), ring.apply(z[0]), atol=1e-13)
        assert g.circulant
    # real input and twisted sums through the generic path
    np.testing.assert_allclose(SparseCoupling(w).apply(z.real), ring.apply(z.real), atol=1e-13)
    np.testing.assert_allclose(SparseCoupling(w).twisted_sums(2, 0.4), ring.twisted_sums(2, 0.4),
                               atol=1e-14)
    np.testing.assert_array_equal(SparseCoupling(w).offset_weights(), ring.offset_weights())


def test_sparse_random_matrix_matches_dense_and_circulant_detection():
    n = 57
    m = sp.random(n, n, density=0.1, random_state=3, format="csr") * 3.0
    g = SparseCoupling(m)
    z = _z(n, 2)
    np.testing.assert_allclose(g.apply(z), _dense_ref(m.toarray(), z), atol=1e-13)
    assert not g.circulant
    circ = make_graph("ring", n, 0.2).dense() * 0.7
    circ[np.arange(n), (np.arange(n) + 5) % n] = 2.0
    assert SparseCoupling(circ).circulant
    circ[3, 9] += 1.0
    assert not SparseCoupling(circ).circulant
    assert not DenseCoupling(circ).circulant


def test_sum_coupling():
    n = 30
    a = WindowCoupling(n, 3)
    b = SparseCoupling(sp.random(n, n, density=0.05, random_state=1))
    s = SumCoupling([a, b])
    z = _z(n)
    np.testing.assert_allclose(s.apply(z), _dense_ref(a.dense() + b.dense(), z), atol=1e-13)
    assert not s.circulant
    assert SumCoupling([a, WindowCoupling(n, 1)]).circulant


# ------------------------------------------------------------------ graphons
def _clip_area(poly, a, b, c):
    """Area of the polygon intersected with the half-plane a x + b y <= c (exact)."""
    out = []
    for i in range(len(poly)):
        p, q = poly[i], poly[(i + 1) % len(poly)]
        fp, fq = a * p[0] + b * p[1] - c, a * q[0] + b * q[1] - c
        if fp <= 0:
            out.append(p)
        if fp * fq < 0:
            t = fp / (fp - fq)
            out.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
    return out


def _area(poly):
    if len(poly) < 3:
        return 0.0
    x = np.array([p[0] for p in poly])
    y = np.array([p[1] for p in poly])
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _exact_cell_average(n, kappa, k, j):
    """n^2 * area of the cell within {|x-y| <= kappa} U {|x-y| >= 1-kappa}, by clipping."""
    sq = [(k / n, j / n), ((k + 1) / n, j / n), ((k + 1) / n, (j + 1) / n), (k / n, (j + 1) / n)]
    band = _clip_area(_clip_area(sq, 1, -1, kappa), -1, 1, kappa)  # |x - y| <= kappa
    lo = _clip_area(sq, 1, -1, -(1 - kappa))  # x - y <= -(1 - kappa)
    hi = _clip_area(sq, -1, 1, -(1 - kappa))  # y - x <= -(1 - kappa)
    return n * n * (_area(band) + _area(lo) + _area(hi))


@pytest.mark.parametrize("n,kappa", [(10, 0.4), (13, 0.27), (10, 0.3), (16, 0.5), (9, 0.05)])
def test_nn_graphon_exact_cell_averages(n, kappa):
    g = NearestNeighbourGraphon(kappa)
    p = g.cell_averages(n)
    # exact row sums: (1/n) sum_j <W>_kj = n int_{I_k} int W dy dx = 2 kappa (kappa < 1/2)
    np.testing.assert_allclose(p.sum(axis=1) / n, min(2 * kappa, 1.0), atol=1e-13)
    for k in range(n):
        for j in range(n):
            assert p[k, j] == pytest.approx(_exact_cell_average(n, kappa, k, j), abs=1e-12)


def test_generic_quadrature_accuracy():
    # polynomial graphon: order 2 Gauss is exact (degree 3 per variable)
    g = Graphon(lambda x, y: x**3 * y + 1.0, order=2)
    n = 7
    e = np.arange(n + 1) / n
    mx4 = (e[1:] ** 4 - e[:-1] ** 4) / 4 * n
    my2 = (e[1:] ** 2 - e[:-1] ** 2) / 2 * n
    np.testing.assert_allclose(g.cell_averages(n), np.outer(mx4, my2) + 1.0, atol=1e-14)
    # piecewise constant with declared breakpoints (not on cell edges): exact
    bp = [0.33, 0.71]

    def block(x, y):
        return np.where(x < 0.33, 1.0, np.where(x < 0.71, 0.25, 0.5)) * np.where(y < 0.71, 1, 0.2)

    pc = Graphon(block, breakpoints=bp, piecewise_constant=True)
    fine = Graphon(block, breakpoints=bp, order=1)
    m = 10
    a = pc.cell_averages(m)
    # independent: length of overlap of each cell with the pieces
    def frac(lo, hi, cuts, vals):
        edges = [0.0, *cuts, 1.0]
        return sum(v * max(0.0, min(hi, edges[i + 1]) - max(lo, edges[i]))
                   for i, v in enumerate(vals)) * m
    fx = [frac(k / m, (k + 1) / m, [0.33, 0.71], [1, 0.25, 0.5]) for k in range(m)]
    fy = [frac(k / m, (k + 1) / m, [0.71], [1, 0.2]) for k in range(m)]
    np.testing.assert_allclose(a, np.outer(fx, fy), atol=1e-14)
    np.testing.assert_allclose(fine.cell_averages(m), a, atol=1e-14)
    # undeclared diagonal jumps (nearest-neighbour W): error shrinks with the order
    nn = NearestNeighbourGraphon(0.4)
    exact = nn.cell_averages(12)
    err = [np.abs(Graphon(nn.func, order=o).cell_averages(12) - exact).max() for o in (2, 16)]
    assert err[1] < 0.5 * err[0]
    assert err[1] < 0.05


def test_graphon_validation():
    with pytest.raises(ParameterError, match="graphon"):
        Graphon(lambda x, y: x - 0.5).cell_averages(4)
    with pytest.raises(ParameterError, match="graphon"):
        Graphon(lambda x, y: np.full(np.broadcast(x, y).shape, np.nan)).cell_averages(4)
    with pytest.raises(ParameterError, match="graphon"):
        random_graph(20, 0.4, graphon=lambda x, y: 2.0 + 0 * x)  # probability > 1
    with pytest.raises(ParameterError):
        Graphon("not callable")


# ------------------------------------------------------------------ random graphs
def test_bernoulli_positions():
    rng = np.random.default_rng(0)
    total, p = 200_000, 0.01
    pos = bernoulli_positions(rng, total, p)
    sd = math.sqrt(total * p * (1 - p))
    assert abs(pos.size - total * p) < 5 * sd
    assert np.all(np.diff(pos) > 0) and pos[0] >= 0 and pos[-1] < total
    assert abs(pos.mean() - total / 2) < 5 * total / math.sqrt(12 * pos.size)
    np.testing.assert_array_equal(bernoulli_positions(rng, 5, 1.0), np.arange(5))
    assert bernoulli_positions(rng, 5, 0.0).size == 0


def test_w_random_nn_structure_and_statistics():
    n, kappa = 400, 0.4
    g = w_random_graph(n, kappa, graph_seed=3)
    assert isinstance(g, SumCoupling) and not g.circulant
    w = g.dense()
    assert set(np.unique(w)) <= {0.0, 1.0}
    p = NearestNeighbourGraphon(kappa).offset_averages(n)
    d = (np.arange(n)[None, :] - np.arange(n)[:, None]) % n
    np.testing.assert_array_equal(w[p[d] == 1.0], 1.0)
    np.testing.assert_array_equal(w[p[d] == 0.0], 0.0)
    for off in np.nonzero((p > 0) & (p < 1))[0]:
        freq = w[np.arange(n), (np.arange(n) + off) % n].mean()
        assert abs(freq - p[off]) < 5 * math.sqrt(p[off] * (1 - p[off]) / n)
    # operator vs its own dense matrix, reproducibility
    z = _z(n)
    np.testing.assert_allclose(g.apply(z), _dense_ref(w, z), atol=1e-12)
    np.testing.assert_array_equal(w_random_graph(n, kappa, graph_seed=3).dense(), w)
    assert np.any(w_random_graph(n, kappa, graph_seed=4).dense() != w)


def test_sparse_random_statistics():
    n, kappa, gamma = 600, 0.3, 0.4
    g = sparse_random_graph(n, kappa, gamma, graph_seed=1)
    alpha = n**-gamma
    w = g.dense()
    vals = np.unique(w)
    np.testing.assert_allclose(vals[vals > 0], 1 / alpha)
    expected = alpha * NearestNeighbourGraphon(kappa).offset_averages(n).sum() * n
    assert abs(g.nnz - expected) < 5 * math.sqrt(expected)
    # mean coupling strength (1/n) sum_j w_kj is 2 kappa on average
    assert abs(w.sum() / n / n - 2 * kappa) < 5 * math.sqrt(2 * kappa / alpha / n**2) + 1e-12
    z = _z(n, 2)
    np.testing.assert_allclose(g.apply(z), _dense_ref(w, z), atol=1e-12)
    assert g.describe()["sparsity"] == gamma


def test_random_general_graphon():
    n = 300

    def wfun(x, y):
        return 0.5 + 0.4 * np.cos(2 * np.pi * (x - y)) * x

    gr = Graphon(wfun, name="cos")
    g = random_graph(n, 0.4, graph_seed=2, graphon=gr)
    prob = gr.cell_averages(n)
    w = g.dense()
    assert abs(w.sum() - prob.sum()) < 5 * math.sqrt((prob * (1 - prob)).sum())
    # block means follow the graphon
    blk = w[:100, :100].mean() - prob[:100, :100].mean()
    assert abs(blk) < 5 * math.sqrt((prob[:100, :100] * (1 - prob[:100, :100])).sum()) / 1e4
    gs = random_graph(n, 0.4, graph_seed=2, graphon=gr, sparsity=0.3)
    assert gs.nnz < g.nnz
    # callable accepted directly
    assert random_graph(50, 0.4, graphon=wfun).n == 50


def test_make_graph_kinds_and_errors():
    for kind, kw in [("ring", {}), ("w-random", {}), ("sparse-random", {"sparsity": 0.25})]:
        g = make_graph(kind, 64, 0.3, **kw)
        assert g.n == 64
    assert make_graph(GraphSpec("w-random", graph_seed=5), 64, 0.3).describe()["graph_seed"] == 5
    with pytest.raises(ParameterError, match="sparsity"):
        make_graph("sparse-random", 64, 0.3)
    with pytest.raises(ParameterError, match="sparsity"):
        make_graph("sparse-random", 64, 0.3, sparsity=0.5)
    with pytest.raises(ParameterError, match="graph_seed"):
        make_graph("w-random", 64, 0.3, graph_seed=-1)
    with pytest.raises(ParameterError, match="graph"):
        make_graph("lattice", 64, 0.3)
    with pytest.raises(ParameterError, match="adjacency"):
        make_graph("adjacency", 64, 0.3)


# ------------------------------------------------------------------ target orbit
def test_target_exact_only_on_circulant_graphs():
    p = Params(n=120, q=2, kappa=0.3, sigma=0.4, b1=0.5)
    ring = KuramotoProblem(p, "ring")
    assert ring.describe()["target_exact"] and ring.target_residual < 1e-14
    g = make_graph("w-random", 120, 0.3, graph_seed=1)
    prob = KuramotoProblem(p, g)
    d = prob.describe()
    assert not d["target_exact"]
    # independent: twisted sums from the dense matrix
    w = g.dense()
    k = np.arange(1, 121)
    sums = (w * np.sin(2 * np.pi * 2 * (k[None, :] - k[:, None]) / 120 + 0.4)).sum(1) / 120
    assert prob.target_residual == pytest.approx(np.max(np.abs(sums - sums.mean())), rel=1e-10)
    assert prob.target_residual > 1e-4
    # the target is not a solution: rhs at v = 0 is the residual vector
    np.testing.assert_allclose(prob.rhs(0.0, np.zeros(120)), sums - sums.mean(), atol=1e-14)
    # same vector field through the dense reference operator
    v = RNG.normal(size=120)
    np.testing.assert_allclose(KuramotoProblem(p, DenseCoupling(w)).rhs(0.0, v),
                               prob.rhs(0.0, v), atol=1e-13)


def test_cli_simulate_random_graphs(capsys):
    import json

    rc = main(["simulate", "--graph", "w-random", "--graph-seed", "2", "--n", "100",
               "--t-end", "5", "--b1", "0.3", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["target_residual"] > 0
    rc = main(["simulate", "--graph", "sparse-random", "--sparsity", "0.3", "--n", "100",
               "--t-end", "5", "--json"])
    assert rc == 0
    capsys.readouterr()
    for argv, flag in [
        (["--graph", "sparse-random"], "--sparsity"),
        (["--graph", "sparse-random", "--sparsity", "0.6"], "--sparsity"),
        (["--graph", "ring", "--sparsity", "0.3"], "--sparsity"),
        (["--graph", "w-random", "--graph-seed", "x"], "--graph-seed"),
        (["--graph", "torus"], "--graph"),
        (["--graph", "adjacency"], "--adjacency"),
    ]:
        rc = main(["simulate", "--n", "50", "--t-end", "1", *argv])
        err = capsys.readouterr().err
        assert rc == 2, argv
        assert err.count("\n") == 1 and flag in err, err
