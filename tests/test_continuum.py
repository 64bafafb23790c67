import math

import numpy as np
import pytest

from twistkit import ModelSpec
from twistkit.errors import ParameterError
from twistkit.experiments.simulate import simulate
from twistkit.models.continuum import ContinuumProblem, box_kernel_multipliers, interpolate_periodic
from twistkit.models.network import KuramotoProblem
from twistkit.params import Params, RunSettings


@pytest.mark.parametrize("q", [1, 2, 4])
@pytest.mark.parametrize("kappa", [0.2, 0.4, 0.5])
@pytest.mark.parametrize("sigma", [0.0, math.pi / 3])
def test_twisted_solution_is_exact(q, kappa, sigma):
    prob = ContinuumProblem(Params(q=q, kappa=kappa, sigma=sigma, b1=0.3, b3=0.5), modes=64)
    assert np.max(np.abs(prob.rhs(0.0, np.zeros(64)))) <= 1e-12


def test_convolution_against_quadrature():
    kappa = 0.37
    prob = ContinuumProblem(Params(kappa=kappa), modes=128)
    x = prob.x
    f = np.exp(np.sin(2 * np.pi * x))  # smooth periodic test function
    conv = prob.convolve(f.astype(complex)).real
    # reference: composite Gauss-Legendre on [x - kappa, x + kappa]
    g, wts = np.polynomial.legendre.leggauss(60)
    ref = np.empty_like(x)
    for i, xi in enumerate(x):
        y = xi + kappa * g
        ref[i] = kappa * np.sum(wts * np.exp(np.sin(2 * np.pi * y)))
    np.testing.assert_allclose(conv, ref, atol=1e-12)


def test_kernel_multipliers():
    k = box_kernel_multipliers(16, 0.5)
    assert k[0] == 1.0 and np.max(np.abs(k[1:])) < 1e-15  # complete graph: mean field
    k = box_kernel_multipliers(16, 0.25)
    assert k[1] == pytest.approx(1 / math.pi)


def test_interpolate_periodic_is_exact_for_trig_polynomials():
    m = 32
    x = np.arange(m) / m
    f = 1 + np.cos(2 * np.pi * 3 * x) + 0.5 * np.sin(2 * np.pi * 7 * x) + 0.2 * np.cos(
        2 * np.pi * 16 * x
    )
    xf = np.arange(128) / 128
    ref = 1 + np.cos(2 * np.pi * 3 * xf) + 0.5 * np.sin(2 * np.pi * 7 * xf) + 0.2 * np.cos(
        2 * np.pi * 16 * xf
    )
    np.testing.assert_allclose(interpolate_periodic(f, 128), ref, atol=1e-13)


def smooth_profile(x):
    return 0.8 * np.sin(2 * np.pi * x) + 0.5 * np.cos(4 * np.pi * x + 0.3) + 0.3 * np.sin(
        6 * np.pi * x
    )


def test_spectral_convergence_in_modes():
    p = Params(q=2, kappa=0.4, sigma=math.pi / 3, b1=0.2, b3=0.5)
    s = RunSettings(t_end=5.0, save_every=5.0, rtol=1e-12, atol=1e-13)
    ref_m = 256

    def final(m):
        prob = ContinuumProblem(p, m)
        r = simulate(p, s, ModelSpec("cl", modes=m), v0=smooth_profile(prob.x))
        return interpolate_periodic(r.v[-1], ref_m)

    ref = final(ref_m)
    ms = np.array([32, 64, 96, 128])
    errs = np.array([np.max(np.abs(final(m) - ref)) for m in ms])
    # Spectral (geometric) convergence: log(err) falls linearly in M, so the local algebraic
    # order -dlog(err)/dlog(M) keeps growing; any fixed-order method would keep it constant.
    # Measured: 8.3e-3, 1.6e-4, 2.9e-6, 6.2e-8 (a factor ~e^{-0.12 M}).
    assert np.all(np.diff(np.log(errs)) < 0)
    assert errs[-1] < 1e-6
    rates = -np.diff(np.log(errs)) / np.diff(ms)
    assert np.all(rates > 0.08), rates
    local_orders = -np.diff(np.log(errs)) / np.diff(np.log(ms))
    assert np.all(np.diff(local_orders) > 0), local_orders
    assert local_orders[-1] > 10


def test_km_converges_to_cl_for_large_n():
    """Theorem thm:2b: max_t ||u_n(t) - u(t)|| -> 0; measured O(1/n) for the ring."""
    p = Params(q=2, kappa=0.4, sigma=math.pi / 3, b1=0.3, b3=0.5)
    s = RunSettings(t_end=20.0, save_every=1.0, rtol=1e-10, atol=1e-12)
    cl = ContinuumProblem(p, 256)
    rcl = simulate(p, s, ModelSpec("cl", modes=256), v0=smooth_profile(cl.x))
    errs = []
    for n in (1024, 4096):
        pn = p.replace(n=n)
        km = KuramotoProblem(pn)
        rkm = simulate(pn, s, v0=smooth_profile(km.x))
        # CL at x_k = k/n (k = n is x = 0), same co-moving frame up to Omega_D - Omega
        ucl = interpolate_periodic(rcl.v, n)
        ucl = np.roll(ucl, -1, axis=-1) + 2 * np.pi * p.q * km.x + cl.Omega * rcl.t[:, None]
        diff = rkm.u - ucl
        errs.append(np.max(np.sqrt(np.mean(diff**2, axis=1))))
    assert errs[1] < 5e-3
    rate = math.log(errs[0] / errs[1]) / math.log(4)
    assert 0.8 < rate < 1.3, (errs, rate)


def test_modes_validation():
    with pytest.raises(ParameterError):
        ContinuumProblem(Params(q=2), modes=4)
    with pytest.raises(ParameterError):
        ContinuumProblem(Params(n=100, q=10), modes=16)
