"""Linear theory of heterogeneity, noise, delay and partial control, each by a second route."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

import twistkit as tk
from _ode import ode
from twistkit.errors import ParameterError
from twistkit.theory import robustness as R
from twistkit.theory.spectrum import finite_n_critical_b1


def _match(a, b) -> float:
    """Largest distance of the best one-to-one matching of two eigenvalue sets."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    c = np.abs(a[:, None] - b[None, :])
    i, j = linear_sum_assignment(c)
    return float(c[i, j].max())


CASES = [
    tk.Params(n=24, q=2, kappa=0.2, sigma=0.4, b1=0.3),
    tk.Params(n=30, q=1, kappa=0.4, sigma=0.0, b1=0.5),
    tk.Params(n=16, q=3, kappa=0.5, sigma=-0.7, b1=0.4),  # complete graph
]


# ------------------------------------------------------------------ spectrum plumbing
@pytest.mark.parametrize("p", CASES)
def test_jacobian_row_matches_dense_jacobian_and_spectrum(p):
    prob = tk.KuramotoProblem(p)
    row = R.jacobian_row(p)
    dense = R.partial_control_jacobian(row, np.ones(p.n, bool), p.b1)
    assert np.abs(dense - prob.jacobian()).max() < 1e-15
    lam = R.twisted_spectrum(p)
    assert np.abs(p.n * np.fft.ifft(row) - p.b1 - lam).max() < 1e-14
    assert _match(np.linalg.eigvals(dense), lam) < 1e-12


# ------------------------------------------------------------------ heterogeneity
@pytest.mark.parametrize("p", CASES)
def test_linear_response_equals_dense_solve(p):
    dw = R.frequency_offsets(p.n, 0.01, "gaussian", seed=3)
    assert abs(dw.mean()) > 1e-4  # the zero mode is exercised
    v = R.linear_response(R.twisted_spectrum(p), dw)
    v_dense = np.linalg.solve(tk.KuramotoProblem(p).jacobian(), -dw)
    assert np.abs(v - v_dense).max() < 1e-12 * np.abs(v_dense).max()
    assert math.isclose(v.mean(), dw.mean() / p.b1, rel_tol=1e-10)


def test_linear_response_without_feedback():
    p = tk.Params(n=20, q=1, kappa=0.25, sigma=0.2, b1=0.0)
    dw = R.frequency_offsets(20, 0.1, "uniform", seed=1)
    lam = R.twisted_spectrum(p)
    with pytest.raises(ParameterError, match="b1"):
        R.linear_response(lam, dw)
    dw0 = dw - dw.mean()
    v = R.linear_response(lam, dw0)
    v_ls = np.linalg.lstsq(tk.KuramotoProblem(p).jacobian(), -dw0, rcond=None)[0]
    assert np.abs(v - (v_ls - v_ls.mean())).max() < 1e-12
    with pytest.raises(ParameterError, match="omegas"):
        R.linear_response(lam, dw[:-1])


def test_linear_response_matches_simulated_equilibrium():
    """Small spread: the simulated steady rms deviation is the linear one within 2 %."""
    p = tk.Params(n=1000, q=1, kappa=0.3, sigma=0.3, b1=0.5)
    prob = tk.KuramotoProblem(p)
    dw = R.frequency_offsets(p.n, 1e-3, "gaussian", seed=5)
    rhs = lambda t, v: prob.rhs(t, v) + dw  # noqa: E731
    sol = ode(rhs, np.zeros(p.n), np.array([0.0, 80.0]), rtol=1e-8, atol=1e-12)
    assert sol.success
    v_sim = sol.y[-1]
    rms_sim = float(np.sqrt(np.mean(v_sim**2)))
    rms_lin = R.response_rms(R.twisted_spectrum(p), dw)
    assert abs(rms_sim / rms_lin - 1) < 0.02
    # and the state is the linear response itself, up to the quadratic correction
    v_lin = R.linear_response(R.twisted_spectrum(p), dw)
    assert np.abs(v_sim - v_lin).max() < 0.02 * np.abs(v_lin).max()


