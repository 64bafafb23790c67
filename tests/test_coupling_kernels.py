"""Coupling kernels W(x): parser, Fourier coefficients, graphs, CL plumbing, CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import gamma

import twistkit as tk
from twistkit.cli import main
from twistkit.errors import ParameterError
from twistkit.expressions import parse_expr
from twistkit.graphs import CirculantCoupling, DenseCoupling, RingCoupling
from twistkit.graphs.coupling_kernels import kernel_graph, parse_kernel, read_kernel_file
from twistkit.models.continuum import ContinuumProblem, box_kernel_multipliers
from twistkit.theory.spectrum import box_multiplier


def quad_fourier(f, m: int) -> float:
    """Independent route: QUADPACK's QAWO (cos weight) on [0, 1/2], doubled."""
    return 2 * quad(f, 0, 0.5, weight="cos", wvar=2 * np.pi * m, epsabs=1e-14, limit=400)[0]


def power_fourier(alpha: float, m: int) -> float:
    """int_{-1/2}^{1/2} |x|^-alpha cos(2 pi m x): Gamma-function integral minus a QAWF tail."""
    s = 1 - alpha
    if m == 0:
        return 2 * 0.5**s / s
    b = 2 * np.pi * m
    tail = quad(lambda x: x ** (-alpha), 0.5, np.inf, weight="cos", wvar=b)[0]
    return 2 * (gamma(s) * math.cos(math.pi * s / 2) / b**s - tail)


# ----------------------------------------------------------------------------- parser
def test_parse_expr_variables_array_valued_and_scalar_mode_unchanged():
    x = np.linspace(0, 0.5, 7)
    out = parse_expr("max(exp(-x/0.2), 0.5) + min(x, 0.1)", "k", variables={"x": x})
    assert np.allclose(out, np.maximum(np.exp(-x / 0.2), 0.5) + np.minimum(x, 0.1))
    assert parse_expr("1", "k", variables={"x": x}).shape == x.shape
    assert parse_expr("pi/3") == math.pi / 3
    with pytest.raises(ParameterError, match="unknown name 'y'"):
        parse_expr("x + y", "kernel", variables={"x": x})
    with pytest.raises(ParameterError):
        parse_expr("x", "kappa")  # no variables in scalar mode
    with pytest.raises(ParameterError, match="not finite"):
        parse_expr("1/x", "kernel", variables={"x": x})
    with pytest.raises(ParameterError):
        parse_expr("__import__('os')", "kernel", variables={"x": x})


@pytest.mark.parametrize("text, why", [
    ("-1 - x", "negative"), ("x - 0.2", "negative"), ("0*x", "identically zero"),
    ("log(x)", "not finite"), ("exp(-y)", "unknown name"), ("exp:0", "out of range"),
    ("cos:1.5", "out of range"), ("power:1", "out of range"), ("box:0.7", "out of range"),
    ("gauss:1", "unknown preset"),
])
def test_bad_kernels_raise_parameter_error(text, why):
    with pytest.raises(ParameterError, match=why):
        parse_kernel(text)


# ----------------------------------------------------------------------------- Fourier
@pytest.mark.parametrize("spec", ["exp:0.2", "exp:0.05", "cos:0.8", "cos:-1"])
def test_analytic_fourier_coefficients_match_quadrature(spec):
    k = parse_kernel(spec)
    for m in (0, 1, 2, 3, 7, 40):
        assert k.fourier(m) == pytest.approx(quad_fourier(lambda x: float(k(x)), m), abs=1e-13)


@pytest.mark.parametrize("alpha", [0.5, 0.9, -0.5])
def test_power_law_quadrature_against_gamma_formula(alpha):
    k = parse_kernel(f"power:{alpha}")
    ms = [0, 1, 2, 5, 20]
    got = k.fourier(np.array(ms))
    assert k.fourier_error < 1e-12
    for m, g in zip(ms, got, strict=True):
        ref = power_fourier(alpha, m) if alpha > 0 else quad_fourier(lambda x: x ** -alpha, m)
        assert g == pytest.approx(ref, abs=1e-9)


def test_expression_quadrature_matches_preset_and_states_its_error():
    expr, preset = parse_kernel("exp(-x/0.2)"), parse_kernel("exp:0.2")
    m = np.arange(0, 200)
    assert np.max(np.abs(expr.fourier(m) - preset.fourier(m))) < 1e-13
    assert expr.fourier_error < 1e-13
    other = parse_kernel("exp(-x/0.2)")
    other.fourier(600)  # a larger table first: the values do not depend on the history
    assert np.array_equal(other.fourier(m), expr.fourier(m))
    kinked = parse_kernel("max(0.3 - x, 0)")  # kink inside a panel: the estimate shows it
    kinked.fourier(np.arange(64))
    true = [quad_fourier(lambda x: max(0.3 - x, 0.0), m) for m in range(0, 64, 9)]
    err = np.max(np.abs(kinked.fourier(np.arange(0, 64, 9)) - true))
    assert err <= kinked.fourier_error and kinked.fourier_error > 1e-10


