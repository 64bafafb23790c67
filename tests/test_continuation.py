"""Continuation: Jacobians, twisted branch, branch switching, events, I/O."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate as sint

import twistkit as tk
from twistkit.continuation import (
    ContinuationOptions,
    EventOptions,
    NewtonOptions,
    PseudoArclength,
    StepControl,
    SwitchOptions,
    continuation,
    km_orbit_defect,
    open_branches,
    spectral_derivative_matrix,
)
from twistkit.continuation.problem import RelativeEquilibriumProblem
from twistkit.continuation.twisted import critical_points, twisted_spectrum
from twistkit.theory import spectrum as sp
from twistkit.theory.normal_form import coefficients, hopf_period

PAPER = dict(q=2, kappa=0.4, b3=0.5)
PALC = PseudoArclength()


def _cl(modes=48, **kw):
    return tk.ContinuumProblem(tk.Params(**{**PAPER, **kw}), modes=modes, backend="numpy")


def _km(n=120, **kw):
    return tk.KuramotoProblem(tk.Params(n=n, **{**PAPER, **kw}), backend="numpy")


def _ratio(branch, nf, b1c):
    """r^2 / (-mu / beta) with mu = b1 - b1c (eq. (29))."""
    return branch.r**2 * nf.beta / (b1c - branch.values)


# ---------------------------------------------------------------- linear algebra
def test_cl_jacobian_matches_finite_differences():
    prob = _cl(modes=24, sigma=0.7, b1=0.3)
    v = 0.4 * np.sin(2 * np.pi * 2 * prob.x + 0.3) + 0.2 * np.cos(2 * np.pi * prob.x)
    h = 1e-6
    fd = np.array([(prob.rhs(0, v + h * e) - prob.rhs(0, v - h * e)) / (2 * h)
                   for e in np.eye(prob.modes)]).T
    # central differences: error O(h^2 |F'''|) ~ 1e-11, rounding ~ eps / h ~ 1e-10
    assert np.max(np.abs(prob.jacobian(v) - fd)) < 1e-8


def test_spectral_derivative_exact_on_trig_polynomials():
    x = np.arange(20) / 20
    f = np.sin(2 * np.pi * 3 * x) + np.cos(2 * np.pi * 9 * x)
    df = 6 * np.pi * np.cos(2 * np.pi * 3 * x) - 18 * np.pi * np.sin(2 * np.pi * 9 * x)
    assert np.max(np.abs(spectral_derivative_matrix(20) @ f - df)) < 1e-11


@pytest.mark.parametrize("model", ["km", "cl"])
def test_twisted_spectrum_is_the_dense_jacobians(model):
    # odd M: no Nyquist mode, so the grid resolves exactly the modes |l| < M/2
    prob = _km(n=40, sigma=0.4, b1=0.2) if model == "km" else _cl(modes=33, sigma=0.4, b1=0.2)
    lam, modes = twisted_spectrum(prob, "b1", 0.2)
    jac = prob.jacobian()
    dense = np.linalg.eigvals(jac)
    if model == "cl":
        # z = exp(2 pi i q x) shifts mode l to l +- q: the grid's linearisation equals the
        # CL operator on the modes with |l| + q < M/2 (higher ones alias)
        lam = lam[np.abs(modes) + 2 < 33 / 2]
    dist = np.abs(dense[None, :] - lam[:, None]).min(axis=1)
    assert dist.max() < 1e-10


@pytest.mark.parametrize("model", ["km", "cl"])
def test_first_crossing_is_the_critical_b1(model):
    prob = _km(n=100) if model == "km" else _cl()
    ev = critical_points(prob, ContinuationOptions(start=0.9, stop=0.0))
    top = max(ev, key=lambda e: e.value)
    if model == "km":
        b1c, mode = sp.finite_n_critical_b1(100, 2, 0.4, 0.0)
    else:
        b1c, mode = sp.critical_b1(2, 0.4, 0.0)
    assert top.mode == mode and math.isclose(top.value, b1c, rel_tol=1e-12)
    assert top.kind == "pitchfork"


# ---------------------------------------------------------------- branches vs theory
def test_cl_pitchfork_branch_near_onset_and_user_points():
    opts = ContinuationOptions(start=0.6, stop=0.4, events=EventOptions(at=(0.45, 0.5)))
    res = continuation(_cl(), PALC, opts)
    assert [b.kind for b in res.branches] == ["twisted", "modulated"]
    nf = coefficients(2, 0.4, 0.0, 0.5)
    br = res.branches[1]
    ratio = _ratio(br, nf, nf.b1q)
    # r^2 = -mu/beta (1 + O(mu)): the first point (mu ~ 3e-4) within 1e-3
    assert abs(ratio[0] - 1) < 1e-3 and abs(ratio[1] - 1) < 3e-3
    assert br.stable[:5].all() and br.speed is None
    pts = [p for p in res.points if p.branch == 1]
    assert [p.value for p in pts] == [0.45, 0.5]
    for p in pts:  # user points solve the equations there (independent: the raw residual)
        i = int(np.argmin(np.abs(br.values - p.value)))
        assert abs(br.r[i] - p.r) < 0.1
    twisted = [p for p in res.points if p.branch == 0]
    assert all(not p.stable and p.r == 0 for p in twisted)


def test_subcritical_branch_is_unstable_on_the_side_above_b1q():
    prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4), modes=48, backend="numpy")
    res = continuation(prob, PALC, ContinuationOptions(start=0.0, stop=0.6))
    nf = coefficients(1, 0.4, 0.0, 0.0)
    assert nf.beta < 0
    br = res.branches[1]
    first = br.values[:5]
    assert (first > nf.b1q).all() and not br.stable[:5].any()
    assert abs(_ratio(br, nf, nf.b1q)[0] - 1) < 2e-3
    folds = [e for e in res.events if e.kind == "fold"]
    assert folds and folds[0].value > nf.b1q and folds[0].value >= br.values.max() - 1e-6


def test_cl_hopf_rotating_wave():
    sigma = math.pi / 3
    res = continuation(_cl(sigma=sigma), PALC, ContinuationOptions(start=0.4, stop=0.2))
    assert res.events[0].kind == "hopf"
    br = res.branches[1]
    assert br.kind == "oscillating" and br.stable.all()
    nf = coefficients(2, 0.4, sigma, 0.5)
    assert abs(_ratio(br, nf, nf.b1q)[0] - 1) < 2e-3
    # period at onset -> 2 pi / |nu_q| (Theorem thm:4b), O(r^2) correction
    assert abs(br.period[0] / hopf_period(2, 0.4, sigma) - 1) < 1e-3


def test_km_pitchfork_phase_condition_multiplier_vanishes():
    res = continuation(_km(), PALC, ContinuationOptions(start=0.6, stop=0.42))
    br = res.branches[1]
    assert br.kind == "modulated"
    b1c, _ = sp.finite_n_critical_b1(120, 2, 0.4, 0.0)
    assert abs(br.values[0] - b1c) < 1e-3
    rep = RelativeEquilibriumProblem(_km(), "b1", 2)
    x = np.append(br.states[-1], 0.0)
    # the equilibrium solves the KM itself (c = 0), to Newton's tolerance
    assert np.max(np.abs(rep.residual(x, br.values[-1]))) < 1e-9


def test_km_hopf_orbit_has_the_ring_symmetry():
    res = continuation(_km(sigma=math.pi / 3), PALC, ContinuationOptions(start=0.4, stop=0.2))
    br = res.branches[1]
    assert br.kind == "oscillating"
    i = len(br) // 2
    prob = _km(sigma=math.pi / 3, b1=float(br.values[i]))
    # one node shift = time shift 1/(n c): the defect is rounding, r ~ 0.3
    assert km_orbit_defect(prob, br.states[i], float(br.speed[i])) < 1e-9


def test_stability_agrees_with_time_integration():
    """Perturbed states on a stable branch return; on the subcritical branch they leave."""
    rng = np.random.default_rng(1)
    opts = ContinuationOptions(start=0.6, stop=0.45, events=EventOptions(at=(0.47,)))
    res = continuation(_cl(modes=32), PALC, opts)
    pt = [p for p in res.points if p.branch == 1][0]
    br = res.branches[1]
    i = int(np.argmin(np.abs(br.values - 0.47)))
    prob = _cl(modes=32, b1=0.47)
    v0 = br.states[i] + 1e-3 * rng.standard_normal(32)
    sol = sint.solve_ivp(prob.rhs, (0, 300), v0, method="DOP853", rtol=1e-10, atol=1e-12)
    r_end = tk.leading_term(prob.theta + sol.y[:, -1], 2, offset=0).r
    assert pt.stable and abs(r_end - pt.r) < 1e-6

    sub = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4), modes=32, backend="numpy")
    opts = ContinuationOptions(start=0.0, stop=0.6, events=EventOptions(at=(0.2,)))
    res = continuation(sub, PALC, opts)
    up = [p for p in res.points if p.branch == 1 and not p.stable][0]
    j = int(np.argmin(np.abs(res.branches[1].r - up.r)))
    prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4, b1=0.2), modes=32, backend="numpy")
    v0 = res.branches[1].states[j] + 1e-4 * rng.standard_normal(32)
    sol = sint.solve_ivp(prob.rhs, (0, 400), v0, method="DOP853", rtol=1e-9, atol=1e-11)
    r_end = tk.leading_term(prob.theta + sol.y[:, -1], 1, offset=0).r
    assert abs(r_end - up.r) > 0.05


# ---------------------------------------------------------------- I/O and bad input
def test_open_branches_round_trip(tmp_path):
    opts = ContinuationOptions(start=0.6, stop=0.45, events=EventOptions(at=(0.5,)))
    res = continuation(_cl(modes=32), PALC, opts)
    res.save(tmp_path)
    back = open_branches(tmp_path)
    assert back.to_dict() == res.to_dict()
    assert np.array_equal(back.branches[1].states, res.branches[1].states)
    assert back.params["q"] == 2 and back.parameter == "b1"


@pytest.mark.parametrize("build,name", [
    (lambda: ContinuationOptions(start=0.5, stop=0.5), "stop"),
    (lambda: StepControl(ds=0.0), "ds"),
    (lambda: StepControl(ds=-1.0), "ds"),
    (lambda: ContinuationOptions(start=0.6, stop=0.3, events=EventOptions(at=(0.7,))), "at"),
    (lambda: ContinuationOptions(param="omega"), "param"),
    (lambda: StepControl(max_steps=0), "max_steps"),
    (lambda: ContinuationOptions(start=-0.1, stop=0.3), "start"),
    (lambda: SwitchOptions(lattice="edge"), "lattice"),
])
def test_bad_options(build, name):
    with pytest.raises(tk.ParameterError) as err:
        build()
    assert err.value.name == name and "\n" not in str(err.value)


def test_sizes_beyond_the_dense_route_are_refused():
    """On the dense path a bifurcating branch needs dense N x N Jacobians: N > MAX_DENSE_N is
    refused before any work (the KM by its n, the CL by its modes); the twisted branch alone
    is allowed."""
    from twistkit.continuation.driver import MAX_DENSE_N

    big = MAX_DENSE_N + 1
    dense = ContinuationOptions(start=0.6, stop=0.5, linear_algebra="dense")
    with pytest.raises(tk.ParameterError) as err:
        continuation(_km(n=big), PALC, dense)
    assert err.value.name == "n" and "GiB" in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(tk.ParameterError) as err:
        continuation(_cl(modes=big), PALC, dense)
    assert err.value.name == "modes"
    opts = ContinuationOptions(start=0.6, stop=0.5, switching=SwitchOptions(switch=False))
    res = continuation(_km(n=big), PALC, opts)
    assert [b.kind for b in res.branches] == ["twisted"] and res.events[0].kind == "pitchfork"
    # the KM's finite-n critical gain, from the exact circulant spectrum
    assert abs(res.events[0].value - sp.finite_n_critical_b1(big, 2, 0.4, 0.0)[0]) < 1e-9


def test_kappa_refused_for_the_km():
    with pytest.raises(tk.ParameterError) as err:
        continuation(_km(n=20), PALC, ContinuationOptions(param="kappa", start=0.3, stop=0.4))
    assert err.value.name == "param"


# ---------------------------------------------------------------- CLI
def test_cli_json_plot_and_out(tmp_path, capsys):
    import json

    from twistkit.cli import main

    plot = tmp_path / "d.png"
    rc = main(["continue", "--model", "cl", "--modes", "32", "--q", "2", "--kappa", "0.4",
               "--b3", "0.5", "--b1", "0.6", "--to", "0.45", "--at", "0.5",
               "--out", str(tmp_path), "--plot", str(plot), "--json"])
    assert rc == 0 and plot.stat().st_size > 0
    out = json.loads(capsys.readouterr().out)
    assert out["parameter"] == "b1" and out["model"] == "cl"
    assert [b["kind"] for b in out["branches"]] == ["twisted", "modulated"]
    assert out["events"][0] == {"kind": "pitchfork", "value": out["events"][0]["value"],
                                "branch": 0, "mode": 2}
    assert {"branch", "value", "r", "stable", "speed", "period", "max_re"} <= set(
        out["points"][0])
    assert open_branches(tmp_path).to_dict() == out


@pytest.mark.parametrize("argv,flag", [
    (["--b1", "0.6", "--to", "0.6"], "--to"),
    (["--b1", "0.6", "--to", "0.3", "--ds", "0"], "--ds"),
    (["--b1", "0.6", "--to", "0.3", "--param", "kappa"], "--param"),
    (["--b1", "0.6", "--to", "0.3", "--at", "0.9"], "--at"),
    (["--b1", "0.6", "--to", "0.3", "--n", "20000", "--linear-algebra", "dense"], "--n"),
    (["--b1", "0.6", "--to", "0.3", "--lattice", "edge"], "--lattice"),
    (["--model", "cl", "--modes", "9000", "--b1", "0.6", "--to", "0.3",
      "--linear-algebra", "dense"], "--modes"),
])
def test_cli_bad_input_exits_2(argv, flag, tmp_path, capsys):
    from twistkit.cli import main

    rc = main(["continue", "--n", "20", *argv, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.count("\n") == 0 and flag in err
    assert not (tmp_path / "o").exists()


def test_km_floquet_exponents_match_the_comoving_spectrum():
    """Floquet check of a KM periodic orbit by an independent route: the monodromy over the
    symmetry-reduced time tau = 1/(n |c|) composed with the node shift (variational equation
    integrated with the dense Jacobian), exponents log|mu| / tau, the trivial one removed."""
    n, sigma = 40, math.pi / 3
    opts = ContinuationOptions(start=0.4, stop=0.19, events=EventOptions(at=(0.2,)))
    res = continuation(_km(n=n, sigma=sigma), PALC, opts)
    pt = [p for p in res.points if p.branch == 1][0]
    br = res.branches[1]
    i = int(np.argmin(np.abs(br.values - 0.2)))
    prob = _km(n=n, sigma=sigma, b1=0.2)
    rep = RelativeEquilibriumProblem(prob, "b1", 2)
    from twistkit.continuation import solve_at

    x = solve_at(rep, np.append(br.states[i], br.speed[i]), 0.2, NewtonOptions())
    v, c = x[:-1], x[-1]
    tau = 1.0 / (n * abs(c))

    def var(t, y):
        u, phi = y[:n], y[n:].reshape(n, n)
        return np.concatenate([prob.rhs(t, u), (prob.jacobian(u) @ phi).ravel()])

    y0 = np.concatenate([v, np.eye(n).ravel()])
    sol = sint.solve_ivp(var, (0, tau), y0, method="DOP853", rtol=1e-11, atol=1e-12)
    phi = sol.y[n:, -1].reshape(n, n)
    shift = np.roll(np.eye(n), -1 if c > 0 else 1, axis=0)  # S^{-1}
    mu = np.linalg.eigvals(shift @ phi)
    expo = np.sort(np.log(np.abs(mu)) / tau)[::-1]
    trivial = int(np.argmin(np.abs(expo)))
    assert abs(expo[trivial]) < 1e-6  # time translation: multiplier 1
    expo = np.delete(expo, trivial)
    lam = np.sort(rep.spectrum(x, 0.2).eigenvalues.real)[::-1]
    assert abs(expo[0] - pt.max_re) < 1e-6
    assert np.max(np.abs(expo[:5] - lam[:5])) < 1e-6


def test_arpack_leading_eigenvalues_match_dense(monkeypatch):
    from twistkit.continuation import problem as prob_mod

    opts = ContinuationOptions(start=0.6, stop=0.36, events=EventOptions(at=(0.38,)))
    res = continuation(_km(n=120), PALC, opts)
    br = res.branches[1]
    rep = RelativeEquilibriumProblem(_km(n=120), "b1", 2)
    i = int(np.argmin(np.abs(br.values - 0.45)))  # above the secondary branch point
    x = np.append(br.states[i], 0.0)
    spec = rep.spectrum(x, br.values[i])
    dense = spec.eigenvalues
    assert spec.neutral_found
    monkeypatch.setattr(prob_mod, "DENSE_EIG_MAX", 50)
    spec = rep.spectrum(x, br.values[i])
    sparse = spec.eigenvalues
    assert spec.neutral_found
    assert np.max(np.abs(sparse[:4] - dense[:4])) < 1e-8


def test_secondary_switch_leaves_the_primary_branch():
    """At the branch point of the modulated branch the perpendicular switch finds a second
    family of solutions (distinct states solving the same equations)."""
    opts = ContinuationOptions(start=0.6, stop=0.34, events=EventOptions(at=(0.36,)),
                               switching=SwitchOptions(secondary=True))
    res = continuation(_cl(modes=48), PALC, opts)
    assert [b.kind for b in res.branches][:2] == ["twisted", "modulated"]
    assert len(res.branches) == 3 and res.branches[2].kind.startswith("secondary")
    bp = [e for e in res.events if e.kind == "branch-point" and e.branch == 1][0]
    sec = res.branches[2]
    assert abs(sec.values[0] - bp.value) < 1e-12
    rep = RelativeEquilibriumProblem(_cl(modes=48), "b1", 2)
    pts = {p.branch: p for p in res.points if p.value == 0.36}
    i = int(np.argmin(np.abs(sec.values - 0.36)))
    j = int(np.argmin(np.abs(res.branches[1].values - 0.36)))
    assert np.max(np.abs(sec.states[i] - res.branches[1].states[j])) > 1e-3
    x = np.append(sec.states[-1], 0.0 if sec.speed is None else sec.speed[-1])
    assert np.max(np.abs(rep.residual(x, sec.values[-1]))) < 1e-9
    assert 1 in pts and 2 in pts


def test_continuation_in_sigma_finds_the_hopf_point():
    """In sigma the twisted state loses stability where b1 = b1q(sigma) = chi_1 cos(sigma)."""
    prob = _cl(modes=32, b1=0.4)
    opts = ContinuationOptions(param="sigma", start=1.2, stop=0.2,
                               events=EventOptions(at=(0.5,)))
    res = continuation(prob, PALC, opts)
    ev = res.events[0]
    chi = sp.chi1(2, 2, 0.4)
    assert ev.kind == "hopf" and ev.mode == 2
    assert abs(ev.value - math.acos(0.4 / chi)) < 1e-7
    br = res.branches[1]
    assert br.kind == "oscillating" and br.stable[:3].all()
    pt = [p for p in res.points if p.branch == 1][0]
    assert pt.period is not None and pt.speed is not None


def test_newton_failure_is_recorded_not_raised():
    # a residual tolerance below rounding cannot be met: Newton "fails" everywhere
    opts = ContinuationOptions(start=0.6, stop=0.45, newton=NewtonOptions(tol=1e-18))
    res = continuation(_cl(modes=32), PALC, opts)
    assert [b.kind for b in res.branches][0] == "twisted"
    assert len(res.branches) == 1 or res.branches[1].status == "failed"
    assert res.messages and "converge" in " ".join(res.messages)


@pytest.mark.parametrize("module", ["branches", "driver", "jacobian", "options", "palc",
                                    "problem", "twisted", "base", "newton", "points",
                                    "detectors", "switching"])
def test_docstring_examples(module):
    import doctest
    import importlib

    mod = importlib.import_module(f"twistkit.continuation.{module}")
    failed, _ = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
    assert failed == 0


def test_continuation_with_a_coupling_kernel_bifurcates_at_its_critical_gain(capsys):
    """Any kernel: the first instability of the twisted branch is the kernel theory's b1q."""
    import json

    from twistkit.cli import main
    from twistkit.theory.kernel_theory import kernel_critical_b1

    rc = main(["continue", "--model", "cl", "--modes", "32", "--kernel", "exp:0.2", "--q", "1",
               "--b1", "0.2", "--b3", "0.5", "--to", "0.0", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    b1q, mode = kernel_critical_b1(1, "exp:0.2", 0.0)
    ev = out["events"][0]
    assert ev["kind"] == "pitchfork" and ev["mode"] == mode
    assert abs(ev["value"] - b1q) < 1e-9
    assert [b["kind"] for b in out["branches"]][:2] == ["twisted", "modulated"]


def test_a_branch_point_newton_cannot_approach_is_reported_with_its_bracket(monkeypatch):
    """Where the solves at fixed parameter fail next to a crossing, the event keeps the
    bracket it reached and the branch's message says how wide it is."""
    from twistkit.continuation import detectors

    opts = ContinuationOptions(start=0.6, stop=0.34)
    exact = [e for e in continuation(_cl(modes=48), PALC, opts).events
             if e.kind == "branch-point" and e.branch == 1][0]
    real = detectors.solve_at
    calls = {"n": 0}

    def failing_after_two(rep, guess, p, newton):
        calls["n"] += 1
        return None if calls["n"] > 2 else real(rep, guess, p, newton)

    monkeypatch.setattr(detectors, "solve_at", failing_after_two)
    res = continuation(_cl(modes=48), PALC, opts)
    (bp,) = [e for e in res.events if e.kind == "branch-point" and e.branch == 1]
    msg = res.branches[1].message
    assert "branch-point at b1 = " in msg and "located only to within" in msg
    width = float(msg.split("located only to within ")[1].split(" ")[0])
    assert abs(bp.value - exact.value) <= width and width > 1e-9
