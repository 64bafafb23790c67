"""Control design (twistkit.design): the exact linear formulas in b1, the admitted sets and
their conflicts, the modulated route below the critical gain, the optimum against the
brute-force search, the basin's sequential decision and the verification by simulation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import twistkit as tk
from twistkit.design import (
    BasinBound,
    DesignOptions,
    DesignProblem,
    NoiseBound,
    Objective,
    Requirements,
    TwistedLinear,
    brute_force,
    critical_gain,
    design,
    verify_design,
)
from twistkit.design.basin import sequential_basin
from twistkit.design.linear import Counter, block_matrices
from twistkit.errors import ParameterError
from twistkit.theory.robustness import (
    control_mask,
    critical_delay,
    dde_generator_eigenvalues,
    jacobian_row,
    lyapunov_msd,
    partial_control_jacobian,
)

Q2 = DesignProblem(tk.Params(n=40, q=2, kappa=0.4))
Q1 = DesignProblem(tk.Params(n=40, q=1, kappa=0.25))


# ----------------------------------------------------------------------------- linear theory
def test_block_critical_delay_is_where_the_dde_generator_crosses_the_axis():
    p = tk.Params(n=8, q=1, kappa=0.3, sigma=0.3)
    lin = TwistedLinear(p, controlled="every:2")
    a = partial_control_jacobian(jacobian_row(p), np.zeros(8, bool), 0.0)
    for b1 in (0.4, 1.5):
        tc = lin.critical_delay(b1)
        b = -b1 * np.diag(control_mask("every:2", 8).astype(float))

        def ab(t, a=a, b=b):
            return max(dde_generator_eigenvalues(a, b, t, N=20).real)

        assert ab(0.99 * tc) < 0 < ab(1.01 * tc)


def test_block_route_with_period_one_block_is_the_per_mode_formula():
    p = tk.Params(n=16, q=1, kappa=0.3, sigma=0.4)
    row = jacobian_row(p)
    blocks = block_matrices(row, 1)
    lam = blocks[:, 0, 0]
    a = TwistedLinear(p).a
    assert max(np.min(np.abs(lam - x)) for x in a) < 1e-12
    th = critical_delay(TwistedLinear(p).a, 0.7)
    assert TwistedLinear(p).critical_delay(0.7) == pytest.approx(th.tau_c, rel=1e-14)


def test_block_noise_variance_is_the_dense_lyapunov_solution():
    p = tk.Params(n=12, q=1, kappa=0.3, sigma=0.3)
    lin = TwistedLinear(p, controlled="every:3")
    mask = control_mask("every:3", 12)
    for b1 in (0.3, 1.2):
        dense = lyapunov_msd(partial_control_jacobian(jacobian_row(p), mask, b1), 0.01)
        assert lin.msd(b1, 0.01) == pytest.approx(dense, rel=1e-10)


def test_evaluations_are_counted():
    c = Counter()
    lin = TwistedLinear(tk.Params(n=20, q=1, kappa=0.3), counter=c)
    lin.abscissa(0.5)
    lin.critical_delay(0.5)
    lin.msd(0.5, 1e-3)
    assert c.counts == {"spectrum": 3} and c.total == 3


# ----------------------------------------------------------------------------- exact sets
def test_margin_boundary_is_the_exact_gain():
    res = design(Q2, Requirements(margin=0.1))
    assert res.b1 == pytest.approx(critical_gain(Q2) + 0.1, abs=1e-10)
    assert res.b3 == 0.0 and res.state == "twisted"
    (m,) = res.requirements
    assert m.name == "margin" and m.slack >= 0 and m.slack < 1e-9


def test_delay_boundary_is_the_exact_critical_delay():
    res = design(Q2, Requirements(margin=0.2, delay_max=1.5))
    tc = critical_delay(TwistedLinear(Q2.params).a, res.b1).tau_c
    assert res.certificate["critical_delay"] == pytest.approx(tc)
    # the delay bound is active above margin 0.22: the optimum sits on it
    hi = design(Q2, Requirements(margin=0.1, delay_max=1.5, b1_max=4.0))
    assert hi.feasible and hi.certificate["critical_delay"] >= 1.5


def test_infeasible_request_names_the_conflict_and_the_gap():
    res = design(Q2, Requirements(margin=0.1, delay_max=1.75))
    assert not res.feasible and res.b1 is None and res.to_dict()["gains"] is None
    (line,) = res.conflicts
    assert line.startswith("margin 0.1 needs b1 >= 0.6222; delay-max 1.75 needs ")
    assert "b1 <= 0.5964" in line and "apart by 0.0258" in line


def test_unreachable_requirement_is_named():
    res = design(Q2, Requirements(margin=0.1, delay_max=3.0))
    assert not res.feasible
    assert res.conflicts[0].startswith("delay-max 3 cannot be met for 0 <= b1 <= 4")


def test_actuator_limit_conflicts_with_margin():
    res = design(Q2, Requirements(margin=0.1, b1_max=0.6))
    assert not res.feasible and "margin 0.1 cannot be met for 0 <= b1 <= 0.6" in \
        res.conflicts[0]


def test_noise_bound_is_met_with_equality():
    res = design(Q2, Requirements(noise=NoiseBound(1e-3, 0.03)))
    assert res.certificate["predicted_rms"] == pytest.approx(0.03, rel=1e-9)
    assert res.certificate["predicted_rms"] <= 0.03 + 1e-15


def test_requirements_are_validated():
    with pytest.raises(ParameterError, match="margin"):
        Requirements(margin=-1)
    with pytest.raises(ParameterError, match="rms_max"):
        NoiseBound(1e-3, 0)
    with pytest.raises(ParameterError, match="basin_min"):
        BasinBound(1.5)
    with pytest.raises(ParameterError, match="controlled"):
        Requirements(controlled="every:2", min_controlled="every")
    with pytest.raises(ParameterError, match="objective"):
        Objective("fastest")
    with pytest.raises(ParameterError, match="b3_scan"):
        DesignOptions(b3_scan=1)


def test_delay_with_an_unsupported_control_set_is_refused():
    prob = DesignProblem(tk.Params(n=20, q=1, kappa=0.25))
    with pytest.raises(ParameterError, match="controlled"):
        design(prob, Requirements(controlled="fraction:0.5", delay_max=1.0))


# ----------------------------------------------------------------------------- brute force
@pytest.mark.parametrize("prob, req", [
    (Q2, Requirements(margin=0.1)),
    (Q2, Requirements(margin=0.1, delay_max=1.5)),
    (Q2, Requirements(noise=NoiseBound(1e-3, 0.03))),
    (Q1, Requirements(margin=0.02, controlled="every:10")),
], ids=["margin", "margin+delay", "noise", "every:10"])
def test_optimum_equals_brute_force_with_20x_fewer_evaluations(prob, req):
    res = design(prob, req)
    bf = brute_force(prob, req)
    assert bf.feasible and res.feasible
    assert res.objective <= bf.objective + 1e-12
    assert abs(res.objective - bf.objective) <= 0.01 * bf.objective
    assert bf.evaluations >= 20 * res.n_evaluations


def test_infeasible_agrees_with_brute_force():
    req = Requirements(margin=0.1, delay_max=1.75)
    assert not design(Q2, req).feasible and not brute_force(Q2, req, grid=21).feasible


def test_min_controlled_every_is_the_largest_feasible_period():
    res = design(Q1, Requirements(margin=0.02, min_controlled="every"))
    assert res.controlled == "every:10"
    # the next larger period dividing n fails
    assert not design(Q1, Requirements(margin=0.02, controlled="every:20")).feasible


def test_min_controlled_fraction_is_the_smallest_count():
    prob = DesignProblem(tk.Params(n=20, q=1, kappa=0.25))
    res = design(prob, Requirements(margin=0.02, min_controlled="fraction"))
    k = round(float(res.controlled.split(":")[1]) * 20)
    assert res.feasible and 1 <= k < 20
    if k > 1:
        fewer = f"fraction:{(k - 1) / 20:.12g}"
        assert not design(prob, Requirements(margin=0.02, controlled=fewer)).feasible


# ----------------------------------------------------------------------------- r_max
def test_r_max_below_the_critical_gain_on_a_supercritical_branch():
    req = Requirements(r_max=0.2, b3_max=2.0)
    res = design(Q2, req, Objective(w=0.02))
    b1c = critical_gain(Q2)
    assert res.state == "modulated" and res.b1 < b1c - 0.05 and res.b3 == pytest.approx(2.0)
    assert res.certificate["r"] <= 0.2 + 1e-12 and res.certificate["r"] > 0.2 - 1e-3
    assert res.certificate["spectral_abscissa"] < 0
    bf = brute_force(Q2, req, Objective(w=0.02), grid=11)
    assert res.objective <= bf.objective + 1e-12


def test_r_max_on_a_subcritical_branch_keeps_the_twisted_state():
    res = design(Q2, Requirements(r_max=0.2, b3_max=0.01), Objective(w=0.02))
    assert res.state == "twisted"
    assert res.b1 == pytest.approx(critical_gain(Q2), abs=1e-8)
    assert all(v is None for _, v in res.boundaries["r_max"][:1])


def test_r_max_costs_b3_when_b3_is_dear():
    res = design(Q2, Requirements(r_max=0.2), Objective(w=1.0))
    assert res.state == "twisted" and res.b3 == 0.0


# ----------------------------------------------------------------------------- basin, verify
def test_basin_decision_stops_as_soon_as_the_interval_decides():
    prob = DesignProblem(tk.Params(n=12, q=1, kappa=1 / 12))
    c = Counter()
    dec = sequential_basin(prob, 1.0, 0.0, BasinBound(0.5, "gaussian:0.1", batch=10),
                           "twisted", c)
    assert dec.met is True and dec.samples == 10 and c.counts["basin sample"] == 10
    assert dec.lo >= 0.5


def test_verify_measures_the_predicted_decay_rate():
    prob = DesignProblem(tk.Params(n=20, q=1, kappa=0.4))
    req = Requirements(margin=0.2)
    res = design(prob, req)
    out = verify_design(prob, req, res)
    assert out["decay_rate"]["error"] <= 0.02 and out["ok"]


def test_result_json_has_the_fields_of_the_schema():
    d = design(Q2, Requirements(margin=0.1, b3_max=1.0)).to_dict()
    assert set(d) >= {"feasible", "gains", "controlled", "objective", "requirements",
                      "certificate", "evaluations", "verify"}
    assert [r["name"] for r in d["requirements"]] == ["margin", "b3_max"]
    assert d["evaluations"] == sum(d["evaluations_by_kind"].values())
    assert math.isfinite(d["objective"])


def test_design_is_deterministic():
    a = design(Q2, Requirements(r_max=0.2, b3_max=1.0), Objective(w=0.02))
    b = design(Q2, dataclasses.replace(Requirements(r_max=0.2, b3_max=1.0)),
               Objective(w=0.02))
    assert a.to_dict() == b.to_dict()


def test_effort_objective_is_minimised_inside_the_admitted_interval():
    from twistkit.design.simulation import control_effort

    prob = DesignProblem(tk.Params(n=20, q=1, kappa=0.4))
    obj = Objective("effort", init="gaussian:0.3", t_end=50)
    res = design(prob, Requirements(margin=0.05, b1_max=1.5), obj)
    lo = design(prob, Requirements(margin=0.05, b1_max=1.5)).b1
    assert res.feasible and lo <= res.b1 <= 1.5 and res.evaluations["simulation"] > 3
    at_lo = control_effort(prob, lo, 0.0, "all", "gaussian:0.3", 50)
    assert res.objective <= at_lo


def test_verify_does_not_measure_a_marginal_decay_rate():
    req = Requirements(r_max=0.2, b3_max=0.01)
    res = design(Q2, req, Objective(w=0.02))
    out = verify_design(Q2, req, res)
    assert out["decay_rate"]["ok"] is None and out["decay_rate"]["measured"] is None
    assert out["simulations"] == 0 and out["ok"] is True
