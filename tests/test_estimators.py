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
    """Errata evidence: eq. (28) as printed (cos 2 pi k/n) returns ~0 for a mode-q state."""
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


def _whole_array_fit(u, q, offset=1):
    """The fit's formulas on the whole array at once (the form before row blocks)."""
    n = u.shape[-1]
    th = 2 * np.pi * q * np.arange(offset, n + offset) / n
    v = u - th
    om = v.mean(axis=-1)
    c = (v * np.cos(th)).mean(axis=-1)
    s = (v * np.sin(th)).mean(axis=-1)
    spread = np.max(np.abs(v - v.mean(axis=-1, keepdims=True)), axis=-1)
    return om, c, s, spread


@pytest.mark.parametrize("block", [1, 7, 1 << 16])
@pytest.mark.parametrize("shape", [(37, 300), (3, 5, 64), (1000,)])
def test_leading_term_row_blocks_give_the_whole_array_bits(monkeypatch, block, shape):
    """The fit runs over row blocks: every field has the bits of the formulas applied to the
    whole array, whatever the block size, and ``spread`` is ``max_k |v_k - mean v|``."""
    import twistkit.estimators as est

    monkeypatch.setattr(est, "_FIT_BLOCK", block)
    rng = np.random.default_rng(3)
    n = shape[-1]
    th = 2 * np.pi * 2 * np.arange(1, n + 1) / n
    u = th + 0.05 * rng.standard_normal(shape) + 40.0 * rng.random(shape[:-1] + (1,))
    fit = leading_term(u, 2)
    om, c, s, spread = _whole_array_fit(u, 2)
    for got, want in ((fit.Omega_t, om), (fit.c, c), (fit.s, s), (fit.spread, spread)):
        assert np.shape(got) == shape[:-1]
        assert np.array_equal(got, want)
    assert np.array_equal(fit.r, 2 * np.hypot(c, s))
    if len(shape) == 1:  # one snapshot: numbers, as before
        assert isinstance(fit.Omega_t, np.floating) and isinstance(fit.spread, np.floating)


def test_leading_term_spread_of_a_shifted_twisted_state_is_zero_and_sup_norm():
    n, q = 400, 3
    th = 2 * np.pi * q * np.arange(1, n + 1) / n
    assert leading_term(th + 1.25, q).spread == pytest.approx(0.0, abs=1e-12)
    bump = np.zeros(n)
    bump[17] = 0.3
    # one node off by 0.3: the mean moves by 0.3/n, the spread is 0.3 (1 - 1/n)
    assert leading_term(th + 1.25 + bump, q).spread == pytest.approx(0.3 * (1 - 1 / n),
                                                                     rel=1e-12)