def test_expected_response_msd_equals_dense_trace():
    p = CASES[0]
    lam = R.twisted_spectrum(p)
    jinv = np.linalg.inv(tk.KuramotoProblem(p).jacobian())
    var, mean = 0.04, 0.1
    dense = var * np.trace(jinv @ jinv.T) / p.n + mean**2 * np.mean(jinv.sum(axis=1) ** 2)
    assert math.isclose(R.expected_response_msd(lam, var, mean), dense, rel_tol=1e-10)
    assert R.offset_variance(0.2, "uniform") == pytest.approx(0.04 / 3)
    assert R.offset_variance(0.2, "lorentzian") == math.inf


def test_heterogeneity_margin():
    p = CASES[1]
    a = R.twisted_spectrum(p, b1=0.0)
    dw = R.frequency_offsets(p.n, 0.05, seed=2)
    r = 0.02
    m = R.heterogeneity_margin(a, dw, r)
    assert m.b1_stable == pytest.approx(max(finite_n_critical_b1(30, 1, 0.4, 0.0)[0], 0.0))
    assert m.b1_stable < m.b1_required <= m.b1_bound
    assert R.response_rms(a - m.b1_required, dw) == pytest.approx(r, rel=1e-9)
    assert R.response_rms(a - 0.99 * m.b1_required, dw) > r
    assert R.response_rms(a - m.b1_bound, dw) <= r


@pytest.mark.parametrize("dist", R.OMEGA_DISTRIBUTIONS)
def test_frequency_offsets_reproducible(dist):
    x = R.frequency_offsets(100, 0.5, dist, seed=7)
    assert np.array_equal(x, R.frequency_offsets(100, 0.5, dist, seed=7))
    assert not np.array_equal(x, R.frequency_offsets(100, 0.5, dist, seed=8))
    if dist == "uniform":
        assert np.all(np.abs(x) <= 0.5)


@pytest.mark.parametrize("bad", [dict(spread=-1.0), dict(dist="cauchy"), dict(seed=-1)])
def test_frequency_offsets_bad_input(bad):
    kw = dict(n=10, spread=0.1, dist="gaussian", seed=0) | bad
    with pytest.raises(ParameterError):
        R.frequency_offsets(**kw)


# ------------------------------------------------------------------ noise
@pytest.mark.parametrize("p", CASES)
def test_noise_msd_equals_lyapunov(p):
    prob = tk.KuramotoProblem(p)
    got = R.noise_msd(R.twisted_spectrum(p), 0.02)
    assert math.isclose(got, R.lyapunov_msd(prob.jacobian(), 0.02), rel_tol=1e-10)


def test_noise_msd_unstable_is_inf_and_cl_limit():
    p = tk.Params(n=30, q=1, kappa=0.4, b1=0.05)  # b1 < b1c
    assert R.noise_msd(R.twisted_spectrum(p), 0.1) == math.inf
    q, kappa, sigma, b1, D = 2, 0.3, 0.5, 0.4, 0.01
    lim = R.noise_msd_cl(q, kappa, sigma, b1, D)
    errs = []
    for n in (1000, 4000, 16000, 64000):
        lam = R.twisted_spectrum(tk.Params(n=n, q=q, kappa=kappa, sigma=sigma, b1=b1))
        errs.append(abs(R.noise_msd(lam, D) / lim - 1))
    assert errs[-1] < 2e-3
    assert all(e2 < 0.5 * e1 for e1, e2 in zip(errs, errs[1:], strict=False))


# ------------------------------------------------------------------ delay
def test_delay_roots_solve_the_characteristic_equation():
    p = CASES[0]
    a = R.twisted_spectrum(p, b1=0.0)
    b1, tau = 0.3, 1.7
    lam = R.delay_roots(a, b1, tau, branches=4)
    res = lam - a[None, :] + b1 * np.exp(-lam * tau)
    assert np.abs(res).max() < 1e-12
    # the principal branch (row 4) carries the rightmost root of every mode
    assert np.all(lam[4].real >= lam.real.max(axis=0) - 1e-14)


