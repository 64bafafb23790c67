"""Compiled kernels vs the NumPy reference vs dense sums (tolerance 1e-12)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twistkit import ContinuumProblem, DenseCoupling, KuramotoProblem, Params
from twistkit.errors import ParameterError
from twistkit.registry import check_backend
from twistkit.solve.kernels import (
    BACKENDS,
    available_backends,
    default_backend,
    get_backend,
    make_rhs,
)

numba = pytest.importorskip("numba")

from twistkit.solve.kernels import _numba as K  # noqa: E402
from twistkit.solve.kernels import _sincos as SC  # noqa: E402
from twistkit.solve.kernels.numba_backend import NumbaRHS  # noqa: E402

CASES = [
    dict(n=97, q=1, kappa=0.3, sigma=0.0, b1=0.0, b3=0.0),
    dict(n=200, q=2, kappa=0.4, sigma=0.0, b1=0.55, b3=0.5),
    dict(n=301, q=3, kappa=0.17, sigma=math.pi / 3, b1=0.255, b3=0.1),
    dict(n=64, q=1, kappa=0.5, sigma=-0.7, b1=0.1, b3=0.0),  # complete graph
]


def test_registry_and_default():
    assert {"numpy", "numba"} <= set(BACKENDS)
    assert default_backend() == "numba"
    assert "numba" in available_backends()
    assert check_backend(None) == "numba"
    assert get_backend("numpy").name == "numpy"
    with pytest.raises(ParameterError, match="backend"):
        check_backend("cuda")
    p = Params(n=50, q=1, kappa=0.3)
    assert KuramotoProblem(p).backend == "numba"
    ref = KuramotoProblem(p, backend="numpy")
    assert make_rhs(ref) == ref.rhs  # the numpy backend is the problem's own rhs
    assert isinstance(make_rhs(KuramotoProblem(p)), NumbaRHS)


def test_sincos_accuracy():
    rng = np.random.default_rng(1)
    u = np.concatenate([
        rng.uniform(-20, 20, 5000),
        rng.uniform(-1e5, 1e5, 5000),
        np.arange(-40, 41) * (np.pi / 2),  # quadrant boundaries
        rng.uniform(1e5, 1e9, 50),  # libm fallback
        [0.0, -0.0, 1e-300],
    ])
    c, s = SC.sincos(u)
    assert np.max(np.abs(c - np.cos(u))) <= 5e-16
    assert np.max(np.abs(s - np.sin(u))) <= 5e-16


@pytest.mark.parametrize("case", CASES)
def test_numba_vs_numpy_vs_dense(case):
    p = Params(**case)
    fast = KuramotoProblem(p)
    ref = KuramotoProblem(p, backend="numpy")
    dense = KuramotoProblem(p, DenseCoupling(ref.graph.dense()), backend="numpy")
    dense_nonc = KuramotoProblem(p, DenseCoupling(ref.graph.dense(), circulant=False))
    circ = KuramotoProblem(p, DenseCoupling(ref.graph.dense(), circulant=True))
    assert fast.kernel_spec().kind in ("ring", "complete")
    assert dense_nonc.kernel_spec().kind == "dense"
    assert circ.kernel_spec().kind == "circulant"
    rng = np.random.default_rng(7)
    for v in (rng.uniform(-np.pi, np.pi, p.n), 0.01 * rng.standard_normal(p.n)):
        f_ref = ref.rhs(0.0, v)
        f_dense = dense.rhs(0.0, v)
        for prob in (fast, dense_nonc, circ):
            f = make_rhs(prob)(0.0, v)
            assert np.max(np.abs(f - f_ref)) <= 1e-12
            assert np.max(np.abs(f - f_dense)) <= 1e-12
        # an independent route: eq. (1) in the phases, dv/dt = du/dt - Omega_D
        u = ref.to_phase(0.0, v)
        f_phase = ref.phase_rhs(0.0, u) - ref.Omega_D
        assert np.max(np.abs(make_rhs(fast)(0.0, v) - f_phase)) <= 1e-12


def test_stacks_of_states():
    p = Params(n=40, q=1, kappa=0.25, b1=0.3)
    prob = KuramotoProblem(p)
    v = np.random.default_rng(0).uniform(-1, 1, (3, 40))
    out = prob.rhs(0.0, v)
    assert out.shape == (3, 40)
    assert np.allclose(out[1], make_rhs(prob)(0.0, v[1]), atol=1e-13, rtol=0)


@pytest.mark.parametrize("n", [20_011, 3 * K.RESUM + 17])
def test_ring_resummation_large_n(n):
    """Past several re-summation points the sliding window still matches exact sums."""
    p = Params(n=n, q=3, kappa=0.37, sigma=0.4, b1=0.2, b3=0.3)
    fast = KuramotoProblem(p)
    ref = KuramotoProblem(p, backend="numpy")
    v = np.random.default_rng(3).uniform(-np.pi, np.pi, n)
    f = make_rhs(fast)(0.0, v)
    assert np.max(np.abs(f - ref.rhs(0.0, v))) <= 1e-12
    # exact (fsum) coupling at nodes around the re-summation points and at the ends
    u = ref.to_phase(0.0, v)
    pr = ref.graph.p
    for i in (0, 1, K.RESUM - 1, K.RESUM, K.RESUM + 1, n - pr - 1, n - 1):
        idx = (i + np.arange(-pr, pr + 1)) % n
        coup = math.fsum(np.sin(u[idx] - u[i] + p.sigma)) / n
        exact = ref.drift + coup - p.b1 * v[i] - p.b3 * v[i] ** 3
        assert abs(f[i] - exact) <= 1e-12


@pytest.mark.parametrize("n", [1000, 100_000])
def test_twisted_state_residual(n):
    for case in (dict(q=2, kappa=0.4), dict(q=5, kappa=0.21, sigma=1.0), dict(q=1, kappa=0.5)):
        p = Params(n=n, b1=0.55, b3=0.5, **case)
        prob = KuramotoProblem(p)
        assert prob.target_residual <= 1e-12
        assert np.max(np.abs(make_rhs(prob)(0.0, np.zeros(n)))) <= 1e-12
        assert np.max(np.abs(prob.rhs(0.0, np.zeros(n)))) <= 1e-12


def test_into_matches_call_and_reuses_buffers():
    p = Params(n=500, q=2, kappa=0.4, b1=0.55, b3=0.5)
    rhs = NumbaRHS(KuramotoProblem(p, backend="numpy").kernel_spec())
    v = np.random.default_rng(2).uniform(-3, 3, 500)
    out = np.empty(500)
    a = rhs(0.0, v)
    b = rhs.into(v, out)
    assert b is out and np.array_equal(a, b)
    with pytest.raises(ValueError, match="shape"):
        rhs(0.0, v[:10])


@pytest.mark.parametrize("sigma", [0.0, math.pi / 3])
def test_continuum_numba_and_circulant_vs_fft(sigma):
    p = Params(n=129, q=2, kappa=0.3, sigma=sigma, b1=0.2, b3=0.1)
    fast = ContinuumProblem(p, 128)
    ref = ContinuumProblem(p, 128, backend="numpy")
    x = ref.x
    v = 0.3 * np.sin(2 * np.pi * x) + 0.1 * np.cos(6 * np.pi * x)
    f_ref = ref.rhs(0.0, v)
    assert np.max(np.abs(make_rhs(fast)(0.0, v) - f_ref)) <= 1e-12
    spec = ref.kernel_spec()
    assert spec.kind == "circulant" and spec.fourier is not None
    assert np.max(np.abs(NumbaRHS(spec)(0.0, v) - f_ref)) <= 1e-12


def test_graphs_without_kernel_use_their_own_apply():
    """Sparse/random graphs keep their O(nnz) apply; dop853-numba falls back to SciPy."""
    from twistkit import RunSettings
    from twistkit.graphs import make_graph
    from twistkit.solve.integrate import integrate
    from twistkit.solve.kernels import has_kernel

    p = Params(n=60, q=1, kappa=0.3, b1=0.2)
    g = make_graph("w-random", 60, 0.3, graph_seed=2)
    prob = KuramotoProblem(p, g)
    ref = KuramotoProblem(p, g, backend="numpy")
    assert not has_kernel(prob)
    v = np.random.default_rng(0).uniform(-1, 1, 60)
    np.testing.assert_array_equal(make_rhs(prob)(0.0, v), ref.rhs(0.0, v))
    sol = integrate(prob, v, np.linspace(0, 2, 3), RunSettings(t_end=2, method="dop853-numba"))
    assert sol.success and "fallback" in sol.extra
