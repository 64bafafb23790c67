import math

import numpy as np
import pytest

from twistkit.estimators import (
    LeadingTerm,
    leading_term,
    leading_term_profile,
    max_deviation,
    order_parameter,
    rotation,
)


@pytest.mark.parametrize("q", [1, 2, 3, 4, 7])
@pytest.mark.parametrize("psi", [-3.0, -1.0, 0.0, 0.5, 2.9])
def test_leading_term_recovers_synthetic_state(q, psi):
    n = 1000
    k = np.arange(1, n + 1)
    th = 2 * np.pi * q * k / n
    r, om = 0.2, 0.013
    u = th + r * np.sin(th + psi) + om
    fit = leading_term(u, q)
    assert fit.r == pytest.approx(r, abs=1e-13)
    assert fit.Omega_t == pytest.approx(om, abs=1e-13)
    assert math.remainder(fit.psi - psi, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(leading_term_profile(fit, q, k / n), u, atol=1e-12)


def test_leading_term_is_least_squares_fit():
    """The projections equal a generic least-squares fit on {1, cos q theta, sin q theta}."""
    rng = np.random.default_rng(0)
    n, q = 200, 3
    k = np.arange(1, n + 1)
    th = 2 * np.pi * q * k / n
    u = th + rng.normal(scale=0.1, size=n) + 0.3 * np.sin(th + 1.0)
    a = np.column_stack([np.ones(n), np.sin(th), np.cos(th)])
    coef, *_ = np.linalg.lstsq(a, u - th, rcond=None)
    fit = leading_term(u, q)
    # r sin(th + psi) = r cos(psi) sin(th) + r sin(psi) cos(th)
    assert fit.Omega_t == pytest.approx(coef[0], abs=1e-13)
    assert fit.r * math.cos(fit.psi) == pytest.approx(coef[1], abs=1e-13)
    assert fit.r * math.sin(fit.psi) == pytest.approx(coef[2], abs=1e-13)


@pytest.mark.parametrize("q", [2, 3, 4])
def test_printed_mode_one_projection_misses_q_twisted_modulation(q):
    """Errata evidence: eqn:ss1 as printed (cos 2 pi k/n) returns ~0 for a mode-q state."""
    n = 1000
    k = np.arange(1, n + 1)
    th = 2 * np.pi * q * k / n
    v = 0.2 * np.sin(th + 0.4)
    c1 = np.mean(v * np.cos(2 * np.pi * k / n))
    s1 = np.mean(v * np.sin(2 * np.pi * k / n))
    assert 2 * math.hypot(c1, s1) < 1e-14
    assert leading_term(th + v, q).r == pytest.approx(0.2, abs=1e-13)


def test_time_axis_and_cl_offset():
    m, q = 64, 2
    x = np.arange(m) / m
    t = np.linspace(0, 10, 11)
    th = 2 * np.pi * q * x
    u = th[None, :] + 0.1 * np.sin(th[None, :] + 0.5 * t[:, None])
    fit = leading_term(u, q, offset=0)
    assert fit.r.shape == (11,)
    np.testing.assert_allclose(fit.r, 0.1, atol=1e-14)


def test_order_parameters_and_deviation():
    n, q = 500, 2
    k = np.arange(1, n + 1)
    th = 2 * np.pi * q * k / n
    assert order_parameter(th, 0) < 1e-13
    assert order_parameter(th + 0.3, q) == pytest.approx(1.0, abs=1e-13)
    assert max_deviation(th + 1e-3 * np.cos(th), th) == pytest.approx(1e-3, rel=1e-6)


def test_rotation_detects_steady_rotation_only_when_resolved():
    t = np.linspace(0, 200, 401)
    rate = 0.3667
    psi = np.angle(np.exp(1j * rate * t))
    fit = LeadingTerm(np.zeros_like(t), np.full_like(t, 0.14), psi, t, t)
    rot = rotation(t, fit)
    assert rot.oscillating and rot.period == pytest.approx(2 * math.pi / rate, rel=1e-9)
    tiny = LeadingTerm(np.zeros_like(t), np.full_like(t, 1e-9), psi, t, t)
    assert not rotation(t, tiny).oscillating
    still = LeadingTerm(np.zeros_like(t), np.full_like(t, 0.2), np.full_like(t, 1.0), t, t)
    assert not rotation(t, still).oscillating
