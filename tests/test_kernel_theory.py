"""Theory of the twisted state for any coupling kernel: box reduction, finite n
against the dense Jacobian and the CL, normal form against Galerkin and network simulations."""

from __future__ import annotations

import hashlib
import json
import math

import numpy as np
import pytest

import twistkit as tk
from twistkit.cli import main
from twistkit.errors import ParameterError
from twistkit.theory import analyse, normal_form, spectrum
from twistkit.theory import kernel_theory as kt
from twistkit.theory.table1 import PUBLISHED_TABLE1, QUANTITIES, _ours

CASES = [(1, 0.0), (2, 0.5), (3, -0.3)]


# ----------------------------------------------------------------------------- box
@pytest.mark.parametrize("kappa", [0.1, 0.3, 0.4, 0.5])
@pytest.mark.parametrize("q, sigma", CASES)
def test_box_reduces_to_chi1_chi2_and_section4(q, sigma, kappa):
    box = f"box:{kappa}"
    l = np.arange(0, 50)
    assert np.array_equal(kt.kernel_chi1(l, q, box), spectrum.chi1(l, q, kappa))
    assert np.array_equal(kt.kernel_chi2(l, q, box), spectrum.chi2(l, q, kappa))
    assert kt.kernel_critical_b1(q, box, sigma) == spectrum.critical_b1(q, kappa, sigma)
    assert np.array_equal(kt.kernel_finite_n_eigenvalues(100, q, box, sigma, 0.1),
                          spectrum.finite_n_eigenvalues(100, q, kappa, sigma, 0.1))
    a = kt.kernel_coefficients(q, box, sigma, 0.2).to_dict()
    b = normal_form.coefficients(q, kappa, sigma, 0.2).to_dict()
    for key, val in b.items():
        if key == "mu_max" and kappa == 0.5:
            # W_hat(m) = 0 for m != 0: sup_{j != q} mu_j is not attained; the kernel route's
            # tail bound (total variation 0) is exact, the box route's 1/(pi L) is not.
            assert a[key] <= val and a[key] == pytest.approx(-b["b1q"], abs=1e-15)
        elif isinstance(val, float):
            assert a[key] == pytest.approx(val, abs=1e-12), key
        else:
            assert a[key] == val, key


def test_box_reproduces_table1():
    count = 0
    for quantity in QUANTITIES:
        for (kappa, qlabel) in PUBLISHED_TABLE1[quantity]:
            for q in ([1, 2, 3, 4] if qlabel == "[4]" else [int(qlabel)]):
                box = f"box:{kappa}"
                nf = kt.kernel_coefficients(q, box, 0.0, 0.0)
                ours = {
                    "b1q/cos(sigma)": kt.kernel_chi1(q, q, box),
                    "(mu2q+b1q)/cos(sigma)": kt.kernel_chi1(2 * q, q, box),
                    "nuq/sin(sigma)": kt.kernel_chi2(q, q, box),
                    "nu2q/sin(sigma)": kt.kernel_chi2(2 * q, q, box),
                }.get(quantity)
                ours = getattr(nf, quantity) if ours is None else ours
                assert ours == pytest.approx(_ours(quantity, q, kappa), abs=1e-12)
                count += 1
    assert count > 50


def test_analyse_kernel_box_equals_analyse():
    a = kt.analyse_kernel(2, "box:0.4", math.pi / 3, 0.5, b1=0.25, n=1000)
    b = analyse(2, 0.4, math.pi / 3, 0.5, b1=0.25, n=1000)
    for key, val in b.items():
        if key in a and isinstance(val, float) and key != "mu_max":
            assert a[key] == pytest.approx(val, abs=1e-12), key
        elif key in a and key != "mu_max":
            assert a[key] == val, key


# ----------------------------------------------------------------------------- non-box
KERNELS = ["exp:0.2", "cos:0.8"]