def test_scalar_rotation_mode_critical_delay():
    th = R.critical_delay(np.zeros(1, complex), 2.0)
    assert th.tau_c == pytest.approx(math.pi / 4, rel=1e-14)
    assert th.omega_c == pytest.approx(2.0, rel=1e-14)
    assert R.critical_delay(np.array([-3.0 + 0j]), 2.0).tau_c is None  # b1 < |a|
    assert R.critical_delay(np.array([0.5 + 0j]), 0.3).tau_c == 0.0  # unstable at tau = 0


@pytest.mark.parametrize("p", CASES)
def test_critical_delay_is_the_first_crossing(p):
    a = R.twisted_spectrum(p, b1=0.0)
    th = R.critical_delay(a, p.b1)
    assert th.stable_without_delay and 0 < th.tau_c <= math.pi / (2 * p.b1) * (1 + 1e-12)
    # Lambert W abscissa changes sign at tau_c and is negative on a grid below it
    assert R.delay_abscissa(a, p.b1, 0.999 * th.tau_c) < 0 < R.delay_abscissa(
        a, p.b1, 1.001 * th.tau_c)
    taus = np.linspace(0.01, 0.99, 40) * th.tau_c
    assert all(R.delay_abscissa(a, p.b1, t) < 0 for t in taus)
    roots = R.delay_roots(a, p.b1, th.tau_c)
    k = np.unravel_index(np.argmax(roots.real), roots.shape)
    assert abs(roots[k].real) < 1e-10
    assert abs(abs(roots[k].imag) - th.omega_c) < 1e-9


@pytest.mark.parametrize("p", [tk.Params(n=12, q=1, kappa=0.25, sigma=0.4, b1=0.3),
                               tk.Params(n=14, q=2, kappa=0.3, sigma=0.0, b1=0.6)])
def test_delay_roots_match_pseudospectral_generator(p):
    """Independent route: Chebyshev collocation of the dense n-node DDE (BMV 2005)."""
    row = R.jacobian_row(p)
    A = R.partial_control_jacobian(row, np.zeros(p.n, bool), 0.0)
    a = R.twisted_spectrum(p, b1=0.0)
    th = R.critical_delay(a, p.b1)
    for tau in (0.5 * th.tau_c, th.tau_c, 1.3 * th.tau_c):
        ev = R.dde_generator_eigenvalues(A, -p.b1 * np.eye(p.n), tau, N=24)
        ev = ev[np.argsort(-ev.real)][: 2 * p.n]
        lw = R.delay_roots(a, p.b1, tau).ravel()
        lw = lw[np.argsort(-lw.real)][: 2 * p.n]
        # the rightmost roots agree (compare the n rightmost of each against the other set)
        top = ev[: p.n]
        d = np.abs(top[:, None] - lw[None, :]).min(axis=1)
        assert d.max() < 1e-8
        assert abs(ev.real.max() - lw.real.max()) < 1e-10


def test_delay_stability_chart():
    p = CASES[1]
    a = R.twisted_spectrum(p, b1=0.0)
    b1s = np.array([0.05, 0.3, 0.6, 1.0])
    taus = np.linspace(0.0, 4.0, 9)
    chart = R.delay_stability_chart(a, b1s, taus)
    assert chart.abscissa.shape == (4, 9)
    assert chart.tau_c[0] == 0.0  # b1 below b1c: unstable without delay
    for i, b in enumerate(b1s[1:], start=1):
        below = taus < chart.tau_c[i]
        assert np.all(chart.stable[i][below]) and not np.any(chart.stable[i][taus > chart.tau_c[i]])
        assert chart.tau_c[i] == pytest.approx(R.critical_delay(a, b).tau_c)
    ds = chart.to_xarray()
    assert ds["abscissa"].dims == ("b1", "delay")


