"""End-to-end runs of the paper's setting, and determinism / provenance of the output."""

import json
import math

import numpy as np
import pytest

from twistkit import ModelSpec, Params, RunSettings, simulate
from twistkit.estimators import leading_term


def chi2_qq(q: int, kappa: float) -> float:
    """chi_2(q, q) of section 3 (the Hopf frequency is nu_q = chi_2(q,q) sin sigma)."""
    return kappa - math.sin(4 * math.pi * q * kappa) / (4 * math.pi * q)


def hopf_frequency_from_jacobian(params: Params) -> float:
    """Independent route: imaginary part of the mode-q eigenvalue of the KM Jacobian.

    The Jacobian at the twisted state is circulant, so its eigenvalues are the DFT of one row.
    """
    from twistkit.models.network import KuramotoProblem

    row = KuramotoProblem(params.replace(n=2000)).jacobian()[0]
    lam = np.fft.fft(row)
    return abs(lam[params.q].imag)


PAPER_RUN = RunSettings(t_end=1000.0, save_every=1.0)


def test_stable_twisted_state_is_reached():
    """Acceptance: q=2, kappa=0.4, sigma=0, b1=0.55 > b1q: deviation <= 1e-6 at t = 1000."""
    p = Params(n=1000, q=2, kappa=0.4, sigma=0.0, b1=0.55, b3=0.5)
    s = simulate(p, PAPER_RUN).summary()
    assert s["status"] == "success"
    assert s["max_deviation"] <= 1e-6
    assert abs(s["Omega_t"]) <= 1e-9
    assert not s["oscillating"]


def test_modulated_twisted_state_below_pitchfork():
    """Acceptance: b1 = 0.51 < b1q settles on a modulated twisted state, r > 0.05, static."""
    p = Params(n=1000, q=2, kappa=0.4, sigma=0.0, b1=0.51, b3=0.5)
    res = simulate(p, PAPER_RUN)
    s = res.summary()
    assert s["r"] > 0.05
    assert not s["oscillating"]
    fit = res.fit()
    late = res.t >= 800
    assert np.ptp(fit.r[late]) < 1e-6 * s["r"] + 1e-9  # stationary amplitude
    # the state is the leading term up to O(b1 - b1q): the residual is small against r
    resid = res.v[-1] - (fit.r[-1] * np.sin(res.problem.theta + fit.psi[-1]) + fit.Omega_t[-1])
    assert np.max(np.abs(resid)) < 0.2 * s["r"]


def test_oscillating_twisted_state_below_hopf():
    """Acceptance: sigma = pi/3, b1 = 0.255: r steady, psi rotating with period ~ 2 pi/nu_q."""
    p = Params(n=1000, q=2, kappa=0.4, sigma=math.pi / 3, b1=0.255, b3=0.5)
    res = simulate(p, PAPER_RUN)
    s = res.summary()
    assert s["oscillating"]
    assert s["r"] > 0.05
    assert s["r_rel_variation"] < 1e-3
    nu_q = chi2_qq(2, 0.4) * math.sin(p.sigma)
    nu_jac = hopf_frequency_from_jacobian(p)
    assert nu_jac == pytest.approx(nu_q, rel=2e-3)  # finite-n vs CL linear frequency
    assert s["rotation_period"] == pytest.approx(2 * math.pi / nu_q, rel=0.02)


def test_same_seed_same_arrays_and_different_seed_differs():
    p = Params(n=200, q=1, kappa=0.3, sigma=0.4, b1=0.2, b3=0.5)
    st = RunSettings(t_end=20, save_every=2, seed=11)
    a = simulate(p, st)
    b = simulate(p, st)
    c = simulate(p, st.replace(seed=12))
    np.testing.assert_array_equal(a.u, b.u)
    assert not np.array_equal(a.u, c.u)


def test_dataset_is_self_describing(tmp_path):
    from twistkit.io import open_dataset, write_netcdf

    p = Params(n=100, q=2, kappa=0.4, sigma=math.pi / 3, b1=0.3, b3=0.5)
    res = simulate(p, RunSettings(t_end=10, save_every=0.5, seed=3))
    ds = res.dataset
    assert ds["u"].dims == ("time", "node")
    assert ds["u"].shape == (21, 100)
    path = write_netcdf(ds, tmp_path / "run.nc")
    back = open_dataset(path)
    np.testing.assert_array_equal(back["u"].values, res.u)
    for key in ("twistkit_version", "git_commit", "created", "params", "settings", "seed",
                "method", "rtol", "atol", "Omega_D"):
        assert key in back.attrs, key
    assert json.loads(back.attrs["params"]) == p.to_dict()
    assert json.loads(back.attrs["settings"])["seed"] == 3
    # unwrapped phases: u - 2 pi q k/n is the small deviation plus Omega_D t
    fit = leading_term(back["u"].values, 2)
    np.testing.assert_allclose(fit.r, back["r"].values, atol=1e-15)


def test_cl_run_and_initial_state_options():
    p = Params(q=1, kappa=0.3, sigma=0.0, b1=0.5, b3=0.1)
    st = RunSettings(t_end=30, save_every=1)
    from twistkit.models.continuum import ContinuumProblem

    x = ContinuumProblem(p, 64).x
    v0 = 0.3 * np.cos(2 * np.pi * x)
    a = simulate(p, st, ModelSpec("cl", modes=64), v0=v0)
    b = simulate(p, st, ModelSpec("cl", modes=64), u0=v0 + 2 * np.pi * x)
    np.testing.assert_allclose(a.u, b.u, atol=1e-14)
    assert a.dataset["u"].dims == ("time", "x")
    # b1 > b1q: the CL twisted solution is stable, deviation decays
    assert a.summary()["max_deviation"] < 1e-3 * 0.3
    with pytest.raises(Exception, match="length 64"):
        simulate(p, st, ModelSpec("cl", modes=64), v0=np.zeros(10))


@pytest.mark.parametrize("method", ["dop853-numba", "DOP853"])
def test_save_from_gives_the_same_bits_at_the_kept_times(method):
    """The steps do not depend on the outputs: the kept outputs and the final state of a run
    with save_from have the bits of the full run (fewer evaluations: no dense output before
    save_from for the compiled integrator)."""
    p = Params(n=200, q=2, kappa=0.4, sigma=math.pi / 3, b1=0.2, b3=0.5)
    full = simulate(p, RunSettings(t_end=100, save_every=1, method=method))
    tail = simulate(p, RunSettings(t_end=100, save_every=1, save_from=80, method=method))
    keep = (full.t == 0) | (full.t >= 80)
    assert np.array_equal(tail.t, full.t[keep]) and np.array_equal(tail.v, full.v[keep])
    assert tail.solution.nsteps == full.solution.nsteps
    if method == "dop853-numba":
        assert tail.solution.nfev < full.solution.nfev
    a, b = tail.summary(), full.summary()
    for key in ("r", "psi", "Omega_t", "max_deviation", "rotation_rate", "oscillating"):
        assert a[key] == b[key], key  # final values and the rotation window (last 20 %)


def test_save_from_is_refused_with_noise():
    from twistkit.errors import ParameterError
    from twistkit.models.perturbations import Perturbations

    spec = ModelSpec("km", perturbations=Perturbations(noise=1e-4))
    with pytest.raises(ParameterError, match="save_from"):
        simulate(Params(n=50, q=1, kappa=0.4, b1=0.5), RunSettings(t_end=10, save_from=5),
                 spec)