@pytest.mark.parametrize("spec", KERNELS + ["power:0.5"])
@pytest.mark.parametrize("q, sigma", CASES)
def test_finite_n_spectrum_equals_dense_jacobian(spec, q, sigma):
    n = 48
    p = tk.Params(n=n, q=q, kappa=0.4, sigma=sigma, b1=0.05)
    prob = tk.ModelSpec(kernel=spec, backend="numpy").build(p)
    jac = prob.jacobian()
    lam = kt.kernel_finite_n_eigenvalues(n, q, spec, sigma, 0.05)
    k = np.arange(1, n + 1)
    for m in range(n):  # eigenpairs: J e_m = lam_m e_m
        e = np.exp(2j * np.pi * m * k / n)
        assert np.max(np.abs(jac @ e - lam[m] * e)) < 1e-12
    eig = np.linalg.eigvals(jac)
    dist = np.abs(eig[:, None] - lam[None, :])
    assert np.max(dist.min(axis=1)) < 1e-10 and np.max(dist.min(axis=0)) < 1e-10


@pytest.mark.parametrize("spec, rate", [("exp:0.2", 2.0), ("power:0.5", 2.5), ("box:0.3", 1.0)])
def test_cl_spectrum_is_the_limit_of_the_finite_n_spectrum(spec, rate):
    """``max_{m <= 4} |lambda_m(n) - lambda_m|``: a Riemann sum, O(n^-rate) (docstring)."""
    ns = [128, 256, 512, 1024, 2048]
    lam = kt.kernel_cl_eigenvalues(np.arange(1, 5), 2, spec, 0.5, 0.1)
    err = [np.max(np.abs(kt.kernel_finite_n_eigenvalues(n, 2, spec, 0.5, 0.1)[1:5] - lam))
           for n in ns]
    slope = -np.polyfit(np.log(ns), np.log(err), 1)[0]
    assert slope == pytest.approx(rate, abs=0.25)  # power:0.5: 2.30 at these n (pre-asymptotic)
    # the cos kernel is a trigonometric polynomial: the Riemann sums are exact
    lam = kt.kernel_cl_eigenvalues(np.arange(1, 5), 1, "cos:0.8", 0.5, 0.1)
    assert np.max(np.abs(kt.kernel_finite_n_eigenvalues(16, 1, "cos:0.8", 0.5, 0.1)[1:5]
                         - lam)) < 1e-14


@pytest.mark.parametrize("spec", KERNELS + ["power:0.5", "1 + 0.5*sin(2*pi*x)**2"])
@pytest.mark.parametrize("q, sigma", CASES)
def test_normal_form_agrees_with_galerkin(spec, q, sigma):
    nf = kt.kernel_coefficients(q, spec, sigma, 0.3)
    num = kt.kernel_numerical_normal_form(q, spec, sigma, 0.3)
    assert num.b1q == pytest.approx(nf.b1q, abs=1e-13)
    assert num.beta == pytest.approx(nf.beta, rel=1e-10, abs=1e-14)
    assert num.cm_c1 == pytest.approx(nf.c1, rel=1e-9, abs=1e-13)
    assert num.cm_c2 == pytest.approx(nf.c2, rel=1e-9, abs=1e-13)


def test_critical_gain_and_mode_against_brute_force():
    # exp:0.05, q = 2: the first mode to lose stability is l = 1, not q
    b, mode = kt.kernel_critical_b1(2, "exp:0.05", 0.0)
    l = np.arange(1, 20000)
    vals = kt.kernel_chi1(l, 2, "exp:0.05")
    assert mode == 1 and b == pytest.approx(vals.max(), abs=1e-15)
    fb, fmode = kt.kernel_finite_n_critical_b1(4096, 2, "exp:0.05", 0.0)
    assert fmode == 1 and fb == pytest.approx(b, abs=1e-5)