# ------------------------------------------------------------------ partial control
@pytest.mark.parametrize("spec", ["all", "every:2", "every:3", "every:4", "every:6"])
@pytest.mark.parametrize("p", CASES[:2])
def test_partial_structured_equals_dense(spec, p):
    mask = R.control_mask(spec, p.n)
    row = R.jacobian_row(p)
    for b1 in (0.0, 0.37, 5.0):
        fast = R.partial_control_eigenvalues(row, mask, b1)
        dense = np.linalg.eigvals(R.partial_control_jacobian(row, mask, b1))
        assert _match(fast, dense) < 1e-8
    pin = R.pinned_eigenvalues(row, mask)
    free = ~mask
    pin_dense = np.linalg.eigvals(R.partial_control_jacobian(row, mask, 0.0)[np.ix_(free, free)])
    if pin.size:
        assert _match(pin, pin_dense) < 1e-8


def test_partial_all_nodes_is_the_full_critical_b1():
    p = tk.Params(n=30, q=1, kappa=0.4, sigma=0.3)
    res = R.partial_control(R.jacobian_row(p), R.control_mask("all", 30))
    assert res.method == "block-circulant m=1" and res.stabilisable
    assert res.critical_b1 == pytest.approx(finite_n_critical_b1(30, 1, 0.4, 0.3)[0], abs=1e-11)
    assert res.pinned_abscissa == -math.inf


@pytest.mark.parametrize("spec", ["every:2", "every:3", "every:5"])
def test_partial_critical_b1_structured_equals_dense(spec):
    p = tk.Params(n=60, q=1, kappa=0.4, sigma=0.3)  # unstable without feedback (b1c > 0)
    row = R.jacobian_row(p)
    mask = R.control_mask(spec, 60)
    fast = R.partial_control(row, mask)
    dense = R.partial_control(row, mask, max_block=0)
    assert fast.method.startswith("block") and dense.method == "dense"
    assert fast.stabilisable == dense.stabilisable
    assert fast.pinned_abscissa == pytest.approx(dense.pinned_abscissa, abs=1e-10)
    if fast.critical_b1 is not None:
        assert abs(fast.critical_b1 - dense.critical_b1) < 1e-8
        # above it the whole spectrum is stable, below it not; partial >= full threshold
        b = fast.critical_b1
        above = np.linalg.eigvals(R.partial_control_jacobian(row, mask, 1.01 * b)).real.max()
        below = np.linalg.eigvals(R.partial_control_jacobian(row, mask, 0.99 * b)).real.max()
        assert above < 0 < below
        assert b >= finite_n_critical_b1(60, 1, 0.4, 0.3)[0]
    else:
        assert fast.pinned_abscissa >= 0


def test_partial_pinned_limit():
    p = tk.Params(n=40, q=1, kappa=0.4, sigma=0.0)
    row = R.jacobian_row(p)
    mask = R.control_mask("every:4", 40)
    pin = R.pinned_eigenvalues(row, mask).real.max()
    big = R.partial_control_eigenvalues(row, mask, 1e6)
    # as b1 -> inf the spectrum is the pinned one plus n_controlled eigenvalues near -b1
    assert abs(np.sort(big.real)[-1] - pin) < 1e-4
    assert np.sum(big.real < -1e5) == mask.sum()
    none = R.partial_control(row, np.zeros(40, bool))
    assert not none.stabilisable and none.critical_b1 is None and none.n_controlled == 0


# ------------------------------------------------------------------ control sets
def test_control_mask_specs(tmp_path):
    assert R.control_mask("all", 5).all()
    assert np.flatnonzero(R.control_mask("every:4", 10)).tolist() == [0, 4, 8]
    m = R.control_mask("fraction:0.3", 100, seed=4)
    assert m.sum() == 30 and np.array_equal(m, R.control_mask("fraction:0.3", 100, seed=4))
    assert R.control_mask("fraction:0.001", 100).sum() == 1
    f = tmp_path / "nodes.txt"
    f.write_text("1 3\n10\n")
    assert np.flatnonzero(R.control_mask(f"file:{f}", 10)).tolist() == [0, 2, 9]
    g = tmp_path / "nodes.npy"
    np.save(g, np.array([2, 5]))
    assert np.flatnonzero(R.control_mask(f"file:{g}", 6)).tolist() == [1, 4]
    assert R.mask_period(R.control_mask("every:4", 12)) == 4
    assert R.mask_period(R.control_mask("every:5", 12)) == 12


