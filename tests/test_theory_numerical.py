"""The independent route: Galerkin normal form vs the analytic beta, CL and KM simulations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twistkit import ContinuumProblem, Params, RunSettings, simulate
from twistkit.theory import (
    cl_simulation_beta,
    coefficients,
    finite_n_critical_b1,
    numerical_beta,
    numerical_normal_form,
)
from twistkit.theory.numerical import GalerkinCL


def test_taylor_parts_reproduce_continuum_rhs():
    """P1 + P2 + P3 is the Taylor expansion of ContinuumProblem.rhs (error O(h^4))."""
    q, kappa, sigma, b1, b3 = 2, 0.37, 0.6, 0.3, 0.8
    g = GalerkinCL(q, kappa, sigma, b1, b3, truncation=8, grid=64)
    prob = ContinuumProblem(Params(n=64, q=q, kappa=kappa, sigma=sigma, b1=b1, b3=b3), modes=64)
    rng = np.random.default_rng(1)
    v = sum(rng.normal() * np.cos(2 * np.pi * k * g.x + rng.uniform(0, 6)) for k in range(5))
    errs = []
    for h in (1e-2, 5e-3):
        exact = prob.rhs(0.0, h * v)
        assert np.allclose(exact, g.field(h * v), atol=1e-14)
        approx = sum(h**n * g.homogeneous(v, n).real for n in (1, 2, 3))
        errs.append(np.max(np.abs(exact - approx)))
    assert 12 < errs[0] / errs[1] < 20  # fourth order


def test_multilinear_forms_by_polarisation():
    g = GalerkinCL(1, 0.4, 0.5)
    rng = np.random.default_rng(2)
    x = sum(rng.normal() * g.mode(k) for k in (-2, -1, 1, 2))
    y = sum(rng.normal() * g.mode(k) for k in (-1, 0, 1, 3))
    assert np.allclose(g.B(x, y), g.B(y, x), atol=1e-14)
    assert np.allclose(g.B(x, x) / 2, g.project(g.homogeneous(x, 2)), atol=1e-13)
    assert np.allclose(g.C(x, x, x) / 6, g.project(g.homogeneous(x, 3)), atol=1e-13)
    assert np.allclose(g.C(x, y, x), g.C(x, x, y), atol=1e-13)


GRID = [(q, k, s) for q in (1, 2, 3, 4) for k in (0.3, 0.4, 0.5) for s in (0.0, math.pi / 3)]


@pytest.mark.parametrize("q,kappa,sigma", GRID)
def test_numerical_beta_matches_analytic(q, kappa, sigma):
    b3 = 0.5
    nf = coefficients(q, kappa, sigma, b3)
    num = numerical_normal_form(q, kappa, sigma, b3)
    assert num.beta == pytest.approx(nf.beta, rel=1e-10)
    assert num.beta1sigma == pytest.approx(nf.beta1sigma, abs=1e-13)  # b3-free part
    assert num.b1q == pytest.approx(nf.b1q, abs=1e-14)
    assert num.omega0 == pytest.approx(-nf.nuq, abs=1e-14)


@pytest.mark.parametrize("q", [5, 6, 8])
def test_numerical_beta_any_q(q):
    for kappa, sigma in [(0.31, 0.0), (0.42, 0.9)]:
        assert numerical_beta(q, kappa, sigma, 0.2) == pytest.approx(
            coefficients(q, kappa, sigma, 0.2).beta, rel=1e-10)


def test_truncation_and_grid_independence():
    ref = numerical_normal_form(2, 0.35, 0.7, 0.0)
    for modes, grid in [(4, None), (6, 128), (10, 256)]:
        other = numerical_normal_form(2, 0.35, 0.7, 0.0, modes=modes, grid=grid)
        assert other.beta == pytest.approx(ref.beta, abs=1e-14)
    with pytest.raises(ValueError):
        GalerkinCL(2, 0.35, 0.7, truncation=3)


def test_b3_enters_as_three_quarters():
    a = numerical_beta(3, 0.4, 0.4, 0.0)
    b = numerical_beta(3, 0.4, 0.4, 1.0)
    assert b - a == pytest.approx(0.75, abs=1e-13)


def test_cl_simulation_confirms_beta_pitchfork():
    """Third route: r^2 of CL simulations below b1q (q = 2, kappa = 0.4, sigma = 0)."""
    res = cl_simulation_beta(2, 0.4, 0.0, 0.5, modes=32, t_end=3000)
    assert max(res["drift"]) < 1e-6
    assert res["beta"] == pytest.approx(coefficients(2, 0.4, 0.0, 0.5).beta, rel=1e-3)


@pytest.mark.slow
def test_cl_simulation_settles_kappa_half_closed_form():
    """kappa = 1/2, sigma = pi/3, b3 = 0: beta = 3/52 (ours), not 9/52 (printed closed form)."""
    res = cl_simulation_beta(1, 0.5, math.pi / 3, 0.0, (-0.008, -0.004), modes=16, t_end=2500)
    assert res["beta"] == pytest.approx(3 / 52, rel=1e-3)
    assert abs(res["beta"] - 9 / 52) > 0.1


KM_SETS = [
    # q, kappa, sigma, b3, n, mus, t_end
    (2, 0.4, 0.0, 0.5, 1000, (-0.003, -0.006, -0.009), 2500),
    (1, 0.5, 0.0, 0.5, 1000, (-0.003, -0.006, -0.009), 2500),
    (2, 0.4, math.pi / 3, 0.5, 400, (-0.004, -0.008, -0.012), 1500),
]


@pytest.mark.slow
@pytest.mark.parametrize("q,kappa,sigma,b3,n,mus,t_end", KM_SETS)
def test_km_slope_matches_beta(q, kappa, sigma, b3, n, mus, t_end):
    """KM runs just below the finite-n critical gain: d r^2 / d b1 = -1/beta within 3%.

    Each run starts from a small mode-q perturbation (r = 0.05) of the twisted state; the
    slope at mu = 0 is the linear coefficient of a fit r^2 = a mu + c mu^2.
    """
    b1c, mode = finite_n_critical_b1(n, q, kappa, sigma)
    assert mode == q
    beta = coefficients(q, kappa, sigma, b3).beta
    x = np.arange(1, n + 1) / n
    r2 = []
    for m in mus:
        res = simulate(
            Params(n=n, q=q, kappa=kappa, sigma=sigma, b1=b1c + m, b3=b3),
            RunSettings(t_end=t_end, save_every=t_end / 50, rtol=1e-8, atol=1e-10),
            v0=0.05 * np.cos(2 * np.pi * q * x),
        )
        r = res.fit().r
        assert abs(r[-1] - r[-3]) < 1e-4 * r[-1]  # converged
        r2.append(r[-1] ** 2)
    mus_a = np.asarray(mus)
    a, _ = np.linalg.lstsq(np.vstack([mus_a, mus_a**2]).T, np.asarray(r2), rcond=None)[0]
    assert a == pytest.approx(-1 / beta, rel=0.03)
