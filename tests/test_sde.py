"""The additive-noise SDE solver: options, reproducibility, convergence orders, OU theory."""

from __future__ import annotations

import math

import numpy as np
import pytest

import twistkit as tk
from _ode import ode
from twistkit.errors import ParameterError
from twistkit.solve import sde
from twistkit.solve.forms import FunctionProblem
from twistkit.solve.integrate import Status
from twistkit.solve.sde import (
    SDEOptions,
    coarsen_increments,
    increments,
    normals_from_increments,
    sde_steps,
    solve_sde,
)
from twistkit.theory import robustness as R


class Drift:
    """A drift given by ``rhs`` alone, as a problem of the solver door (no compiled kernel)."""

    backend = "numpy"

    def kernel_spec(self):
        return None

    def feedback_split(self):
        return None


class OU(Drift):
    """``dX = -a X dt + sqrt(2D) dW``: mean ``0`` and variance ``D (1 - e^{-2aT})/a`` from 0."""

    def __init__(self, a: float):
        self.a = a

    def rhs(self, t, y):
        return -self.a * y


class Nonlinear(Drift):
    def rhs(self, t, y):
        return -y + 0.5 * np.sin(2 * y)


def _slope(h, err) -> float:
    return float(np.polyfit(np.log(h), np.log(err), 1)[0])


# ------------------------------------------------------------------ options
@pytest.mark.parametrize("bad", [
    dict(t_end=0.0), dict(dt=-0.1), dict(dt=0.3), dict(D=-1.0), dict(D=float("nan")),
    dict(save_every=0.015), dict(save_every=20.0), dict(seed=-1), dict(seed=1.5),
    dict(scheme="milstein"), dict(dt=20.0),
])
def test_options_reject_bad_values(bad):
    kw = dict(t_end=10.0, dt=0.01, D=0.1, seed=0, save_every=1.0) | bad
    with pytest.raises(ParameterError) as err:
        SDEOptions(**kw)
    assert "\n" not in str(err.value)


def test_options_times():
    o = SDEOptions(t_end=1.0, dt=0.1, save_every=0.3)
    assert o.n_steps == 10 and o.stride == 3
    assert np.allclose(o.t_eval(), [0.0, 0.3, 0.6, 0.9, 1.0])


def test_increments_roundtrip_and_refinement():
    rng = np.random.default_rng(0)
    h = 0.1
    dW, dZ = increments(rng.standard_normal((8, 2, 3)), h)
    assert np.allclose(normals_from_increments(dW, dZ, h)[:, 0], dW / math.sqrt(h))
    w2, z2 = coarsen_increments(dW, dZ, h)
    assert np.allclose(w2, dW[0::2] + dW[1::2])
    # dZ of a linear path W_s = c s is c h^2/2: the coarse step must give c (2h)^2 / 2
    c = 1.7
    w2, z2 = coarsen_increments(np.full((2, 1), c * h), np.full((2, 1), c * h * h / 2), h)
    assert np.allclose(z2, c * (2 * h) ** 2 / 2)


def test_increment_moments():
    h = 0.3
    dW, dZ = increments(np.random.default_rng(1).standard_normal((400_000, 2, 1)), h)
    assert np.var(dZ) == pytest.approx(h**3 / 3, rel=0.01)
    assert np.mean(dW * dZ) == pytest.approx(h**2 / 2, rel=0.01)


# ------------------------------------------------------------------ reproducibility
def _km(n=64, sigma=0.3, backend=None):
    return tk.KuramotoProblem(tk.Params(n=n, q=1, kappa=0.3, sigma=sigma, b1=0.5),
                              backend=backend)