@pytest.mark.parametrize("content", ["0 1", "11", "1 2 2", "1.5", "a", ""])
def test_control_mask_bad_files(tmp_path, content):
    f = tmp_path / "bad.txt"
    f.write_text(content)
    with pytest.raises(ParameterError, match="controlled"):
        R.control_mask(f"file:{f}", 10)


@pytest.mark.parametrize("spec", ["fraction:0", "fraction:1.5", "fraction:-0.1", "fraction:nan",
                                  "every:0", "every:11", "every:x", "some", "every:",
                                  "file:/nonexistent/x.txt"])
def test_control_mask_bad_specs(spec):
    with pytest.raises(ParameterError, match="controlled") as err:
        R.control_mask(spec, 10)
    assert "\n" not in str(err.value)


def test_robustness_predictions_keys():
    p = tk.Params(n=40, q=1, kappa=0.3, sigma=0.2, b1=0.4)
    d = R.robustness_predictions(p, noise=0.01, delay=0.5, controlled=R.control_mask("every:2", 40),
                                 delta_omega=R.frequency_offsets(40, 0.01))
    for key in ("critical_delay", "delay_crossing_frequency", "msd_predicted",
                "rms_deviation_predicted", "critical_b1", "stabilisable"):
        assert key in d
    assert d["delay_stable"] == (0.5 < d["critical_delay"])


@pytest.mark.parametrize("factor", [0.8, 1.25])
def test_partial_control_simulation_on_either_side_of_critical_b1(factor):
    """A small perturbation under partial feedback grows/decays at the predicted rate."""
    n = 60
    p0 = tk.Params(n=n, q=1, kappa=0.35, sigma=0.3)  # b1c = 0.031; every:3 needs 0.122
    row = R.jacobian_row(p0)
    mask = R.control_mask("every:3", n)
    res = R.partial_control(row, mask)
    b1 = factor * res.critical_b1
    lam = R.partial_control_eigenvalues(row, mask, b1)
    rate = float(lam.real.max())
    base = tk.KuramotoProblem(p0)  # no feedback: added on the controlled nodes only
    rhs = lambda t, v: base.rhs(t, v) - b1 * mask * v  # noqa: E731
    v0 = 1e-8 * np.random.default_rng(0).standard_normal(n)
    t = np.linspace(0.0, 150.0, 31)
    sol = ode(rhs, v0, t, rtol=1e-7, atol=1e-20)
    norm = np.linalg.norm(sol.y, axis=1)
    sel = t >= 75
    fit = np.polyfit(t[sel], np.log(norm[sel]), 1)[0]
    assert (fit > 0) == (factor < 1)
    assert fit == pytest.approx(rate, abs=2e-3)


def test_rms_deviation_estimator():
    t = np.linspace(0.0, 10.0, 11)
    v = np.zeros((11, 4))
    v[5:] = np.array([1.0, -1.0, 2.0, 0.0])
    assert R.rms_deviation(t, v) == pytest.approx(math.sqrt(1.5))
    v[:5] = 100.0  # before t_end/2: ignored
    assert R.rms_deviation(t, v) == pytest.approx(math.sqrt(1.5))
    with pytest.raises(ParameterError):
        R.rms_deviation(t, v[:3])


def test_cl_critical_delay_is_the_large_n_limit():
    q, kappa, sigma, b1 = 1, 0.3, 0.4, 0.5
    cl = R.critical_delay(R.cl_twisted_spectrum(q, kappa, sigma), b1)
    errs = []
    for n in (250, 1000, 4000):
        a = R.twisted_spectrum(tk.Params(n=n, q=q, kappa=kappa, sigma=sigma), b1=0.0)
        errs.append(abs(R.critical_delay(a, b1).tau_c - cl.tau_c))
    assert errs[-1] < 1e-2 * cl.tau_c and errs[-1] < errs[0]
    # the CL array has the section-3 rotation mode and conjugate pairs
    lam = R.cl_twisted_spectrum(q, kappa, sigma, b1=b1, l_max=8)
    assert lam[0] == -b1 and lam.size == 18
    assert np.allclose(lam[9:17], np.conj(lam[1:9]))