def test_sampled_kernel_is_its_linear_interpolant(tmp_path):
    ref = parse_kernel("exp:0.2")
    errs = []
    for m in (101, 201):
        x = np.linspace(0, 0.5, m)
        path = tmp_path / f"k{m}.txt"
        np.savetxt(path, np.exp(-x / 0.2))
        k = read_kernel_file(path)
        errs.append(np.max(np.abs(k.fourier(np.arange(8)) - ref.fourier(np.arange(8)))))
    # piecewise-linear interpolation: O(h^2), bounded by h^2 max|W''| / 8 (times the length)
    h = 0.5 / 100
    assert errs[0] < h**2 * 25 / 8
    assert errs[0] / errs[1] == pytest.approx(4, rel=0.05)
    two = tmp_path / "two.txt"
    np.savetxt(two, np.c_[[0, 0.2, 0.5], [1, -1, 0]])
    with pytest.raises(ParameterError, match="negative"):
        read_kernel_file(two)


def test_box_preset_is_bit_for_bit_the_existing_box():
    k = parse_kernel("box:0.3")
    m = np.arange(-20, 21)
    assert np.array_equal(k.fourier(m), box_multiplier(m, 0.3))
    assert np.array_equal(k.multipliers(64), box_kernel_multipliers(64, 0.3))
    g = kernel_graph(k, 50)
    assert isinstance(g, RingCoupling) and g.p == 15
    assert kernel_graph("box:0.5", 10).kind == "complete"
    p = tk.Params(n=64, q=1, kappa=0.3, sigma=0.4, b1=0.2)
    assert ContinuumProblem(p, 64, "numpy", kernel=k).Omega == ContinuumProblem(p, 64).Omega


def test_tail_bound_holds():
    for spec in ("exp:0.1", "cos:0.5", "power:0.5", "power:-0.5", "1 + 0.5*sin(2*pi*x)"):
        k = parse_kernel(spec)
        m = np.arange(5, 400)
        vals = np.abs(k.fourier(m))
        bounds = np.array([k.tail_bound(v) for v in m])
        assert np.all(vals <= bounds + 1e-15), spec


# ----------------------------------------------------------------------------- graphs
@pytest.mark.parametrize("spec", ["exp:0.2", "cos:0.8", "power:0.5"])
def test_circulant_fft_coupling_equals_dense(spec):
    g = kernel_graph(spec, 97)
    assert isinstance(g, CirculantCoupling) and g.circulant
    rng = np.random.default_rng(1)
    z = np.exp(1j * rng.uniform(-3, 3, size=(3, 97)))
    assert np.max(np.abs(g.apply(z) - DenseCoupling(g.dense()).apply(z))) < 1e-14
    k = parse_kernel(spec)
    d = np.arange(97)
    assert np.allclose(g.offset_weights()[1:], k(np.minimum(d, 97 - d)[1:] / 97))
    if k.singular:  # the cell average of x^-alpha on |x| < 1/(2n)
        assert g.offset_weights()[0] == pytest.approx(
            97 * quad(lambda x: 2 * x ** -0.5, 0, 1 / 194)[0], rel=1e-10)


def test_kernel_simulations_box_bit_for_bit_and_exact_target():
    p = tk.Params(n=64, q=1, kappa=0.3, sigma=0.4, b1=0.2, b3=0.1)
    s = tk.RunSettings(t_end=5, save_every=1, method="DOP853")
    for model in ("km", "cl"):
        a = tk.simulate(p, s, tk.ModelSpec(model, modes=64))
        b = tk.simulate(p, s, tk.ModelSpec(model, modes=64, kernel="box:0.3"))
        assert np.array_equal(a.v, b.v)
    r = tk.simulate(p, s, tk.ModelSpec(kernel="exp:0.2"))
    assert r.problem.target_residual < 1e-15
    graph = json.loads(r.dataset.attrs["graph"])
    assert graph["kernel"] == "exp:0.2" and graph["kind"] == "kernel"
    assert r.dataset.attrs["kernel"] == "exp:0.2"
    # the twisted state is an exact solution of the CL with any kernel (v stays 0)
    c = tk.simulate(p, s, tk.ModelSpec("cl", modes=64, kernel="exp:0.2"), v0=np.zeros(64))
    assert np.max(np.abs(c.v)) < 1e-12