def test_seeded_reproducible_and_chunk_independent(monkeypatch):
    prob = _km()
    o = SDEOptions(t_end=2.0, dt=0.01, D=0.01, seed=3, save_every=0.5)
    a = solve_sde(prob, np.zeros(64), o)
    b = solve_sde(prob, np.zeros(64), o)
    assert a.success and np.array_equal(a.y, b.y) and a.extra["compiled"]
    c = solve_sde(prob, np.zeros(64), o.__class__(**(o.to_dict() | {"seed": 4})))
    assert not np.allclose(a.y[-1], c.y[-1])
    monkeypatch.setattr(sde, "CHUNK_NUMBERS", 2 * 64 * 7)  # 7 steps per chunk
    d = solve_sde(prob, np.zeros(64), o)
    assert np.array_equal(a.y, d.y)


@pytest.mark.parametrize("scheme", sde.SCHEMES)
def test_compiled_equals_numpy_path(scheme):
    o = SDEOptions(t_end=1.0, dt=0.01, D=0.02, seed=1, save_every=0.25, scheme=scheme)
    y0 = 0.1 * np.random.default_rng(0).standard_normal(64)
    fast = solve_sde(_km(), y0, o)
    ref = solve_sde(_km(backend="numpy"), y0, o)
    assert fast.extra["compiled"] and not ref.extra["compiled"]
    assert np.abs(fast.y - ref.y).max() < 1e-12


def test_forcing_and_deterministic_limit():
    """D = 0: SRA1 is a 2nd-order RK; with a constant forcing it converges to the ODE."""
    prob = _km()
    dw = R.frequency_offsets(64, 0.01, seed=2)
    rhs = lambda t, v: prob.rhs(t, v) + dw  # noqa: E731
    ref = ode(rhs, np.zeros(64), np.array([0.0, 2.0]), rtol=1e-12, atol=1e-14).y[-1]
    errs = []
    for dt in (0.1, 0.05):
        o = SDEOptions(t_end=2.0, dt=dt, D=0.0, save_every=2.0)
        errs.append(np.abs(solve_sde(prob, np.zeros(64), o, forcing=dw).y[-1] - ref).max())
    assert 3.0 < errs[0] / errs[1] < 5.0


def test_nonfinite_status():
    class Blow(Drift):
        def rhs(self, t, y):
            return y**3

    sol = solve_sde(Blow(), np.full(3, 2.0), SDEOptions(t_end=5.0, dt=0.1, save_every=0.1))
    assert sol.status is Status.NONFINITE
    assert np.all(np.isfinite(sol.y)) and sol.t[-1] < 5.0


# ------------------------------------------------------------------ convergence orders
EXPECTED_STRONG = {"euler": 1.0, "heun": 1.0, "sra1": 1.5}


@pytest.mark.parametrize("problem", [OU(1.0), Nonlinear()], ids=["OU", "nonlinear"])
def test_strong_order_by_path_refinement(problem):
    T, D, m = 1.0, 0.5, 400
    h0 = T / 2**10
    dW, dZ = increments(np.random.default_rng(2).standard_normal((2**10, 2, m)), h0)
    levels = [(h0, dW, dZ)]
    for _ in range(7):
        h, w, z = levels[-1]
        levels.append((2 * h, *coarsen_increments(w, z, h)))
    y0 = np.full(m, 0.5)
    ref = sde_steps(problem, y0, *levels[0], D, "sra1")
    for scheme, order in EXPECTED_STRONG.items():
        hs, errs = [], []
        for h, w, z in levels[3:]:
            y = sde_steps(problem, y0, h, w, z, D, scheme)
            hs.append(h)
            errs.append(np.sqrt(np.mean((y - ref) ** 2)))
        assert _slope(hs, errs) > order - 0.15, scheme