@pytest.mark.parametrize("spec, sigma, b3", [("exp:0.2", 0.0, 0.2), ("cos:0.8", 0.0, 0.4)])
def test_beta_against_network_simulations_near_onset(spec, sigma, b3):
    """``r^2`` against ``mu = b1 - b1c(n)`` of KM runs (n = 128): slope ``-1/beta`` within 1%."""
    q, n = 1, 128
    nf = kt.kernel_coefficients(q, spec, sigma, b3)
    assert nf.hypotheses_hold
    b1c, _ = kt.kernel_finite_n_critical_b1(n, q, spec, sigma)
    x = np.arange(1, n + 1) / n
    mus = np.array([-0.001, -0.002, -0.003, -0.004])
    r2 = []
    for mu in mus:
        p = tk.Params(n=n, q=q, kappa=0.4, sigma=sigma, b1=b1c + mu, b3=b3)
        t_end = 6 / abs(mu)  # 12 relaxation times 1/(2|mu|)
        res = tk.simulate(p, tk.RunSettings(t_end=t_end, save_every=t_end / 20),
                          tk.ModelSpec(kernel=spec),
                          v0=1.2 * math.sqrt(-mu / nf.beta) * np.cos(2 * np.pi * q * x))
        r = res.fit().r
        assert abs(r[-1] - r[-2]) < 1e-4 * r[-1]
        r2.append(r[-1] ** 2)
    slope = np.linalg.lstsq(np.c_[mus, mus**2], np.array(r2), rcond=None)[0][0]
    assert slope * nf.beta == pytest.approx(-1.0, abs=0.01)


# ----------------------------------------------------------------------------- CLI
def test_cli_theory_kernel(capsys, tmp_path):
    assert main(["theory", "--kernel", "exp:0.2", "--q", "1", "--sigma", "0.3", "--b3", "0.2",
                 "--n", "256", "--b1", "0.03", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    for key in ("critical_b1", "critical_mode", "finite_n_critical_b1", "beta",
                "beta_numerical", "bifurcation", "hopf_period", "predicted_r_finite_n"):
        assert key in d, key
    assert d["beta"] == pytest.approx(d["beta_numerical"], rel=1e-10)
    assert abs(d["finite_n_critical_b1"] - d["critical_b1"]) < 1e-4
    assert main(["theory", "--kernel", "box:0.4", "--q", "2", "--sigma", "pi/3", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["b1q"] == pytest.approx(analyse(2, 0.4, math.pi / 3, 0.0)["b1q"], abs=1e-15)
    f = tmp_path / "k.txt"
    np.savetxt(f, np.exp(-np.linspace(0, 0.5, 401) / 0.2))
    assert main(["theory", "--kernel-file", str(f), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["b1q"] == pytest.approx(kt.kernel_coefficients(1, "exp:0.2", 0, 0).b1q, abs=1e-5)
    for bad in (["--kernel", "cos:2"], ["--kernel", "x*y"], ["--kernel", "exp:0.2",
                                                            "--kernel-file", str(f)]):
        assert main(["theory", *bad]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "Traceback" not in err


def test_finite_n_theory_refuses_a_kernel_negative_at_its_nodes(capsys):
    """The dip of W near x = 0.3 is between the 4097 check points but is the node d = 3 of
    n = 10: the finite-n critical gain is not computed from a negative weight."""
    dip = "1 - 2*exp(-((x-0.3)*1e5)**2)"
    with pytest.raises(ParameterError, match="negative") as err:
        kt.kernel_finite_n_critical_b1(10, 1, dip, 0.0)
    assert err.value.name == "kernel"
    assert main(["theory", "--n", "10", "--kernel", dip]) == 2
    line = capsys.readouterr().err.strip().splitlines()
    assert len(line) == 1 and "error: --kernel:" in line[0] and "n = 10" in line[0]


@pytest.mark.parametrize("kernel", ["1e308", "1e200"])
def test_theory_of_an_overflowing_kernel_is_refused(kernel):
    with pytest.raises(ParameterError, match="too strong") as err:
        kt.analyse_kernel(1, kernel, 0.0, 0.0)
    assert err.value.name == "kernel"


def test_theory_of_a_kernel_file_reports_its_digest(tmp_path, capsys):
    f = tmp_path / "k.txt"
    np.savetxt(f, np.exp(-np.linspace(0, 0.5, 101) / 0.2))
    assert main(["theory", "--kernel-file", str(f), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["kernel_sha256"] == hashlib.sha256(f.read_bytes()).hexdigest()
