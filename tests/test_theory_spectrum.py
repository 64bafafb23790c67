"""Section 3 (CL spectrum, prop:3a, prop:3b) and the exact finite-n spectrum."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from twistkit import KuramotoProblem, Params
from twistkit.errors import ParameterError
from twistkit.theory import (
    chi1,
    chi1_limit,
    chi2,
    cl_eigenvalues,
    critical_b1,
    finite_n_critical_b1,
    finite_n_eigenvalues,
    is_stable,
    kappa_q,
    sup_mode_eigen_real,
    varphi,
    zeta0,
)
from twistkit.theory.numerical import GalerkinCL

EPS = np.finfo(float).eps


def operator_eigenvalue_quad(l, q, kappa, sigma, b1):
    """lambda for exp(2 pi i l x) by quadrature of the operator L of section 3 at x = 0."""

    def part(f):
        return quad(f, -kappa, kappa, limit=400, epsabs=1e-14, epsrel=1e-13)[0]

    re = part(lambda s: math.cos(2 * math.pi * q * s + sigma) * (math.cos(2 * math.pi * l * s) - 1))
    im = part(lambda s: math.cos(2 * math.pi * q * s + sigma) * math.sin(2 * math.pi * l * s))
    return complex(re - b1, im)


@pytest.mark.parametrize("q", [1, 2, 3, 4])
@pytest.mark.parametrize("kappa", [0.05, 0.23, 0.4, 0.5])
def test_chi_match_operator_quadrature(q, kappa):
    sigma, b1 = 0.7, 0.3
    for l in [0, 1, q, 2 * q, 3 * q + 1, 11]:
        lam = cl_eigenvalues(l, q, kappa, sigma, b1)
        ref = operator_eigenvalue_quad(l, q, kappa, sigma, b1)
        assert abs(lam - ref) < 1e-12
        if l:
            assert lam == pytest.approx(
                chi1(l, q, kappa) * math.cos(sigma) - b1 - 1j * chi2(l, q, kappa) * math.sin(sigma)
            )
    assert cl_eigenvalues(0, q, kappa, sigma, b1) == -b1


def test_chi_printed_case_l_equals_q():
    for q in (1, 2, 3, 4):
        k = 0.37
        assert chi1(q, q, k) == pytest.approx(
            k + math.sin(4 * math.pi * q * k) / (4 * math.pi * q)
            - math.sin(2 * math.pi * q * k) / (math.pi * q), abs=1e-15)
        assert chi2(q, q, k) == pytest.approx(k - math.sin(4 * math.pi * q * k) / (4 * math.pi * q),
                                              abs=1e-15)


def test_cl_eigenvalues_match_galerkin_linear_part():
    for q, kappa, sigma in [(1, 0.4, 0.0), (2, 0.3, 1.0), (3, 0.45, -0.4)]:
        g = GalerkinCL(q, kappa, sigma, b1=0.2, truncation=12)
        for l in range(0, 13):
            assert abs(g.eigenvalue(l) - cl_eigenvalues(l, q, kappa, sigma, 0.2)) < 1e-14


def test_vectorised_and_limit():
    l = np.arange(1, 2001)
    v = chi1(l, 2, 0.3)
    assert v.shape == l.shape
    lim = chi1_limit(2, 0.3)
    tail = np.abs(v[l > 2] - lim)
    assert np.all(tail <= 1 / (math.pi * (l[l > 2] - 2)) + 1e-15)
    assert abs(v[-1] - lim) < 1e-3


def test_zeta0_machine_precision_and_unique():
    z = zeta0()
    assert z == pytest.approx(2.1391, abs=1e-4)
    g = lambda t: math.sin(t) * (2 - math.cos(t)) - t  # noqa: E731
    # correctly bracketed at the level of adjacent doubles
    lo, hi = np.nextafter(z, 0), np.nextafter(z, 4)
    assert abs(g(z)) <= max(abs(g(lo)), abs(g(hi))) + 4 * EPS
    assert abs(varphi(z) - 1) < 4 * EPS
    zz = np.linspace(1e-6, math.pi - 1e-6, 20001)
    s = np.sign(varphi(zz) - 1)
    assert np.count_nonzero(np.diff(s)) == 1


def test_prop_3a():
    for q in (1, 2, 3, 4):
        # (i)
        assert chi1(q, q, 0.5) == pytest.approx(0.5, abs=1e-15)
        others = chi1(np.array([l for l in range(1, 60) if l != q]), q, 0.5)
        assert np.max(np.abs(others)) < 1e-15
        assert np.max(np.abs(chi1(np.arange(1, 30), q, 1e-7))) < 1e-12
        # (ii)
        kq = kappa_q(q)
        assert kq == pytest.approx(zeta0() / (2 * math.pi * q))
        assert abs(chi1(q, q, kq)) < 1e-15
        below = np.linspace(1e-4, kq, 200)[:-1]
        above = np.linspace(kq, 0.5, 200)[1:-1]
        assert all(chi1(q, q, k) < 0 for k in below)
        assert all(chi1(q, q, k) > 0 for k in above)
        # (iii) small kappa: chi_1 ~ -(4/3) pi^2 l^2 kappa^3 < 0
        l = np.arange(1, 21)
        assert np.all(chi1(l, q, 1e-3) < 0)
        # (iv)
        l = np.arange(2 * q, 400)
        for k in np.linspace(1e-3, kq, 60):
            assert np.all(chi1(l, q, k) < chi1(q, q, k))


def test_prop_3b():
    k = np.linspace(1e-4, 0.5, 2000)
    for q in (1, 2, 3, 4):
        c2 = np.array([chi2(q, q, x) for x in k])
        assert np.all(c2 > 0)
        assert np.all(np.diff(c2) > 0)
        assert chi2(q, q, 0.5) == pytest.approx(0.5)
        assert abs(chi1(q, q, 1e-6)) < 1e-12


def test_critical_b1_brute_force_and_mode():
    for q, kappa, sigma in [(1, 0.4, 0.0), (2, 0.1, 0.0), (4, 0.1, 0.0), (3, 0.3, 1.0),
                            (2, 0.4, math.pi / 3), (1, 0.5, 0.2)]:
        b1c, mode = critical_b1(q, kappa, sigma)
        l = np.arange(1, 200001)
        vals = chi1(l, q, kappa) * math.cos(sigma)
        assert b1c == pytest.approx(vals.max(), abs=1e-15)
        assert mode == l[np.argmax(vals)]
    # the critical mode need not be q
    assert critical_b1(4, 0.1, 0.0)[1] == 5
    assert critical_b1(2, 0.1, 0.0)[1] == 1
    assert critical_b1(2, 0.4, 0.0)[1] == 2


def test_sup_excluding_q_bracket():
    val, mode, upper, big_l = sup_mode_eigen_real(1, 0.5, 0.0, exclude=1)
    # kappa = 1/2: every other chi_1 is 0, the supremum is the (unattained) limit 0
    assert val == pytest.approx(0.0, abs=1e-15)
    assert 0 <= upper <= 1 / (math.pi * (big_l - 1)) + 1e-15


def test_is_stable_cl():
    b1c, _ = critical_b1(2, 0.4, 0.0)
    assert is_stable(2, 0.4, 0.0, b1c + 1e-9)
    assert not is_stable(2, 0.4, 0.0, b1c - 1e-9)
    assert is_stable(1, 0.2, 0.0, 1e-3)  # b1c < 0: any b1 > 0
    assert not is_stable(1, 0.2, 0.0, 0.0)  # the phase-shift mode is neutral at b1 = 0
    with pytest.raises(ParameterError):
        is_stable(1, 0.2, 0.0, -1.0)


CASES = [(50, 1, 0.4, 0.0, 0.3), (101, 2, 0.3, 1.0, 0.1), (64, 3, 0.5, -0.5, 0.0),
         (200, 2, 0.4, math.pi / 3, 0.25), (37, 1, 0.17, 0.3, 0.6)]


@pytest.mark.parametrize("n,q,kappa,sigma,b1", CASES)
def test_finite_n_spectrum_equals_dense(n, q, kappa, sigma, b1):
    lam = finite_n_eigenvalues(n, q, kappa, sigma, b1)
    prob = KuramotoProblem(Params(n=n, q=q, kappa=kappa, sigma=sigma, b1=b1))
    jac = prob.jacobian()
    k = np.arange(1, n + 1)
    for m in range(n):
        e = np.exp(2j * np.pi * m * k / n)
        assert np.max(np.abs(jac @ e - lam[m] * e)) < 1e-12
    dense = np.linalg.eigvals(jac)
    dist = np.abs(dense[:, None] - lam[None, :])
    assert dist.min(axis=1).max() < 1e-12
    assert dist.min(axis=0).max() < 1e-12
    assert lam[0] == -b1


def test_finite_n_converges_to_cl_at_rate_one():
    for q, kappa, sigma in [(2, 0.4, 0.0), (1, 0.4, math.pi / 3), (3, 0.3, 0.0)]:
        b1c, mode = critical_b1(q, kappa, sigma)
        ns = np.array([200, 400, 1000, 2000, 4000, 10000])
        errs = []
        for n in ns:
            fb, fm = finite_n_critical_b1(int(n), q, kappa, sigma)
            assert fm == mode
            errs.append(abs(fb - b1c))
        errs = np.array(errs)
        rate = np.polyfit(np.log(ns), np.log(errs), 1)[0]
        assert -1.05 < rate < -0.95
        assert errs[-1] < 1e-4
    # finite-n stability uses the finite-n threshold
    fb, _ = finite_n_critical_b1(1000, 2, 0.4, 0.0)
    assert is_stable(2, 0.4, 0.0, fb + 1e-9, n=1000)
    assert not is_stable(2, 0.4, 0.0, fb - 1e-9, n=1000)


def test_bad_input():
    with pytest.raises(ParameterError):
        chi1(1, 0, 0.3)
    with pytest.raises(ParameterError):
        chi1(1, 1, 0.7)
    with pytest.raises(ParameterError):
        finite_n_eigenvalues(4, 2, 0.3, 0.0, 0.1)


@pytest.mark.parametrize("q,kappa", [(1, 0.4), (2, 0.3), (3, 0.5), (4, 0.05)])
def test_chi_of_one_mode_is_memoised_with_the_same_bits(q, kappa):
    """chi1/chi2 of a single mode go through a memoised scalar path: the bits of the
    formula evaluated on a 0-d array (the path before the memo), for Python and NumPy
    integers and 0-d arrays, and the vectorised values to rounding."""
    from twistkit.graphs.coupling_kernels import box_multiplier
    from twistkit.theory.spectrum import chi1, chi2

    ls = np.arange(0, 40)
    v1, v2 = chi1(ls, q, kappa), chi2(ls, q, kappa)
    for i, l in enumerate(ls):
        l0 = np.asarray(l)
        want1 = float(0.5 * (box_multiplier(l0 - q, kappa) + box_multiplier(l0 + q, kappa))
                      - box_multiplier(q, kappa))
        want2 = float(0.5 * (box_multiplier(l0 - q, kappa) - box_multiplier(l0 + q, kappa)))
        for one in (int(l), np.int64(l), np.asarray(l)):
            a, b = chi1(one, q, kappa), chi2(one, q, kappa)
            assert type(a) is float and type(b) is float
            assert a == want1 and b == want2
        assert a == pytest.approx(v1[i], rel=1e-14, abs=1e-16)
        assert b == pytest.approx(v2[i], rel=1e-14, abs=1e-16)