def test_strong_order_on_the_km():
    """Compiled path, KM with sigma != 0, refined Brownian path."""
    prob = _km(n=32)
    T, D = 1.0, 0.05
    h0 = T / 2**10
    dW, dZ = increments(np.random.default_rng(5).standard_normal((2**10, 2, 32)), h0)
    levels = [(h0, dW, dZ)]
    for _ in range(7):
        h, w, z = levels[-1]
        levels.append((2 * h, *coarsen_increments(w, z, h)))
    y0 = 0.3 * np.random.default_rng(1).standard_normal(32)
    ref = sde_steps(prob, y0, *levels[0], D, "sra1")
    for scheme, order in EXPECTED_STRONG.items():
        hs, errs = [], []
        for h, w, z in levels[3:]:
            hs.append(h)
            errs.append(np.sqrt(np.mean((sde_steps(prob, y0, h, w, z, D, scheme) - ref) ** 2)))
        assert _slope(hs, errs) > order - 0.15, scheme


@pytest.mark.parametrize("scheme,order", [("euler", 1.0), ("heun", 2.0), ("sra1", 2.0)])
def test_weak_order_on_ou(scheme, order):
    """Weak error of E[X_T^2] against the exact OU variance (Monte Carlo, 1e6 paths)."""
    a, D, T, m = 1.0, 0.5, 1.0, 1_000_000
    exact = D * (1 - math.exp(-2 * a * T)) / a
    errs = []
    for k in (2, 4):
        h = T / k
        dW, dZ = increments(np.random.default_rng(1).standard_normal((k, 2, m)), h)
        errs.append(abs(np.mean(sde_steps(OU(a), np.zeros(m), h, dW, dZ, D, scheme) ** 2) - exact))
    # Monte Carlo error of the mean of X^2: sqrt(2/m) exact ~ 9e-4, below the errors here
    assert errs[1] > 5 * math.sqrt(2 / m) * exact
    assert abs(math.log2(errs[0] / errs[1]) - order) < 0.35


# ------------------------------------------------------------------ OU theory on the KM
@pytest.mark.parametrize("sigma", [0.0, 0.4])
def test_msd_matches_ou_prediction_n1000(sigma):
    """Acceptance: simulated mean-square deviation within 5 % of the OU prediction."""
    p = tk.Params(n=1000, q=1, kappa=0.3, sigma=sigma, b1=0.5)
    D = 1e-4
    o = SDEOptions(t_end=100.0, dt=0.02, D=D, seed=11, save_every=0.2)
    sol = solve_sde(tk.KuramotoProblem(p), np.zeros(p.n), o)
    assert sol.success and sol.extra["compiled"]
    msd = float(np.mean(sol.y[sol.t >= 10.0] ** 2))
    pred = R.noise_msd(R.twisted_spectrum(p), D)
    assert abs(msd / pred - 1) < 0.05


def test_output_grid_not_a_multiple_of_save_every():
    prob = _km(n=16)
    o = SDEOptions(t_end=1.0, dt=0.05, D=0.01, seed=2, save_every=0.3)
    sol = solve_sde(prob, np.zeros(16), o)
    assert np.allclose(sol.t, [0.0, 0.3, 0.6, 0.9, 1.0])
    full = solve_sde(prob, np.zeros(16), SDEOptions(t_end=1.0, dt=0.05, D=0.01, seed=2,
                                                    save_every=0.05))
    assert np.array_equal(sol.y, full.y[[0, 6, 12, 18, 20]])


def test_continuum_problem_paths():
    p = tk.Params(q=1, kappa=0.3, sigma=0.3, b1=0.5)
    o = SDEOptions(t_end=0.5, dt=0.01, D=0.01, seed=1, save_every=0.5)
    y0 = 0.05 * np.cos(2 * np.pi * np.arange(64) / 64)
    fast = solve_sde(tk.ContinuumProblem(p, modes=64), y0, o)
    ref = solve_sde(tk.ContinuumProblem(p, modes=64, backend="numpy"), y0, o)
    assert fast.extra["compiled"] and not ref.extra["compiled"]
    assert np.abs(fast.y - ref.y).max() < 1e-12
    big = solve_sde(tk.ContinuumProblem(p, modes=256), np.zeros(256), o)
    assert big.success and not big.extra["compiled"]  # O(n^2) loop avoided: FFT rhs


