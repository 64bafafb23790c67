"""Robustness options reachable from the model, the experiments and the CLI.

Simulations through :func:`twistkit.simulate` with each option against the linear theory of
:mod:`twistkit.theory.robustness` (small ``n``; the ``n = 1000`` acceptance runs are in
``tests/test_sde.py``, ``tests/test_dde.py``, ``tests/test_theory_robustness.py`` and
``docs/robustness.md``), the CLI's bad input, the theory keys, sweeps over the delay.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import twistkit as tk
from twistkit.cli import main
from twistkit.errors import ParameterError
from twistkit.experiments.cluster import Execution
from twistkit.experiments.perturbed import integrate_perturbed, noise_seed
from twistkit.experiments.sweep import parse_grid
from twistkit.experiments.sweep.plan import plan_from_config, plan_sweep
from twistkit.models.perturbations import Perturbations, PerturbedProblem
from twistkit.models.spec import ModelSpec
from twistkit.theory import robustness as R


def spec(**kw) -> ModelSpec:
    return ModelSpec(perturbations=Perturbations(**kw))


# ----------------------------------------------------------------------------- options object
def test_defaults_are_the_paper_model():
    assert Perturbations().trivial
    assert ModelSpec(perturbations=Perturbations()).perturbations is None
    assert "perturbations" not in ModelSpec(perturbations=Perturbations()).describe()
    p = tk.Params(n=40, q=1, kappa=0.3, b1=0.5, b3=0.2)
    assert type(spec(controlled="every:1").build(p)) is tk.KuramotoProblem


def test_default_path_bit_for_bit():
    p = tk.Params(n=60, q=1, kappa=0.3, b1=0.4, b3=0.3)
    st = tk.RunSettings(t_end=20, save_every=2)
    a = tk.simulate(p, st, ModelSpec())
    b = tk.simulate(p, st, ModelSpec(perturbations=Perturbations(delay=0.0, noise=0.0)))
    assert np.array_equal(a.v, b.v) and b.perturbations is None


def test_round_trip_and_describe(tmp_path):
    f = tmp_path / "w.txt"
    f.write_text("0.1 -0.2, 0.3\n")
    pert = Perturbations(omegas=str(f), delay=0.5, controlled="every:2")
    assert pert.omegas == (0.1, -0.2, 0.3)
    assert Perturbations.from_dict(pert.to_dict()) == pert
    assert pert.describe() == {"omegas": [0.1, -0.2, 0.3], "delay": 0.5, "controlled": "every:2"}
    assert np.array_equal(pert.offsets(3), [0.1, -0.2, 0.3])
    with pytest.raises(ParameterError, match="omegas"):
        pert.offsets(4)


@pytest.mark.parametrize("kw, name", [
    ({"noise": -1}, "noise"), ({"delay": -0.1}, "delay"), ({"omega_spread": -1}, "omega_spread"),
    ({"omega_spread": math.nan}, "omega_spread"), ({"dt": 0}, "dt"),
    ({"omega_dist": "cauchy"}, "omega_dist"), ({"controlled": "fraction:0"}, "controlled"),
    ({"controlled": "fraction:1.5"}, "controlled"), ({"controlled": "every:0"}, "controlled"),
    ({"controlled": "some"}, "controlled"), ({"omegas": [0.1, math.inf]}, "omegas"),
    ({"omegas": [0.1], "omega_spread": 0.1}, "omegas"), ({"control_seed": -1}, "control_seed"),
])
def test_bad_options(kw, name):
    with pytest.raises(ParameterError) as err:
        Perturbations(**kw)
    assert err.value.name == name


def test_model_spec_checks():
    with pytest.raises(ParameterError, match="delay"):
        spec(noise=0.1, delay=1.0)
    with pytest.raises(ParameterError, match="model"):
        ModelSpec("cl", perturbations=Perturbations(controlled="every:2"))
    ModelSpec("cl", perturbations=Perturbations(noise=0.1))  # noise and delay work on the CL
    with pytest.raises(ParameterError, match="controlled"):
        spec(controlled="every:41").check(tk.Params(n=40, q=1, kappa=0.3))


# ----------------------------------------------------------------------------- the problem
def test_perturbed_problem_matches_base_and_finite_differences():
    p = tk.Params(n=30, q=1, kappa=0.3, sigma=0.2, b1=0.5, b3=0.4)
    base = tk.KuramotoProblem(p)
    v = np.random.default_rng(0).normal(scale=0.3, size=30)
    same = PerturbedProblem(base)
    assert np.allclose(same.rhs(0.0, v), base.rhs(0.0, v), rtol=0, atol=1e-14)
    assert np.allclose(same.jacobian(v), base.jacobian(v), rtol=0, atol=1e-14)
    dom = np.linspace(-0.1, 0.1, 30)
    mask = np.arange(30) % 3 == 0
    prob = PerturbedProblem(base, dom, mask)
    # the feedback acts on the mask only; the offsets add to every node
    diff = prob.rhs(0.0, v) - base.rhs(0.0, v)
    fb = p.b1 * v + p.b3 * v**3
    assert np.allclose(diff, dom + np.where(mask, 0.0, fb), rtol=0, atol=1e-13)
    # Jacobian against central differences of rhs (error O(h^2) ~ 1e-10)
    h = 1e-5
    fd = np.array([(prob.rhs(0, v + h * e) - prob.rhs(0, v - h * e)) / (2 * h)
                   for e in np.eye(30)]).T
    assert np.max(np.abs(prob.jacobian(v) - fd)) < 1e-8
    x = np.random.default_rng(1).normal(size=30)
    assert np.allclose(prob.jvp(v, x), prob.jacobian(v) @ x, rtol=0, atol=1e-12)


# ----------------------------------------------------------------------------- simulations
P_KM = tk.Params(n=200, q=1, kappa=0.3, b1=0.5, b3=0.2)


def test_noise_against_ou_prediction():
    """Stationary msd of simulate(noise=D) against (D/n) sum 1/(-Re lam).

    Relative standard error of the time average over W = t_end/2 of n modes with rates
    >= r: about sqrt(2/(r W n)) = 0.01 here (r = 0.5, W = 200, n = 200); SRA1's weak bias at
    dt = 0.01 and the nonlinear correction (relative O(msd) ~ 1e-3) are smaller.  5 sigma.
    """
    D = 1e-3
    res = tk.simulate(P_KM, tk.RunSettings(t_end=400, save_every=0.5), spec(noise=D),
                      v0=np.zeros(P_KM.n))
    lam = R.twisted_spectrum(P_KM)
    r_min = float(np.min(-lam.real))
    sd = math.sqrt(2 / (r_min * 200 * P_KM.n))
    msd = res.summary()["rms_deviation"] ** 2
    assert abs(msd / R.noise_msd(lam, D) - 1) < 5 * sd
    assert res.solution.method == "sde-sra1"
    # reproducible, and the noise is not the initial condition's stream
    again = tk.simulate(P_KM, tk.RunSettings(t_end=2, save_every=0.5), spec(noise=D),
                        v0=np.zeros(P_KM.n))
    assert np.array_equal(again.v, res.v[:5])
    assert noise_seed(0) != 0 and noise_seed(0) != noise_seed(0, 1)


def test_heterogeneity_against_linear_response():
    """Relative gap O(|v*|) at most (|v*| ~ 1e-3): the linear response to 1e-3."""
    pert = Perturbations(omega_spread=1e-3, omega_seed=3)
    res = tk.simulate(P_KM, tk.RunSettings(t_end=100, save_every=1),
                      ModelSpec(perturbations=pert), v0=np.zeros(P_KM.n))
    pred = R.response_rms(R.twisted_spectrum(P_KM), pert.offsets(P_KM.n))
    assert abs(res.summary()["rms_deviation"] / pred - 1) < 1e-3
    v_star = R.linear_response(R.twisted_spectrum(P_KM), pert.offsets(P_KM.n))
    assert np.max(np.abs(res.v[-1] - v_star)) < 10 * pred**2


def _period_rate(t, v, omega, mode):
    """Growth rate of Fourier mode ``mode`` over whole periods of its leading root (the
    oscillation cancels): ``ln(|c(t1)|/|c(t0)|) / (t1 - t0)``, ``t1 - t0`` a multiple of
    ``2 pi/omega``; the other roots of the mode are ``>= 0.1`` further left."""
    m = np.abs(np.fft.fft(v, axis=1)[:, mode])
    period = 2 * math.pi / omega
    t0 = t[len(t) // 2]
    k = math.floor((t[-1] - t0) / period)
    t1 = t0 + k * period
    return math.log(np.interp(t1, t, m) / np.interp(t0, t, m)) / (t1 - t0)


@pytest.mark.parametrize("factor", [0.8, 1.2])
def test_delay_against_lambert_w(factor):
    """Below tau_c the run decays, above it grows, at the rate of the Lambert-W abscissa.

    Linear feedback and deviations ~1e-4 (nonlinear terms ~1e-8 relative); the leading root
    is the rotation mode's complex pair: that Fourier mode's amplitude over whole periods,
    interpolated on a grid of 1/64 period (error ~1e-3 relative)."""
    p = tk.Params(n=50, q=1, kappa=0.3, b1=0.5)
    a = R.twisted_spectrum(p, b1=0.0)
    th = R.critical_delay(a, p.b1)
    tau = factor * th.tau_c
    roots = R.delay_roots(a, p.b1, tau)
    branch, mode = np.unravel_index(np.argmax(roots.real), roots.shape)  # (branch, mode)
    lead = roots[branch, mode]
    others = np.delete(roots[:, mode], branch)
    others = others[np.abs(others - np.conj(lead)) > 1e-9]
    assert np.max(others.real) < lead.real - 0.1
    v0 = 1e-4 * np.random.default_rng(1).standard_normal(p.n)
    period = 2 * math.pi / abs(lead.imag)
    res = tk.simulate(p, tk.RunSettings(t_end=16 * period, save_every=period / 64),
                      spec(delay=tau), v0=v0)
    assert res.solution.method == "dde-rk45"
    rate = _period_rate(res.t, res.v, abs(lead.imag), int(mode))
    assert abs(rate - lead.real) < 0.02 * abs(lead.real)
    final = res.summary()["max_deviation"]
    assert (final < 1e-7) if factor < 1 else (final > 1e-3)


@pytest.mark.parametrize("factor", [0.8, 1.25])
def test_partial_control_against_structured_spectrum(factor):
    """every:2 on n = 60 (docs/robustness.md's case): growth below critical_b1, decay above,
    at the rate of the block-circulant spectrum (a least-squares fit of log rms on
    [200, 400], where the next eigenvalues (0.03 further left) have decayed by e^{-6})."""
    p = tk.Params(n=60, q=1, kappa=0.35, sigma=0.3)
    mask = R.control_mask("every:2", 60)
    row = R.jacobian_row(p)
    b1 = factor * R.partial_control(row, mask).critical_b1
    eig = R.partial_control_eigenvalues(row, mask, b1)
    lead = eig[np.argmax(eig.real)]
    v0 = 1e-5 * np.random.default_rng(2).standard_normal(60)
    res = tk.simulate(p.replace(b1=b1), tk.RunSettings(t_end=400, save_every=1),
                      spec(controlled="every:2"), v0=v0)
    m = np.sqrt(np.mean(res.v**2, axis=1))
    late = res.t >= 200
    rate = np.polyfit(res.t[late], np.log(m[late]), 1)[0]
    assert abs(rate - lead.real) < 1e-3 * abs(lead.real)
    assert (rate > 0) == (factor < 1)


def test_partial_control_with_delay_and_noise_paths():
    """The masked feedback reaches the SDE and DDE solvers: with every node in the mask the
    PerturbedProblem's runs equal the plain runs (up to rounding of the split rhs)."""
    p = tk.Params(n=40, q=1, kappa=0.3, b1=0.5, b3=0.2)
    base = tk.KuramotoProblem(p)
    masked = PerturbedProblem(base, None, np.ones(40, bool))
    masked_half = PerturbedProblem(base, None, np.arange(40) % 2 == 0)
    v0 = 0.01 * np.random.default_rng(3).standard_normal(40)
    st = tk.RunSettings(t_end=10, save_every=1)
    t = st.t_eval()
    for pert in (Perturbations(delay=0.5), Perturbations(noise=1e-4)):
        a = integrate_perturbed(base, v0, t, st, pert)
        b = integrate_perturbed(masked, v0, t, st, pert)
        c = integrate_perturbed(masked_half, v0, t, st, pert)
        assert np.max(np.abs(a.y - b.y)) < 1e-12
        assert np.max(np.abs(a.y[-1] - c.y[-1])) > 1e-5  # the mask changes the run


def test_outputs_store_the_options(tmp_path):
    p = tk.Params(n=40, q=1, kappa=0.3, b1=0.5)
    res = tk.simulate(p, tk.RunSettings(t_end=4, save_every=1),
                      spec(omega_spread=0.01, controlled="every:2"))
    ds = res.dataset
    assert json.loads(ds.attrs["perturbations"]) == {"omega_spread": 0.01,
                                                     "controlled": "every:2"}
    assert ds.attrs["perturbation_omega_spread"] == 0.01
    s = res.summary()
    assert s["perturbations"]["controlled"] == "every:2" and s["rms_deviation"] > 0


# ----------------------------------------------------------------------------- sweeps, ensembles
def test_sweep_over_delay_two_points(tmp_path):
    p = tk.Params(n=50, q=1, kappa=0.3, b1=0.5)
    tau_c = R.critical_delay(R.twisted_spectrum(p, b1=0.0), p.b1).tau_c
    name, values = parse_grid(f"delay={0.5 * tau_c},{1.5 * tau_c}")
    assert name == "delay"
    res = tk.run_sweep(p, tk.RunSettings(t_end=60), {name: values}, tmp_path / "s",
                       steady=tk.SteadyOptions(t_max=120),
                       execution=Execution(processes=False, workers=1, progress=False))
    ds = res.dataset
    assert bool(ds["converged"].values[0]) and ds["max_deviation"].values[0] < 1e-6
    assert 0 < ds["rms_deviation"].values[0] < 1e-3  # the transient over [30, 60]
    assert ds["max_deviation"].values[1] > 1e-2 or ds["status"].values[1] != "success"
    assert parse_grid("delay=0:2:21")[1].size == 21
    plan = plan_sweep(p, tk.RunSettings(t_end=60), {"noise": [0.0, 1e-3]},
                      spec(controlled="every:2"))
    assert plan.models[0].perturbations == Perturbations(controlled="every:2")
    assert plan.models[1].perturbations.noise == 1e-3
    again = plan_from_config(plan.config)
    assert again.config_hash == plan.config_hash and again.models == plan.models


def test_steady_state_rms_deviation_is_the_simulated_one():
    """A sweep point's rms_deviation equals simulate's over the same run (one segment)."""
    p = tk.Params(n=40, q=1, kappa=0.3, b1=0.5)
    model = spec(omega_spread=0.01)
    ss = tk.run_to_steady_state(p, tk.RunSettings(t_end=40), tk.SteadyOptions(t_max=40), model,
                                v0=np.zeros(40))
    res = tk.simulate(p, tk.RunSettings(t_end=40), model, v0=np.zeros(40))
    assert ss.rms_deviation == pytest.approx(res.summary()["rms_deviation"], rel=1e-12)


def test_ensemble_with_noise_seeds():
    from twistkit.experiments.ensemble import simulate_ensemble

    p = tk.Params(n=40, q=1, kappa=0.3, b1=0.5)
    ens = simulate_ensemble([p, p, p], tk.RunSettings(t_end=5, save_every=1), seeds=[0, 1, 0],
                            model=spec(noise=1e-3), workers=1)
    r = [s["rms_deviation"] for s in ens.summaries]
    assert r[0] == r[2] and r[0] != r[1]
    assert json.loads(ens.to_dataset().attrs["perturbations"]) == {"noise": 1e-3}


# ----------------------------------------------------------------------------- CLI
SIM = ["simulate", "--n", "50", "--kappa", "0.3", "--b1", "0.5", "--t-end", "2", "--json"]


# ----------------------------------------------------------------------------- node-value files
NODE_FILES = {
    "complex.npy": (np.full(12, 1 + 2j), "complex"),
    "table.npy": (np.ones((3, 4)), r"shape \(3, 4\)"),
    "mask.npy": (np.ones(12, bool), "boolean"),
    "text.npy": (np.array(["1", "2"]), "not numbers"),
    "words.txt": ("1 2 x", "not numbers"),
    "cplx.txt": ("1+2j 3", "not numbers"),
    "empty.txt": ("", "empty"),
    "inf.txt": ("1 1e999", "not finite"),
    "binary.txt": (b"\xff\xfe", "binary data"),
}


@pytest.mark.parametrize("name", sorted(NODE_FILES))
@pytest.mark.parametrize("option", ["omegas", "controlled"])
def test_node_value_files_are_refused_not_coerced(name, option, tmp_path):
    """One reader for --omegas and --controlled file:: a complex, 2-D, boolean or textual
    array is refused naming the option (never cut to its real part or flattened)."""
    data, reason = NODE_FILES[name]
    path = tmp_path / name
    if isinstance(data, np.ndarray):
        np.save(path, data)
    else:
        path.write_bytes(data if isinstance(data, bytes) else data.encode())
    value = str(path) if option == "omegas" else f"file:{path}"
    with pytest.raises(ParameterError, match=reason) as err:
        Perturbations(**{option: value})
    assert err.value.name == option


def test_control_file_enters_by_its_contents(tmp_path):
    """The control set's file is read when the options are made; they hold its SHA-256, and
    every later read (each mask, any process) must find the same contents."""
    f = tmp_path / "ctl.txt"
    f.write_text("1 3 5\n")
    pert = Perturbations(controlled=f"file:{f}")
    assert pert.controlled.startswith(f"file:{f}#sha256=")
    assert pert.mask(6).astype(int).tolist() == [1, 0, 1, 0, 1, 0]
    assert Perturbations.from_dict(pert.to_dict()) == pert
    plan = plan_sweep(tk.Params(n=6, q=1, kappa=0.4), tk.RunSettings(t_end=20),
                      {"b1": [0.2]}, ModelSpec(perturbations=pert))
    assert plan.config["inputs"]["controlled"]["sha256"] == pert.controlled[-64:]
    f.write_text("2 4\n")
    with pytest.raises(ParameterError, match="changed since it was read"):
        pert.mask(6)
    again = Perturbations(controlled=f"file:{f}")
    assert again != pert and again.mask(6).astype(int).tolist() == [0, 1, 0, 1, 0, 0]


@pytest.fixture
def files(tmp_path):
    (tmp_path / "dup.txt").write_text("1 1\n")
    (tmp_path / "range.txt").write_text("0 3\n")
    (tmp_path / "short.txt").write_text("0.1 0.2\n")
    np.save(tmp_path / "nan.npy", np.full(50, np.nan))
    return tmp_path


BAD = [
    (["--noise", "-1"], "--noise"), (["--delay", "-0.5"], "--delay"),
    (["--omega-spread", "-1"], "--omega-spread"), (["--controlled", "fraction:0"], "--controlled"),
    (["--controlled", "fraction:1.5"], "--controlled"), (["--controlled", "every:0"],
                                                         "--controlled"),
    (["--controlled", "file:{d}/dup.txt"], "--controlled"),
    (["--controlled", "file:{d}/range.txt"], "--controlled"),
    (["--controlled", "file:{d}/missing.txt"], "--controlled"),
    (["--omegas", "{d}/short.txt"], "--omegas"), (["--omegas", "{d}/nan.npy"], "--omegas"),
    (["--omega-dist", "cauchy"], "--omega-dist"), (["--dt", "0"], "--dt"),
    (["--noise", "1e-3", "--dt", "0.3"], "--dt"), (["--control-seed", "x"], "--control-seed"),
    (["--noise", "0.1", "--delay", "1"], "--delay"),
]


@pytest.mark.parametrize("extra, flag", BAD)
def test_cli_bad_input(extra, flag, files, capsys, tmp_path):
    out = tmp_path / "run.nc"
    args = [a.format(d=files) for a in extra]
    assert main([*SIM, *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"error: {flag}:" in err[0]
    assert not out.exists()


@pytest.mark.parametrize("cmd", [
    ["theory", "--q", "1", "--kappa", "0.3", "--b1", "0.5", "--n", "50"],
    ["ensemble", "--n", "50", "--kappa", "0.3", "--b1", "0.5", "--t-end", "2"],
    ["sweep", "--n", "50", "--kappa", "0.3", "--t-end", "20", "--grid", "b1=0.1,0.2",
     "--out", "OUT"],
])
def test_cli_bad_input_other_commands(cmd, capsys, tmp_path):
    cmd = [str(tmp_path / "s") if c == "OUT" else c for c in cmd]
    for extra, flag in [(["--delay", "-1"], "--delay"), (["--controlled", "every:0"],
                                                         "--controlled")]:
        assert main([*cmd, *extra]) == 2
        assert f"error: {flag}:" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


def test_cli_sweep_grid_of_perturbations_checked(capsys, tmp_path):
    rc = main(["sweep", "--n", "50", "--kappa", "0.3", "--t-end", "20", "--grid",
               "noise=-1,0.1", "--out", str(tmp_path / "s")])
    assert rc == 2 and "--noise" in capsys.readouterr().err


def test_cli_simulate_json_rms_and_options(capsys):
    assert main([*SIM, "--omega-spread", "0.01", "--controlled", "every:2"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["rms_deviation"] > 0
    assert d["perturbations"] == {"omega_spread": 0.01, "controlled": "every:2"}


def test_cli_theory_keys(capsys):
    base = ["theory", "--q", "1", "--kappa", "0.35", "--sigma", "0.3", "--b1", "0.2",
            "--n", "60", "--json"]
    assert main(base) == 0
    plain = json.loads(capsys.readouterr().out)
    assert "critical_delay" not in plain and "msd_predicted" not in plain
    assert main([*base, "--delay", "0.5", "--noise", "1e-3", "--omega-spread", "0.01",
                 "--controlled", "every:2"]) == 0
    d = json.loads(capsys.readouterr().out)
    p = tk.Params(n=60, q=1, kappa=0.35, sigma=0.3, b1=0.2)
    th = R.critical_delay(R.twisted_spectrum(p, b1=0.0), 0.2)
    assert d["critical_delay"] == pytest.approx(th.tau_c, rel=1e-12)
    assert d["delay_crossing_frequency"] == pytest.approx(th.omega_c, rel=1e-12)
    assert d["msd_predicted"] == pytest.approx(R.noise_msd(R.twisted_spectrum(p), 1e-3))
    dw = R.frequency_offsets(60, 0.01)
    assert d["rms_deviation_predicted"] == pytest.approx(R.response_rms(
        R.twisted_spectrum(p), dw))
    pc = R.partial_control(R.jacobian_row(p), R.control_mask("every:2", 60))
    assert d["critical_b1"] == pytest.approx(pc.critical_b1, rel=1e-12)
    assert d["stabilisable"] is True
    assert d["critical_b1_full_control"] == plain["critical_b1"]
    # every node controlled: critical_b1 keeps its meaning
    assert main([*base, "--controlled", "all"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["critical_b1"] == plain["critical_b1"] and d["stabilisable"] is True
    # CL (no --n): the delay and the noise only
    assert main(["theory", "--q", "1", "--kappa", "0.35", "--b1", "0.2", "--delay", "0.5",
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["critical_delay"] > 0
    assert main(["theory", "--q", "1", "--kappa", "0.35", "--omega-spread", "0.1"]) == 2
    assert "--n" in capsys.readouterr().err


def test_continuum_noise_and_delay():
    """--model cl: noise against the OU msd of the grid's spectrum (circulant on the
    collocation points), and a delay below / above the grid's tau_c."""
    from twistkit.theory.spectrum import circulant_eigenvalues

    p = tk.Params(n=64, q=1, kappa=0.3, b1=0.5)
    prob = ModelSpec("cl", modes=64).build(p)
    lam = circulant_eigenvalues(prob.circulant_row(), p.q, p.sigma, p.b1)
    D = 1e-3
    res = tk.simulate(p, tk.RunSettings(t_end=400, save_every=0.5),
                      ModelSpec("cl", modes=64, perturbations=Perturbations(noise=D)),
                      v0=np.zeros(64))
    sd = math.sqrt(2 / (float(np.min(-lam.real)) * 200 * 64))  # as in the KM test
    assert abs(res.summary()["rms_deviation"] ** 2 / R.noise_msd(lam, D) - 1) < 5 * sd
    a = circulant_eigenvalues(prob.circulant_row(), p.q, p.sigma, 0.0)
    tau_c = R.critical_delay(a, p.b1).tau_c
    v0 = 1e-4 * np.random.default_rng(4).standard_normal(64)
    final = []
    for f in (0.8, 1.2):
        model = ModelSpec("cl", modes=64, perturbations=Perturbations(delay=f * tau_c))
        final.append(tk.simulate(p, tk.RunSettings(t_end=200), model, v0=v0)
                     .summary()["max_deviation"])
    assert final[0] < 1e-7 < 1e-3 < final[1]


# ------------------------------------------------------------------ options that act on nothing
@pytest.mark.parametrize("kw, name", [
    ({"dt": 0.005}, "dt"), ({"dt": 0.005, "delay": 0.5}, "dt"),
    ({"omega_dist": "lorentzian"}, "omega_dist"), ({"omega_seed": 3}, "omega_seed"),
    ({"omega_dist": "uniform", "omegas": [0.1, 0.2]}, "omega_dist"),
    ({"control_seed": 2}, "control_seed"), ({"control_seed": 2, "controlled": "every:2"},
                                            "control_seed"),
])
def test_options_that_act_on_nothing_are_refused(kw, name):
    with pytest.raises(ParameterError) as err:
        Perturbations(**kw)
    assert err.value.name == name and err.value.reason == "not applicable"


def test_options_that_act_are_accepted():
    Perturbations(noise=0.1, dt=0.005)
    Perturbations(omega_spread=0.1, omega_dist="uniform", omega_seed=3)
    Perturbations(controlled="fraction:0.5", control_seed=2)
    Perturbations(dt=0.01, omega_dist="gaussian", omega_seed=0, control_seed=0)  # defaults
    # a sweep's template: the field they depend on is set point by point
    t = Perturbations(dt=0.005, omega_dist="uniform", swept=("noise", "omega_spread"))
    assert t.replace(noise=0.0).dt == 0.005 and "swept" not in t.to_dict()
    assert Perturbations.from_dict({"dt": 0.005}).dt == 0.005  # a stored configuration
    with pytest.raises(ParameterError, match="swept"):
        Perturbations(swept=("b1",))


def test_settings_that_act_on_nothing_are_refused():
    for pert in (Perturbations(noise=0.1), Perturbations(delay=0.5)):
        with pytest.raises(ParameterError) as err:
            pert.check_settings(tk.RunSettings(t_end=10, method="Radau"))
        assert err.value.name == "method"
        pert.check_settings(tk.RunSettings(t_end=10))  # the default method
        with pytest.raises(ParameterError, match="save_from"):
            pert.check_settings(tk.RunSettings(t_end=10, save_from=5))
    Perturbations(controlled="every:2").check_settings(tk.RunSettings(t_end=10, method="Radau"))
    Perturbations(noise=0.1, swept=("noise",)).check_settings(
        tk.RunSettings(t_end=10, method="Radau"))  # the points without noise use it
    with pytest.raises(ParameterError, match="method"):  # the library refuses too
        tk.simulate(tk.Params(n=20, kappa=0.3), tk.RunSettings(t_end=2, method="RK45"),
                    spec(delay=0.5))
    with pytest.raises(ParameterError, match="method"):
        tk.simulate_ensemble(tk.Params(n=20, kappa=0.3), tk.RunSettings(t_end=2, method="RK45"),
                             seeds=[0, 1], model=spec(noise=0.01))


IGNORED = [(["--dt", "0.005"], "--dt"), (["--noise", "1e-3", "--method", "Radau"], "--method"),
           (["--delay", "0.5", "--method", "RK45"], "--method"),
           (["--omega-dist", "lorentzian"], "--omega-dist"), (["--omega-seed", "3"],
                                                             "--omega-seed"),
           (["--control-seed", "2"], "--control-seed")]


@pytest.mark.parametrize("cmd", [
    ["simulate", "--n", "50", "--kappa", "0.3", "--b1", "0.5", "--t-end", "2"],
    ["ensemble", "--n", "50", "--kappa", "0.3", "--b1", "0.5", "--t-end", "2"],
    ["sweep", "--n", "50", "--kappa", "0.3", "--t-end", "20", "--grid", "b1=0.1,0.2",
     "--out", "OUT"],
    ["theory", "--q", "1", "--kappa", "0.3", "--b1", "0.5", "--n", "50"],
])
def test_cli_refuses_flags_that_act_on_nothing(cmd, capsys, tmp_path):
    cmd = [str(tmp_path / "s") if c == "OUT" else c for c in cmd]
    for extra, flag in IGNORED:
        if cmd[0] == "theory" and ("--dt" in extra or "--method" in extra):
            continue  # theory has neither flag
        assert main([*cmd, *extra]) == 2, extra
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"error: {flag}:" in err[0] and "not applicable" in err[0]
    assert not (tmp_path / "s").exists()


def test_sweep_over_the_governing_field_accepts_them(tmp_path, capsys):
    """dt with a noise axis, omega_dist with an omega_spread axis, a method with a noise
    axis: the points where the field is non-zero use them."""
    base = ["sweep", "--n", "30", "--kappa", "0.3", "--b1", "0.5", "--t-end", "20",
            "--threads", "--json"]
    assert main([*base, "--grid", "noise=0,1e-4", "--dt", "0.005", "--method", "RK45",
                 "--out", str(tmp_path / "a")]) == 0, capsys.readouterr().err
    assert main([*base, "--grid", "omega_spread=0,1e-3", "--omega-dist", "uniform",
                 "--omega-seed", "2", "--out", str(tmp_path / "b")]) == 0
    capsys.readouterr()
