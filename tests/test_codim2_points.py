"""Bautin, Hopf-Hopf, zero-Hopf and Bogdanov-Takens points on the twisted state's Hopf
curves (continuation.codim2, continuation.curves), each against an independent route."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.optimize as sopt

import twistkit as tk
from twistkit.continuation import ContinuationOptions, PseudoArclength, continuation
from twistkit.continuation.codim2 import cubic_coefficient, hopf_coefficient
from twistkit.continuation.curves import CurveOptions, EventCurves, curve_continuation
from twistkit.continuation.twisted import twisted_spectrum
from twistkit.theory import normal_form as nf
from twistkit.theory import spectrum as sp

OPTS = ContinuationOptions(start=0.0, stop=0.6)


def _cl(**kw) -> tk.ContinuumProblem:
    return tk.ContinuumProblem(tk.Params(**(dict(q=1, kappa=0.4) | kw)), modes=32)


def _beta_zero(name: str, lo: float, hi: float, **fixed) -> float:
    def beta(v: float) -> float:
        p = dict(q=1, kappa=0.4, sigma=0.0, b3=0.0) | fixed | {name: v}
        return nf.coefficients(p["q"], p["kappa"], p["sigma"], p["b3"]).beta
    return float(sopt.brentq(beta, lo, hi, xtol=1e-15))


@pytest.mark.parametrize("b3", [0.0, 0.5, 1.0])
def test_hopf_coefficient_at_sigma_zero_is_four_times_the_pitchfork_coefficient(b3):
    prob = _cl(b3=b3)
    b1c = sp.critical_b1(1, 0.4, 0.0)[0]
    assert abs(hopf_coefficient(prob, 1, b1c).real / 4 - cubic_coefficient(prob, 1, b1c)) \
        < 1e-8


@pytest.mark.parametrize("sigma, b3", [(0.1, 0.0), (0.3, 0.5), (0.6, 1.0)])
def test_hopf_coefficient_is_the_closed_form_beta(sigma, b3):
    prob = _cl(sigma=sigma, b3=b3)
    c = nf.coefficients(1, 0.4, sigma, b3)
    assert abs(-hopf_coefficient(prob, 1, c.b1q).real / 4 - c.beta) < 1e-9


@pytest.fixture(scope="module")
def hopf_b3():
    """The Hopf curve in b3 at sigma = 0.3 (CL) with its Bautin point and fold curve."""
    return curve_continuation(_cl(sigma=0.3), EventCurves(), OPTS,
                              CurveOptions("hopf", "b3", 0.0, 1.0))


def test_bautin_point_in_b3_is_the_zero_of_the_closed_form_beta(hopf_b3):
    res = hopf_b3
    (pt,) = [p for p in res.codim2 if p.kind == "bautin"]
    assert abs(pt.value2 - _beta_zero("b3", 0.0, 2.0, sigma=0.3)) < 1e-9
    assert abs(pt.value - nf.coefficients(1, 0.4, 0.3, 0.0).b1q) < 1e-12 and pt.modes == [1]


def test_bautin_point_in_sigma_is_the_zero_of_the_closed_form_beta():
    res = curve_continuation(_cl(sigma=0.05, b3=0.3), EventCurves(), OPTS,
                             CurveOptions("hopf", "sigma", 0.05, 0.6, folds=False))
    (pt,) = [p for p in res.codim2 if p.kind == "bautin"]
    assert abs(pt.value2 - _beta_zero("sigma", 0.05, 0.6, b3=0.3)) < 1e-9
    assert abs(pt.value - sp.b1q(1, 0.4, pt.value2)) < 1e-10


def _criticality(prob) -> tuple[float, bool]:
    """The side of the Hopf point the oscillating branch starts on (its first points' b1
    minus the event's) and whether it starts stable."""
    res = continuation(prob, PseudoArclength(), OPTS)
    ev = [e for e in res.events if e.kind == "hopf"][0]
    br = res.branches[1]
    assert br.kind == "oscillating"
    return float(br.values[2] - ev.value), bool(br.stable[2])


def test_bautin_separates_super_and_subcritical_one_parameter_runs(hopf_b3):
    """Supercritical (b3 above the point): the rotating waves exist below the Hopf gain and
    are stable; subcritical: above it, unstable."""
    res = hopf_b3
    (pt,) = [p for p in res.codim2 if p.kind == "bautin"]
    side, stable = _criticality(_cl(sigma=0.3, b3=pt.value2 + 0.1))
    assert side < 0 and stable
    side, stable = _criticality(_cl(sigma=0.3, b3=pt.value2 - 0.1))
    assert side > 0 and not stable


def test_fold_curve_from_the_bautin_point_passes_the_cusp_and_meets_the_one_parameter_fold(
        hopf_b3):
    """sigma = 0.3: the fold born at the Bautin point lies on its supercritical side (b3
    above it, where the quintic term turns the small rotating waves back), meets the
    large-amplitude fold at a cusp and follows that one down to b3 = 0."""
    res = hopf_b3
    (pt,) = [p for p in res.codim2 if p.kind == "bautin"]
    (cv,) = [c for c in res.curves if c.kind == "fold"]
    assert cv.values[0] == pt.value and cv.values2[0] == pt.value2
    assert np.all(cv.values2[1:4] > pt.value2) and cv.values2[-1] == 0.0
    one = continuation(_cl(sigma=0.3), PseudoArclength(), OPTS)
    (fold,) = [e.value for e in one.events if e.kind == "fold"]
    assert abs(cv.values[-1] - fold) < 1e-8
    (cusp,) = [p for p in res.codim2 if p.kind == "cusp"]
    assert cusp.curve == res.curves.index(cv) and cusp.value2 == pytest.approx(0.2153, abs=1e-3)
    assert any("bautin" in m for m in res.messages)


def test_cusp_is_where_the_two_folds_of_the_one_parameter_runs_merge(hopf_b3):
    """Below the cusp's b3 the rotating waves fold twice (the fold curve's two points at that
    b3 are the two folds of the one-parameter run), above it not at all; the cusp is the
    same from the Bautin point's fold curve and from a fold curve started below it."""
    start = curve_continuation(_cl(sigma=0.3, b3=0.2), EventCurves(), OPTS,
                               CurveOptions("fold", "b3", 0.2, 0.3, at2=(0.205,)))
    (cusp,) = start.codim2
    assert cusp.kind == "cusp"
    below = continuation(_cl(sigma=0.3, b3=0.205), PseudoArclength(), OPTS)
    folds = sorted(e.value for e in below.events if e.kind == "fold")
    got = sorted(p.value for p in start.points2)
    assert len(folds) == 2 and np.max(np.abs(np.subtract(got, folds))) < 1e-8
    above = continuation(_cl(sigma=0.3, b3=cusp.value2 + 1e-3), PseudoArclength(), OPTS)
    assert not [e for e in above.events if e.kind == "fold"]
    (other,) = [p for p in hopf_b3.codim2 if p.kind == "cusp"]
    assert abs(other.value2 - cusp.value2) < 1e-9 and abs(other.value - cusp.value) < 1e-9


def test_hopf_hopf_point_is_the_crossing_of_the_exact_eigenvalues():
    """Re lambda_l = chi_1(l, q) cos(sigma) - b1: the corner is at the kappa where chi_1 of the
    two modes cross, for every sigma, with b1 = chi_1 cos(sigma); both modes oscillate."""
    sigma = 0.3
    prob = tk.ContinuumProblem(tk.Params(q=3, kappa=0.158, sigma=sigma), modes=64)
    res = curve_continuation(prob, EventCurves(), OPTS,
                             CurveOptions("hopf", "kappa", 0.158, 0.148))
    (pt,) = res.codim2
    assert pt.kind == "hopf-hopf" and pt.modes == [3, 4]
    ref = sopt.brentq(lambda k: sp.chi1(3, 3, k) - sp.chi1(4, 3, k), 0.148, 0.158, xtol=1e-15)
    assert abs(pt.value2 - ref) < 1e-10
    assert abs(pt.value - sp.chi1(3, 3, ref) * math.cos(sigma)) < 1e-10
    assert min(abs(sp.chi2(m, 3, ref)) for m in (3, 4)) > 1e-3  # two pairs, not zero-Hopf


@pytest.mark.parametrize("n, q, kappa", [(12, 1, 0.4), (20, 2, 0.3), (9, 1, 0.5)])
def test_no_corner_on_hopf_curves_in_sigma_because_re_lambda_scales_with_cos_sigma(n, q, kappa):
    """The real parts of the twisted state's eigenvalues are cos(sigma) times their values at
    sigma = 0 (the neighbour sets are symmetric), so the order of the modes never changes
    along a curve in sigma: no mode-interaction, Hopf-Hopf or zero-Hopf point there."""
    def lam(sigma: float) -> np.ndarray:
        prob = tk.KuramotoProblem(tk.Params(n=n, q=q, kappa=kappa, sigma=sigma),
                                  backend="numpy")
        return twisted_spectrum(prob, "b1", 0.0)[0]
    base = lam(0.0).real
    for sigma in np.linspace(-1.4, 1.4, 15):
        assert np.max(np.abs(lam(float(sigma)).real - math.cos(sigma) * base)) < 1e-12
    prob = tk.KuramotoProblem(tk.Params(n=n, q=q, kappa=kappa, sigma=0.05), backend="numpy")
    res = curve_continuation(prob, EventCurves(), OPTS, CurveOptions("hopf", "sigma", 0.05, 0.9))
    corners = ("mode-interaction", "hopf-hopf", "zero-hopf")
    assert res.curves[0].values2[-1] == 0.9
    assert not [p for p in res.codim2 if p.kind in corners]


def test_hopf_frequency_vanishes_only_at_sigma_zero_where_the_double_zero_is_semisimple():
    """omega = -chi_2 sin(sigma): along a Hopf curve through sigma = 0 it changes sign there,
    where the modes +-l give two independent null vectors (no Jordan block): no
    Bogdanov-Takens point, a note instead."""
    res = curve_continuation(_cl(sigma=0.3, b3=1.0), EventCurves(), OPTS,
                             CurveOptions("hopf", "sigma", 0.3, -0.3))
    assert not [p for p in res.codim2 if p.kind == "bogdanov-takens"]
    (note,) = [m for m in res.messages if "Bogdanov-Takens" in m]
    assert "sigma = 0 " in note and "2 null vectors" in note
    for sigma in (-0.3, -0.1, 0.1, 0.3):  # the sign of omega is that of -sin(sigma)
        lam, modes = twisted_spectrum(_cl(sigma=sigma), "b1", 0.0)
        assert np.sign(lam[list(modes).index(1)].imag) == -np.sign(sigma)


def test_bautin_point_of_the_network_separates_its_one_parameter_criticality():
    """The ring (n = 20) has no closed form: its Bautin point is checked by one-parameter
    runs on either side (subcritical below it, supercritical above)."""
    def km(b3: float) -> tk.KuramotoProblem:
        return tk.KuramotoProblem(tk.Params(n=20, q=1, kappa=0.4, sigma=0.3, b3=b3),
                                  backend="numpy")
    res = curve_continuation(km(0.1), EventCurves(), OPTS,
                             CurveOptions("hopf", "b3", 0.1, 0.2, folds=False))
    assert [c.kind for c in res.curves] == ["hopf"]
    (pt,) = [p for p in res.codim2 if p.kind == "bautin"]
    assert 0.1 < pt.value2 < 0.2
    side, stable = _criticality(km(pt.value2 - 0.05))
    assert side > 0 and not stable
    side, stable = _criticality(km(pt.value2 + 0.05))
    assert side < 0 and stable


@pytest.mark.parametrize("prob, curve", [
    (tk.KuramotoProblem(tk.Params(n=40, q=1, kappa=0.4), backend="numpy"),
     CurveOptions("fold", "b3", 0.0, 0.5)),
    (_cl(), CurveOptions("fold", "kappa", 0.4, 0.25)),
])
def test_no_bogdanov_takens_or_zero_hopf_on_fold_curves(prob, curve):
    """On the fold curves of the modulated branch every eigenvalue but the fold's and the
    (pinned) translation's stays in the left half-plane: the test function of
    Bogdanov-Takens and zero-Hopf points keeps its sign (below -0.05) over the range."""
    from twistkit.continuation.codim2 import fold_other_eigenvalue
    from twistkit.continuation.crossing import ModelFamily
    from twistkit.continuation.locate import FoldSystem

    res = curve_continuation(prob, EventCurves(), OPTS, curve)
    (cv,) = res.curves
    assert cv.values2[-1] == curve.stop2
    assert not [p for p in res.codim2 if p.kind in ("bogdanov-takens", "zero-hopf")]
    system = FoldSystem(ModelFamily(prob, curve.param2, 1, "node"), np.ones(prob.n + 1),
                        np.ones(prob.n + 1), curve.start2)
    psi = [fold_other_eigenvalue(system, np.concatenate([v, [0.0, b1, p2]])).real
           for v, b1, p2 in zip(cv.states, cv.values, cv.values2, strict=True)]
    assert max(psi) < -0.05


def test_the_map_marks_and_labels_the_bautin_point_and_the_cusp():
    import matplotlib

    matplotlib.use("Agg")
    from twistkit.continuation.maps import MapOptions, stability_map
    from twistkit.viz.maps import plot_map

    smap = stability_map(_cl(sigma=0.3), MapOptions(("b1", 0.0, 0.5), ("b3", 0.0, 1.0),
                                                    resolution=11))
    points = {p.kind: p for p in smap.curves.codim2}
    assert sorted(points) == ["bautin", "cusp"]
    assert abs(points["bautin"].value2 - _beta_zero("b3", 0.0, 2.0, sigma=0.3)) < 1e-9
    fig = plot_map(smap)
    labels = {t.get_text(): t.xy for t in fig.axes[0].texts}
    assert labels["GH"] == (points["bautin"].value, points["bautin"].value2)
    assert labels["CP"] == (points["cusp"].value, points["cusp"].value2)


@pytest.mark.parametrize("n, reflected", [(40, False), (40, True), (240, True)])
def test_fold_test_function_from_the_rightmost_symmetric_eigenpairs_is_the_full_ones(
        monkeypatch, n, reflected):
    """On the KM ring at sigma = 0 the Jacobian is symmetric, and commutes with the
    reflection under which the state is odd: the few rightmost eigenpairs (of the whole
    Jacobian, or of its even and odd parts; every eigenpair up to 200 nodes, a few above)
    give the same Bogdanov-Takens/zero-Hopf test function as every eigenpair of the
    general eigensolver."""
    from twistkit.continuation import codim2
    from twistkit.continuation.crossing import ModelFamily
    from twistkit.continuation.locate import FoldSystem

    prob = tk.KuramotoProblem(tk.Params(n=n, q=1, kappa=0.4), backend="numpy")
    res = curve_continuation(prob, EventCurves(), OPTS, CurveOptions("fold", "b3", 0.0, 0.3))
    (cv,) = res.curves
    family = ModelFamily(prob, "b3", 1, "node")
    system = FoldSystem(family, np.ones(prob.n + 1), np.ones(prob.n + 1), 0.0,
                        reflection=family.reflection if reflected else None)
    zs = [np.concatenate([v, [0.0, b1, p2]])
          for v, b1, p2 in list(zip(cv.states, cv.values, cv.values2, strict=True))[::4]]
    if reflected:  # the states are odd under the reflection: the split is taken
        assert all(family.reflection(z[:n]) is not None for z in zs)
    few = [codim2.fold_other_eigenvalue(system, z) for z in zs]
    monkeypatch.setattr(codim2, "SYMMETRIC_RIGHTMOST", 10**9)  # every eigenpair
    full = [codim2.fold_other_eigenvalue(system, z) for z in zs]
    assert len(zs) >= 3
    assert np.allclose(np.real(few), np.real(full), atol=1e-10)
    assert np.max(np.abs(np.imag(full))) < 1e-12