# ----------------------------------------------------------------------------- CLI
def test_cli_simulate_kernel_and_bad_input(capsys, tmp_path):
    assert main(["simulate", "--kernel", "exp:0.2", "--n", "64", "--t-end", "2", "--b1",
                 "0.2", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["kernel"]["kernel"] == "exp:0.2" and d["target_residual"] < 1e-15
    out = tmp_path / "o.nc"
    for bad in (["--kernel", "x - 0.3"], ["--kernel", "exp(-y)"], ["--kernel", "0*x"],
                ["--kernel", "1/(x - 0.25)"], ["--kernel", "exp:0.2", "--graph", "complete"],
                ["--kernel-file", str(tmp_path / "missing.txt")]):
        assert main(["simulate", *bad, "--n", "32", "--t-end", "1", "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "Traceback" not in err, err
        assert not out.exists()


def test_convergence_study_with_a_kernel():
    from twistkit.experiments.convergence import convergence_study
    from twistkit.theory.kernel_theory import kernel_critical_b1

    p = tk.Params(n=64, q=1, sigma=0.3, b1=0.2, b3=0.1)
    opts = tk.ConvergenceOptions(tk.StudyNetworks(ns=(16, 32, 64)), tk.StudyRuns(t_end=2.0),
                                 tk.ContinuumResolution(modes=64))
    res = convergence_study(p, "ring", opts, kernel="exp:0.2")
    # nodal distance: the Riemann sum of a kernel with a kink at 0 is O(n^-2)
    assert res.rate_nodal == pytest.approx(2.0, abs=0.15)
    assert res.rate == pytest.approx(1.0, abs=0.1)  # the step-function floor
    assert (res.critical_b1_cl, res.critical_mode_cl) == kernel_critical_b1(1, "exp:0.2", 0.3)
    assert res.graph_info["kernel"]["kernel"] == "exp:0.2"
    with pytest.raises(ParameterError):
        convergence_study(p, "w-random", tk.ConvergenceOptions(tk.StudyNetworks(ns=(16, 32))),
                          kernel="exp:0.2")


# ----------------------------------------------------------------------------- checked where used
DIP = "1 - 2*exp(-((x-0.3)*1e5)**2)"  # negative only within about 1e-5 of x = 0.3


def test_kernel_negative_between_check_points_is_refused_where_it_is_used():
    """The 4097-point check misses the dip; the node weights W(d/n) of a network hit it at
    n = 10 (x = 3/10), and the refusal names the kernel, not the graph's weights."""
    k = parse_kernel(DIP)  # the check grid does not see the dip
    with pytest.raises(ParameterError, match=r"negative somewhere.*x = 0\.3.*n = 10") as err:
        k.weights(10)
    assert err.value.name == "kernel"
    with pytest.raises(ParameterError) as err:
        kernel_graph(k, 10)
    assert err.value.name == "kernel"
    assert np.all(k.weights(11) >= 0)  # no node of n = 11 is in the dip: the network is fine


@pytest.mark.parametrize("spec", ["1e308", "1e200", "1e13", "exp(700*x)", "1e300*x"])
def test_kernel_too_strong_or_overflowing_is_refused_naming_it(spec):
    with pytest.raises(ParameterError, match="too strong") as err:
        parse_kernel(spec)
    assert err.value.name == "kernel"


def test_kernel_strength_checked_on_nodes_and_quadrature_and_files(tmp_path):
    # a spike of 1e200 between the check points: its node weight and its quadrature node
    spike = "1 + 1e200*exp(-((x-0.3)*1e6)**2)"
    k = parse_kernel(spike)
    with pytest.raises(ParameterError, match="too strong") as err:
        k.weights(10)
    assert err.value.name == "kernel"
    f = tmp_path / "k308.txt"
    f.write_text("1e308\n1e308\n")
    with pytest.raises(ParameterError, match="too strong") as err:
        read_kernel_file(f)
    assert err.value.name == "kernel_file"
    assert parse_kernel("1e12").weights(10)[0] == 1e12  # the bound itself is accepted


@pytest.mark.parametrize("cmd", [["simulate", "--n", "50", "--t-end", "2"],
                                 ["continue", "--to", "0.3"],
                                 ["ensemble", "--n", "50", "--t-end", "2", "--seeds", "0:1:2"],
                                 ["convergence"], ["theory"]])
@pytest.mark.parametrize("kernel", ["1e308", "1e200"])
def test_cli_kernel_overflow_is_one_line_naming_the_kernel(cmd, kernel, capsys):
    assert main([*cmd, "--kernel", kernel]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "error: --kernel:" in err[0] and "too strong" in err[0], err
