import math

import numpy as np
import pytest

from twistkit.graphs import DenseCoupling, make_graph
from twistkit.models.network import KuramotoProblem, paper_initial_deviation
from twistkit.params import Params


@pytest.mark.parametrize("n", [7, 100, 1000, 4096])
@pytest.mark.parametrize("q", [1, 2, 3])
@pytest.mark.parametrize("kappa", [0.1, 0.4, 0.5])
@pytest.mark.parametrize("sigma", [0.0, math.pi / 3, -1.2])
def test_twisted_state_is_exact_solution(n, q, kappa, sigma):
    if 2 * q >= n:
        pytest.skip("q < n/2 required")
    p = Params(n=n, q=q, kappa=kappa, sigma=sigma, b1=0.3, b3=0.5)
    prob = KuramotoProblem(p)
    res = prob.rhs(0.0, np.zeros(n))
    assert np.max(np.abs(res)) <= 1e-12
    assert prob.target_residual <= 1e-12
    # the literal eq. (1) in the phases: d hat u/dt = Omega_D^n
    u = prob.target(3.7)
    assert np.max(np.abs(prob.phase_rhs(3.7, u) - prob.Omega_D)) <= 1e-12


def test_deviation_field_equals_literal_equation():
    """rhs(v) is eq. (1) in the frame of the target: du/dt = dv/dt + Omega_D^n."""
    p = Params(n=300, q=2, kappa=0.37, sigma=0.9, b1=0.4, b3=0.7, omega=0.3)
    prob = KuramotoProblem(p)
    rng = np.random.default_rng(1)
    v = rng.normal(size=300)
    t = 12.5
    lhs = prob.rhs(t, v) + prob.Omega_D
    rhs = prob.phase_rhs(t, prob.to_phase(t, v))
    np.testing.assert_allclose(lhs, rhs, atol=1e-11)


def test_dense_graph_gives_same_field():
    p = Params(n=64, q=2, kappa=0.3, sigma=0.5, b1=0.2, b3=0.1)
    fast = KuramotoProblem(p)
    dense = KuramotoProblem(p, DenseCoupling(make_graph("ring", 64, 0.3).dense()))
    v = np.random.default_rng(2).uniform(-3, 3, 64)
    np.testing.assert_allclose(fast.rhs(0, v), dense.rhs(0, v), atol=1e-12)
    assert dense.Omega_D == pytest.approx(fast.Omega_D, abs=1e-14)


def test_jacobian_matches_finite_differences():
    p = Params(n=40, q=1, kappa=0.3, sigma=0.7, b1=0.25, b3=0.6)
    prob = KuramotoProblem(p)
    v = np.random.default_rng(3).normal(scale=0.3, size=40)
    jac = prob.jacobian(v)
    h = 1e-6
    fd = np.empty((40, 40))
    for j in range(40):
        e = np.zeros(40)
        e[j] = h
        fd[:, j] = (prob.rhs(0, v + e) - prob.rhs(0, v - e)) / (2 * h)
    np.testing.assert_allclose(jac, fd, atol=1e-8)


def test_continuum_target_is_not_exact_on_a_finite_ring():
    p = Params(n=1000, q=2, kappa=0.4, sigma=math.pi / 3, b1=0.3, target="continuum")
    prob = KuramotoProblem(p)
    exact = KuramotoProblem(p.replace(target="network"))
    assert prob.Omega_D == 0.0
    # residual = Omega_D^n - Omega, an O(1/n) quantity (about sin(sigma) cos(2 pi q kappa)/n)
    assert prob.target_residual == pytest.approx(abs(exact.Omega_D - p.Omega), rel=1e-12)
    assert prob.target_residual == pytest.approx(
        math.sin(p.sigma) * math.cos(2 * math.pi * 2 * 0.4) / 1000, rel=0.02
    )


def test_initial_condition_is_seeded_uniform():
    a = paper_initial_deviation(1000, 7)
    b = paper_initial_deviation(1000, 7)
    c = paper_initial_deviation(1000, 8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert a.min() >= -np.pi and a.max() <= np.pi
    # uniform on [-pi, pi]: mean 0, variance pi^2/3 (5 sigma bounds for n = 1000)
    assert abs(a.mean()) < 5 * math.pi / math.sqrt(3 * 1000)
    assert a.var() == pytest.approx(math.pi**2 / 3, rel=0.15)


@pytest.mark.parametrize("n, q, kappa, sigma, omega", [(1000, 2, 0.4, math.pi / 3, 0.0),
                                                       (12345, 3, 0.3, 1.0, 0.7),
                                                       (999, 1, 0.5, -0.4, 0.1),
                                                       (64, 1, 0.25, 0.0, 0.3)])
def test_problem_keeps_one_row_of_size_n_and_the_same_bits(n, q, kappa, sigma, omega):
    """No row of size n is kept until asked for (24 bytes per node less in large runs): the
    target offsets theta are built on first use, not by the compiled kernels' spec (whose
    kernels generate them), then kept; the node indices and positions are built when asked
    for.  theta, Omega_D^n and the target residual have the bits of the literal formulas
    (arrays of size n, eq. (3))."""
    prob = KuramotoProblem(Params(n=n, q=q, kappa=kappa, sigma=sigma, b1=0.5, b3=0.5,
                                  omega=omega, target="network"))

    def big():
        return [k for k, v in vars(prob).items() if isinstance(v, np.ndarray) and v.size >= n]

    assert big() == []
    spec = prob.kernel_spec()
    assert spec is not None and spec.theta.tolist() == [2 * np.pi * q]
    assert big() == []
    assert prob.theta is prob.theta
    assert big() == ["_theta"]
    k = np.arange(1, n + 1)
    assert np.array_equal(prob.theta, 2 * np.pi * q * k / n)
    assert np.array_equal(prob.k, k) and np.array_equal(prob.x, k / n)
    sums = np.full(n, prob.graph.twisted_sums(q, sigma)[0])
    assert prob.Omega_network == float(omega + np.mean(sums))
    assert prob.target_residual == float(np.max(np.abs(omega + sums - prob.Omega_D)))
    assert prob.coords()["node"] is prob.k


def test_ring_without_neighbours_is_refused_by_the_model_check(capsys):
    """floor(n kappa) < 1 leaves the ring uncoupled: the network model's parameter check
    (ModelSpec.check and .build) refuses it, so every command prints the same line."""
    from twistkit.cli import main
    from twistkit.errors import ParameterError
    from twistkit.models.spec import ModelSpec

    p = Params(n=50, q=1, kappa=0.01)
    for call in (ModelSpec().check, ModelSpec().build):
        with pytest.raises(ParameterError) as err:
            call(p)
        assert err.value.name == "kappa" and "at least one neighbour" in str(err.value)
    ModelSpec().check(p.replace(kappa=0.02))  # one neighbour per side
    lines = set()
    for argv in (["simulate", "--n", "50", "--kappa", "0.01", "--t-end", "5"],
                 ["continue", "--n", "50", "--kappa", "0.01", "--to", "0.3"],
                 ["ensemble", "--n", "50", "--kappa", "0.01", "--t-end", "5", "--seeds", "0:1:2"]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        lines.add(err.split(": error: ", 1)[1])
    assert lines == {"--kappa: 0.01 is out of range; allowed: kappa >= 1/n (at least one "
                     "neighbour per side; n = 50)"}