def test_robustness_predictions_cl():
    p = tk.Params(n=40, q=1, kappa=0.3, sigma=0.2, b1=0.4)
    d = R.robustness_predictions(p, noise=0.01, delay=0.5, model="cl")
    assert d["msd_predicted"] == R.noise_msd_cl(1, 0.3, 0.2, 0.4, 0.01)
    assert d["critical_delay"] == R.critical_delay(R.cl_twisted_spectrum(1, 0.3, 0.2), 0.4).tau_c
    with pytest.raises(ParameterError, match="model"):
        R.robustness_predictions(p, controlled=np.ones(40, bool), model="cl")


# ------------------------------------------------------------------ sizes out of proportion
def test_dense_partial_control_refused_before_any_work():
    """A control set without period at n = 10^7 (a dense n x n spectrum, petabytes) is
    refused at once, naming n and the largest n allowed; a periodic one is block-circulant."""
    import time

    from twistkit.theory.report import TheoryPoint, theory_report

    for spec in ("fraction:0.5", "every:3"):  # every:3 does not divide 10^7: dense
        start = time.perf_counter()
        with pytest.raises(ParameterError) as err:
            theory_report(TheoryPoint(q=1, kappa=0.4, b1=0.6, n=10**7),
                          perturbations={"controlled": spec})
        assert time.perf_counter() - start < 30  # the mask only, no spectrum
        assert err.value.name == "n" and "dense spectrum" in err.value.reason
        n_max = int(err.value.allowed.split("n <= ")[1].split()[0])
        assert 100 <= n_max < 10**6
    # at n = 10^10 the mask itself (10 GB) is not drawn: the set says the route
    for spec, what in (("fraction:0.5", "dense"), ("every:64", "blocks of 64"),
                       ("every:3", "dense")):
        start = time.perf_counter()
        with pytest.raises(ParameterError, match=what):
            theory_report(TheoryPoint(q=1, kappa=0.4, b1=0.6, n=10**10),
                          perturbations={"controlled": spec})
        assert time.perf_counter() - start < 5
    R.check_control_request("every:2", 10**7)
    R.check_control_request("fraction:1", 10**7)  # every node: blocks of one
    R.check_partial_size(10**7, 2)  # every:2: blocks of two, fits
    assert R.block_period(R.control_mask("every:2", 12)) == 2
    assert R.block_period(R.control_mask("every:5", 12)) is None
    with pytest.raises(ParameterError, match="blocks of 64"):
        R.check_partial_size(10**12, 64)


def test_partial_control_functions_refuse_a_huge_dense_mask():
    row = np.zeros(200_000)
    row[1] = row[-1] = 1.0
    mask = np.zeros(row.size, bool)
    mask[[0, 7, 100]] = True  # no period: dense
    for call in (lambda: R.partial_control(row, mask),
                 lambda: R.pinned_eigenvalues(row, mask),
                 lambda: R.partial_control_eigenvalues(row, mask, 0.5)):
        with pytest.raises(ParameterError) as err:
            call()
        assert err.value.name == "n"


def test_delay_too_large_for_the_roots_is_refused():
    """``exp(-a tau)`` of the Lambert W argument would overflow: refused with the largest
    delay, which itself still gives finite roots without a warning."""
    import warnings

    a = R.twisted_spectrum(tk.Params(n=40, q=1, kappa=0.4), b1=0.0)
    with pytest.raises(ParameterError) as err:
        R.delay_abscissa(a, 0.6, 1e300)
    assert err.value.name == "delay"
    t_max = float(err.value.allowed.split("delay <= ")[1].split()[0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.isfinite(R.delay_roots(a, 0.6, 0.999 * t_max)).all()
    with pytest.raises(ParameterError):
        R.delay_roots(a, 0.6, 1.01 * t_max)