def test_runs_out_of_all_proportion_are_refused_before_they_start(tmp_path, capsys):
    import twistkit as tk
    from twistkit.cli import main
    from twistkit.errors import ParameterError
    from twistkit.experiments.sweep import plan_sweep
    from twistkit.guards import MIN_S_PER_OSC_EVAL, RUNAWAY_S
    from twistkit.models.perturbations import Perturbations
    from twistkit.models.spec import ModelSpec
    from twistkit.solve.sde import SDEOptions, check_sde_cost, solve_sde

    check_sde_cost(1000, 1000.0, 0.01)  # 1e5 steps of 1000: well within a day
    # the bound: steps * n * MIN_S_PER_OSC_EVAL against a day, either side of it
    edge = RUNAWAY_S / MIN_S_PER_OSC_EVAL  # steps * n at the limit
    check_sde_cost(1000, 0.5 * edge / 1000 * 0.01, 0.01)
    with pytest.raises(ParameterError, match="dt = .* out of proportion"):
        check_sde_cost(1000, 2.0 * edge / 1000 * 0.01, 0.01)
    prob = tk.KuramotoProblem(tk.Params(n=1000, kappa=0.4, b1=0.5))
    with pytest.raises(ParameterError, match="days"):
        solve_sde(prob, np.zeros(1000), SDEOptions(t_end=1000.0, dt=1e-9, D=1.0))
    model = ModelSpec(perturbations=Perturbations(noise=1.0, dt=1e-9))
    with pytest.raises(ParameterError, match="dt"):
        plan_sweep(tk.Params(n=1000, kappa=0.4), tk.RunSettings(t_end=1000.0),
                   {"b1": [0.3, 0.4]}, model)
    out = tmp_path / "run.nc"
    assert main(["simulate", "--noise", "1", "--dt", "1e-9", "--t-end", "1000",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--dt" in err and len(err.strip().splitlines()) == 1 and not out.exists()


def test_max_steps_refuses_more_fixed_steps_up_front():
    from twistkit.models.perturbations import Perturbations
    from twistkit.solve.sde import SDESolver

    solver = SDESolver().configure(Perturbations(noise=1e-3, dt=0.01))
    settings = tk.RunSettings(t_end=100, save_every=10, max_steps=1000)
    with pytest.raises(ParameterError) as e:
        solver.check(settings.t_eval(), settings)
    assert e.value.name == "dt" and "1e+04 fixed steps" in str(e.value)
    ok = settings.replace(max_steps=10_000)
    solver.check(ok.t_eval(), ok)


def test_step_outside_the_stability_region_is_refused():
    prob = tk.KuramotoProblem(tk.Params(n=50, kappa=0.4, b1=0.6, b3=0.5))
    rate = -float(np.linalg.eigvals(prob.jacobian(np.zeros(50))).real.min())
    assert sde.decay_rate(prob, 50) == pytest.approx(rate, rel=1e-2)
    assert sde.decay_rate(prob, 50) <= rate * (1 + 1e-9)
    with pytest.raises(ParameterError) as e:
        solve_sde(prob, np.zeros(50), SDEOptions(t_end=5.0, dt=2.5, D=1e-12, save_every=2.5))
    assert e.value.name == "dt" and "stability region" in str(e.value)
    for scheme in sde.SCHEMES:  # just inside: runs
        ok = SDEOptions(t_end=2.0, dt=1.0, D=0.0, save_every=1.0, scheme=scheme)
        assert solve_sde(prob, np.zeros(50), ok).success


def test_diverging_run_is_not_a_success():
    prob = FunctionProblem(lambda t, y: -0.1 * y - y**3, 3)
    sol = solve_sde(prob, np.full(3, 30.0), SDEOptions(t_end=2.0, dt=1.0, save_every=1.0,
                                                        scheme="euler"))
    assert sol.status is Status.DIVERGED and "dt = 1 is too large" in sol.message
    assert np.all(np.abs(sol.y) <= sde.DIVERGED_BOUND)
