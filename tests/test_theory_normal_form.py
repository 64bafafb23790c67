"""Section 4: coefficients of eq. (16), prop:4a, eqs. (19), (23),
predictions, and the figures, checked against the Galerkin field (independent route)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twistkit.theory import (
    a1,
    a2,
    beta1sigma_half,
    beta1sigma_half_published,
    coefficients,
    field_coefficients,
    hopf_period,
    mu,
    numerical_normal_form,
    predicted_r,
)
from twistkit.theory.spectrum import chi1, chi2

NAMES = ("beta1", "beta2", "delta1", "delta2", "rho1", "rho2")


@pytest.mark.parametrize("q", [1, 2, 3, 4, 6])
@pytest.mark.parametrize("kappa", [0.13, 0.3, 0.4, 0.5])
def test_ifex_coefficients_match_galerkin_field(q, kappa):
    nf = coefficients(q, kappa, 0.0, 0.0)
    fc = field_coefficients(q, kappa)
    for name in NAMES:
        assert getattr(nf, name) == pytest.approx(fc[name], abs=1e-13)
        # the same coefficient read off another monomial of eq. (16)
        assert fc[name + "_alt"] == pytest.approx(fc[name], abs=1e-13)


def test_a1_a2_special_values():
    # a_2(q, 0) = -sin(2 pi q kappa)/(pi q): the window integral of cos(2 pi q y)
    for q in (1, 3):
        assert a2(q, 0, 0.3) == pytest.approx(-math.sin(2 * math.pi * q * 0.3) / (math.pi * q))
        assert a1(q, 0, 0.3) == 0.0
    # j -> q limit of the j != q branch is the j = q branch (continuity in real j)
    q, k = 2, 0.37

    def a1_generic(j):
        return (q * math.sin(2 * math.pi * j * k) * math.cos(2 * math.pi * q * k)
                - j * math.cos(2 * math.pi * j * k) * math.sin(2 * math.pi * q * k)) / (
                    math.pi * (q * q - j * j))

    assert a1_generic(q + 1e-6) == pytest.approx(a1(q, q, k), abs=1e-5)


@pytest.mark.parametrize("q,kappa,sigma", [(1, 0.4, math.pi / 3), (2, 0.3, 0.5), (3, 0.45, 0.0),
                                           (2, 0.4, -1.0), (4, 0.35, 1.2)])
def test_prop_4a_centre_manifold(q, kappa, sigma):
    nf = coefficients(q, kappa, sigma, 0.0)
    num = numerical_normal_form(q, kappa, sigma)
    assert nf.c1 == pytest.approx(num.cm_c1, abs=1e-13)
    assert nf.c2 == pytest.approx(num.cm_c2, abs=1e-13)
    if sigma == 0.0:
        assert nf.c1 == 0.0
        assert nf.c2 == pytest.approx(nf.rho1 / nf.mu2q)  # printed "-rho1/mu2q" is a typo
        assert nf.c2_published == nf.c2
    else:
        assert abs(nf.c2_published - num.cm_c2) > 1e-3  # the printed c2 (erratum)


def test_beta_bar_properties():
    for q in (1, 2, 3, 4):
        assert abs(coefficients(q, 0.5, 0.0, 0.0).beta1bar) < 1e-15
        for k in (0.2, 0.33, 0.41):
            nf = coefficients(q, k, 0.0, 0.7)
            assert nf.beta1sigma == pytest.approx(nf.beta1bar, abs=1e-15)
            assert nf.beta == pytest.approx(0.75 * 0.7 + nf.beta1bar)
            assert nf.bifurcation == "pitchfork"
        nf = coefficients(q, 0.4, 0.3, 0.7)
        assert nf.bifurcation == "hopf"
        assert nf.beta == pytest.approx(0.75 * 0.7 + nf.beta1sigma)


def test_kappa_half_closed_form_corrected():
    for s in np.linspace(-1.5, 1.5, 13):
        for q in (1, 2, 3, 4):
            got = coefficients(q, 0.5, float(s), 0.0).beta1sigma
            assert got == pytest.approx(beta1sigma_half(float(s)), abs=1e-14)
        if abs(s) > 1e-9:
            assert beta1sigma_half_published(float(s)) == pytest.approx(3 * beta1sigma_half(s))


def test_mu_2q_negative_and_printed_simplification():
    k = np.linspace(1e-3, 0.5, 400)
    for q in (1, 2, 3, 4):
        m = np.array([mu(2 * q, q, x, 0.0) for x in k])
        assert np.all(m < 0)
        printed = -k + np.sin(2 * np.pi * q * k) / (2 * np.pi * q)
        assert m[-1] == pytest.approx(printed[-1])  # equal at kappa = 1/2 only
        assert np.max(np.abs(m - printed)) > 1e-2


def test_table_quantities_identities():
    for q in (1, 2, 3, 4):
        nf = coefficients(q, 0.4, math.pi / 3, 0.0)
        assert nf.mu2q + nf.b1q == pytest.approx(chi1(2 * q, q, 0.4) * 0.5)
        assert nf.nuq == pytest.approx(chi2(q, q, 0.4) * math.sin(math.pi / 3))
        assert nf.nu2q == pytest.approx(-chi1(2 * q, q, 0.4) * math.sin(math.pi / 3))


def test_hypotheses():
    assert coefficients(2, 0.4, 0.0, 0.5).hypotheses_hold
    nf = coefficients(2, 0.1, 0.0, 0.5)  # mode 1 is already unstable at b1q
    assert not nf.hypotheses_hold and nf.mu_max > 0 and nf.mu_max_mode == 1
    nf = coefficients(1, 0.4, 0.0, 0.0)  # beta_0 = bar beta_1 < 0: subcritical
    assert nf.beta < 0 and not nf.supercritical and not nf.hypotheses_hold
    nf = coefficients(1, 0.4, 0.0, 1.0)
    assert nf.supercritical and nf.hypotheses_hold


def test_predicted_r_and_period():
    q, k, s, b3 = 2, 0.4, 0.0, 0.5
    nf = coefficients(q, k, s, b3)
    assert predicted_r(nf.b1q + 0.01, q, k, s, b3) == 0.0
    assert predicted_r(nf.b1q - 0.01, q, k, s, b3) == pytest.approx(math.sqrt(0.01 / nf.beta))
    assert predicted_r(0.5, q, k, s, b3, b1c=0.51) == pytest.approx(math.sqrt(0.01 / nf.beta))
    assert math.isnan(predicted_r(0.0, 1, 0.4, 0.0, 0.0))
    assert hopf_period(q, k, 0.0) == math.inf
    assert hopf_period(q, k, math.pi / 3) == pytest.approx(
        2 * math.pi / (chi2(q, q, k) * math.sin(math.pi / 3)))


def test_to_dict():
    d = coefficients(1, 0.4, 0.2, 0.1).to_dict()
    for key in ("b1q", "beta1", "beta2", "delta1", "delta2", "rho1", "rho2", "mu2q", "nuq",
                "nu2q", "c1", "c2", "beta1bar", "beta1sigma", "beta", "bifurcation",
                "supercritical", "hypotheses_hold"):
        assert key in d


def test_figures_return_figure_and_data():
    import matplotlib.figure

    from twistkit.viz.theory import fig_3a, fig_4b, fig_4c

    fig, ds = fig_3a(num=40)
    assert isinstance(fig, matplotlib.figure.Figure) and len(fig.axes) == 4
    assert ds["chi1"].shape == (4, 7, 40)
    assert float(ds["chi1"].sel(q=2, l=2).isel(kappa=-1)) == pytest.approx(0.5)
    fig, ds = fig_4b(num=40)
    assert ds["beta1bar"].shape == (4, 40) and abs(float(ds["beta1bar"][0, -1])) < 1e-14
    assert len(fig.axes[0].lines) >= 8  # 4 curves + 4 dashed kappa_q
    fig, ds = fig_4c(num=41)
    assert ds["beta1sigma"].dims == ("kappa", "q", "sigma")
    assert "git_commit" in ds.attrs
