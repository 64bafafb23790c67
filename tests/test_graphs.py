import math

import numpy as np
import pytest

from twistkit.errors import ParameterError
from twistkit.graphs import (
    CompleteCoupling,
    Coupling,
    DenseCoupling,
    RingCoupling,
    make_graph,
    ring_radius,
)


def paper_weights(n: int, kappa: float) -> np.ndarray:
    """W^n of section 1.3 built literally: w_kj = 1 iff |k-j| <= n kappa or >= n (1-kappa)."""
    k = np.arange(1, n + 1)
    d = np.abs(k[:, None] - k[None, :])
    tol = 1e-9
    return ((d <= n * kappa + tol) | (d >= n * (1 - kappa) - tol)).astype(float)


@pytest.mark.parametrize(
    "n, kappa",
    [(10, 0.3), (11, 0.3), (100, 0.4), (101, 0.25), (1000, 0.4), (64, 0.01), (9, 0.5), (10, 0.5),
     (257, 0.49), (30, 0.1)],
)
def test_fast_coupling_matches_dense_paper_matrix(n, kappa):
    rng = np.random.default_rng(n)
    g = make_graph("ring", n, kappa)
    w = paper_weights(n, kappa)
    np.testing.assert_array_equal(g.dense(), w)
    # the band built from the offsets is the generic route (apply to the identity) exactly
    np.testing.assert_array_equal(Coupling.dense(g), w)
    ref = DenseCoupling(w)
    z = np.exp(1j * rng.uniform(-10, 10, size=(3, n)))
    np.testing.assert_allclose(g.apply(z), ref.apply(z), rtol=0, atol=1e-12)
    # weights of a circulant graph by offset
    np.testing.assert_array_equal(g.offset_weights(), w[0])


def test_ring_radius_counts_exact_products():
    assert ring_radius(10, 0.3) == 3  # 10 * 0.3 = 2.9999999999999996 in floating point
    assert ring_radius(1000, 0.4) == 400
    assert ring_radius(1001, 0.4) == 400
    assert ring_radius(7, 0.1) == 0


def test_kappa_half_is_complete_graph():
    for n in (9, 10, 1000):
        g = make_graph("ring", n, 0.5)
        assert isinstance(g, CompleteCoupling)
        np.testing.assert_array_equal(g.dense(), np.ones((n, n)))
    assert isinstance(make_graph("complete", 12, 0.5), CompleteCoupling)
    with pytest.raises(ParameterError):
        make_graph("complete", 12, 0.4)
    with pytest.raises(ParameterError):
        make_graph("torus", 12, 0.4)


def test_ring_with_zero_radius_is_self_loop_only():
    g = RingCoupling(20, 0.02)
    assert g.p == 0
    z = np.exp(1j * np.arange(20.0))
    np.testing.assert_allclose(g.apply(z), z / 20, atol=1e-15)


@pytest.mark.parametrize("n, kappa, q, sigma", [(1000, 0.4, 2, math.pi / 3), (101, 0.3, 1, -0.7),
                                                (10, 0.5, 3, 1.0), (11, 0.5, 2, 0.5)])
def test_twisted_sums_match_dense_sum(n, kappa, q, sigma):
    g = make_graph("ring", n, kappa)
    w = paper_weights(n, kappa)
    k = np.arange(1, n + 1)
    dense = (w * np.sin(2 * np.pi * q * (k[None, :] - k[:, None]) / n + sigma)).sum(1) / n
    np.testing.assert_allclose(g.twisted_sums(q, sigma), dense, atol=1e-13)
    # generic route through apply()
    np.testing.assert_allclose(DenseCoupling(w).twisted_sums(q, sigma), dense, atol=1e-13)


@pytest.mark.parametrize("n, kappa, q", [(1000, 0.4, 2), (101, 0.3, 1), (12345, 0.37, 3),
                                         (64, 0.25, 5), (2000, 0.45, 1)])
def test_ring_twisted_sums_at_zero_lag_are_the_exact_sum_without_the_terms(n, kappa, q):
    """At sigma = 0 the ring's sum is 0 without forming its 2p + 1 terms: the correctly
    rounded sum of the terms themselves (math.fsum) is that same 0.0, bit for bit; the
    dense sum agrees.  The result is one read-only value broadcast to every node."""
    g = make_graph("ring", n, kappa)
    d = np.arange(-g.p, g.p + 1)
    exact = math.fsum(np.sin(2 * np.pi * q * d / n)) / n
    got = g.twisted_sums(q, 0.0)
    assert got.shape == (n,) and not got.flags.writeable and got.strides == (0,)
    assert np.all(got == exact) and exact == 0.0
    w = paper_weights(n, kappa) if n <= 2000 else None
    if w is not None:
        k = np.arange(1, n + 1)
        dense = (w * np.sin(2 * np.pi * q * (k[None, :] - k[:, None]) / n)).sum(1) / n
        assert np.max(np.abs(dense)) < 1e-13
    # with a lag: the correctly rounded sum of the terms
    s = g.twisted_sums(q, 0.3)
    assert s[0] == math.fsum(np.sin(2 * np.pi * q * d / n + 0.3)) / n


@pytest.mark.parametrize("q", [1, 2, 3, 4])
def test_printed_omega_sum_double_counts_at_kappa_half_even_n(q):
    """Errata: the printed sum over |j| <= n kappa counts the node at distance n/2 twice."""
    n, sigma = 10, 0.8
    j = np.arange(-n // 2, n // 2 + 1)
    printed = np.sin(2 * np.pi * q * j / n + sigma).sum() / n
    exact = CompleteCoupling(n).twisted_sums(q, sigma)[0]
    assert exact == pytest.approx(0.0, abs=1e-15)  # Omega_D^n = omega on the complete graph
    assert printed - exact == pytest.approx((-1) ** q * math.sin(sigma) / n, abs=1e-14)


def test_dense_coupling_detects_circulant():
    w = paper_weights(12, 0.25)
    assert DenseCoupling(w).circulant
    w2 = w.copy()
    w2[0, 5] = 2.0
    assert not DenseCoupling(w2).circulant
    with pytest.raises(ParameterError):
        DenseCoupling(np.ones((3, 4)))
