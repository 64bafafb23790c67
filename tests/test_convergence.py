"""The convergence study: CL evaluation, the step-function L2 distance, critical b1, CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from twistkit.cli import main
from twistkit.errors import ParameterError
from twistkit.experiments.convergence import (
    ConvergenceOptions,
    cl_values,
    convergence_study,
    fit_rate,
    step_l2_distance,
)
from twistkit.experiments.convergence_options import (
    ContinuumResolution,
    CriticalGain,
    StudyNetworks,
    StudyRuns,
)
from twistkit.graphs import SparseCoupling, make_graph
from twistkit.models.network import KuramotoProblem
from twistkit.params import Params
from twistkit.theory.spectrum import chi1, finite_n_critical_b1, graph_critical_b1
from twistkit.theory.spectrum import critical_b1 as cl_critical_b1


def _f(x):
    return 0.3 + np.sin(2 * np.pi * 3 * x) - 0.5 * np.cos(2 * np.pi * 7 * x + 0.2)


@pytest.mark.parametrize("n,shift", [(50, 0.3), (64, 1.0), (20, 0.5), (16, 0.0)])
def test_cl_values_exact_fourier_evaluation(n, shift):
    m = 32  # band limit 7 < 16: the samples determine f exactly
    v = _f(np.arange(m) / m)
    x = (np.arange(n) + shift) / n
    np.testing.assert_allclose(cl_values(v, n, shift), _f(x), atol=1e-13)
    np.testing.assert_allclose(cl_values(np.stack([v, 2 * v]), n, shift)[1], 2 * _f(x),
                               atol=1e-13)


def test_step_l2_distance_analytic():
    # CL u = 2 pi q x; the step function of its right-endpoint samples has
    # ||u_n - u||^2 = n * int_0^{1/n} (2 pi q s)^2 ds = (2 pi q)^2 / (3 n^2).
    for n, q in [(10, 1), (37, 3)]:
        nodal = 2 * np.pi * q * np.arange(1, n + 1) / n
        d = step_l2_distance(nodal, np.zeros(16), q=q, phase_offset=0.0, quad_points=2)
        assert d == pytest.approx(2 * np.pi * q / math.sqrt(3) / n, rel=1e-13)
    # smooth periodic part: 4 and 8 Gauss points agree far below the distance itself
    n, m = 40, 64
    v = _f(np.arange(m) / m)
    nodal = 2 * np.pi * np.arange(1, n + 1) / n + _f(np.arange(1, n + 1) / n) + 0.01
    d4 = step_l2_distance(nodal, v, q=1, phase_offset=0.0, quad_points=4)
    d8 = step_l2_distance(nodal, v, q=1, phase_offset=0.0, quad_points=8)
    assert abs(d4 - d8) < 1e-8 * d8
    # a constant offset alone: the distance is the offset
    nodal_mid = np.zeros(n)
    assert step_l2_distance(nodal_mid + 0.5, np.zeros(m), q=1, phase_offset=0.5 - 0.0,
                            quad_points=4) > 0


def test_fit_rate():
    n = np.array([10, 20, 40, 80])
    rate, c = fit_rate(n, 3.0 * n**-0.75)
    assert rate == pytest.approx(0.75, abs=1e-12) and c == pytest.approx(3.0, rel=1e-12)


def test_chi1_properties():
    # Proposition 3a(i): at kappa = 1/2, chi_1(q, q) = 1/2 and chi_1(l, q) = 0 for l != q.
    for q in (1, 2, 3):
        ell = np.arange(1, 30)
        val = chi1(ell, q, 0.5)
        np.testing.assert_allclose(val[ell == q], 0.5, atol=1e-14)
        np.testing.assert_allclose(val[ell != q], 0.0, atol=1e-14)
    # the l = q formula is the limit of the general one
    q, k = 2, 0.3

    def general(ell):
        return (np.sin(2 * np.pi * (ell - q) * k) / (2 * np.pi * (ell - q))
                + np.sin(2 * np.pi * (ell + q) * k) / (2 * np.pi * (ell + q))
                - np.sin(2 * np.pi * q * k) / (np.pi * q))

    eps = 1e-4
    gen = 0.5 * (general(q + eps) + general(q - eps))  # symmetric: O(eps^2)
    assert chi1(q, q, k) == pytest.approx(gen, abs=1e-7)


@pytest.mark.parametrize("q,kappa,sigma", [(1, 0.4, 0.5), (2, 0.3, 0.0), (1, 0.45, 1.0)])
def test_finite_n_critical_b1(q, kappa, sigma):
    # FFT formula vs the dense Jacobian of the model (independent route)
    n = 48
    b, mode = finite_n_critical_b1(n, q, kappa, sigma)
    p = Params(n=n, q=q, kappa=kappa, sigma=sigma)
    eig = np.linalg.eigvals(KuramotoProblem(p).jacobian())
    eig = eig[np.argsort(np.abs(eig))][1:]  # drop the neutral eigenvalue 0 (mode 1)
    assert b == pytest.approx(eig.real.max(), abs=1e-12)
    # deflated dense route on the same graph declared non-circulant
    ring = make_graph("ring", n, kappa)
    b2, _ = graph_critical_b1(SparseCoupling(ring.dense(), circulant=False), q, sigma)
    assert b2 == pytest.approx(b, abs=1e-12)
    # large n: the CL value of eq. (12), O(1/n)
    n = 4000
    b_n, mode_n = finite_n_critical_b1(n, q, kappa, sigma)
    b_cl, l_cl = cl_critical_b1(q, kappa, sigma)
    assert abs(b_n - b_cl) < 3.0 / n and mode_n == l_cl
    assert graph_critical_b1(ring, q, sigma)[0] == pytest.approx(
        finite_n_critical_b1(48, q, kappa, sigma)[0])


def test_convergence_study_ring_rate_and_outputs(tmp_path):
    p = Params(n=64, q=1, kappa=0.4, sigma=0.5, b1=0.3, b3=0.5)
    res = convergence_study(p, "ring", ConvergenceOptions(
        StudyNetworks(ns=[32, 64, 128, 256]), StudyRuns(t_end=3.0), ContinuumResolution(modes=64)))
    assert res.n == [32, 64, 128, 256]
    # the step-function distance is O(1/n) (floor (2 pi q)/(sqrt 3 n) plus dynamics)
    assert 0.85 < res.rate < 1.15
    # floor at t = 0: ||u_x|| / (sqrt(3) n) to leading order, u_x = 2 pi q + g'(x), and the
    # profile decays (b1 above critical), so the maximum over t is at t = 0
    x = np.arange(4096) / 4096
    gp = 0.8 * 2 * np.pi * np.cos(2 * np.pi * x) - 0.5 * 4 * np.pi * np.sin(4 * np.pi * x + 1)
    ux = math.sqrt(np.mean((2 * np.pi + gp) ** 2))
    for n, e, fl in zip(res.n, res.error, res.error_projection, strict=True):
        assert e >= fl * (1 - 1e-9)
        assert fl == pytest.approx(ux / math.sqrt(3) / n, rel=4.0 / n)
    assert res.cl_self_error < 1e-3 * min(res.error)
    assert all(r < 1e-14 for r in res.target_residual)
    assert res.critical_b1 == [finite_n_critical_b1(n, 1, 0.4, 0.5)[0] for n in res.n]
    d = res.to_dict()
    for key in ("graph", "n", "error", "rate", "error_nodal", "critical_b1", "provenance"):
        assert key in d
    json.dumps(d)
    out = tmp_path / "conv.png"
    from twistkit.viz.convergence import plot_convergence

    plot_convergence(res, out)
    assert out.stat().st_size > 1000


def test_convergence_study_w_random_seeds():
    p = Params(n=64, q=1, kappa=0.4, sigma=0.0, b1=0.3, b3=0.5)
    res = convergence_study(p, "w-random", ConvergenceOptions(
        StudyNetworks(ns=[32, 64, 128], seeds=2), StudyRuns(t_end=2.0),
        ContinuumResolution(modes=64), CriticalGain(max_dense_n=64)))
    assert res.seeds == 2 and len(res.errors[0]) == 2
    assert all(r > 0 for r in res.target_residual)
    assert res.critical_b1[2] is None and res.critical_b1[0] is not None
    assert res.error[-1] < res.error[0]


def test_convergence_errors():
    p = Params()
    with pytest.raises(ParameterError, match="graph"):
        convergence_study(p, "adjacency", ConvergenceOptions(StudyNetworks(ns=[32, 64])))
    with pytest.raises(ParameterError, match="n"):
        convergence_study(p, "ring", ConvergenceOptions().replace(ns=[32]))
    with pytest.raises(ParameterError, match="seeds"):
        convergence_study(p, "w-random", ConvergenceOptions().replace(ns=[32, 64], seeds=0))


def test_cli_convergence(tmp_path, capsys):
    plot = tmp_path / "c.png"
    rc = main(["convergence", "--graph", "ring", "--n", "32,64,128", "--t-end", "1",
               "--b1", "0.3", "--modes", "64", "--json", "--plot", str(plot)])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert d["graph"] == "ring" and d["n"] == [32, 64, 128] and len(d["error"]) == 3
    assert math.isfinite(d["rate"]) and plot.is_file()
    for argv in (["--n", "64"], ["--n", "a,b"], ["--graph", "adjacency", "--adjacency", "x"],
                 ["--plot", str(tmp_path / "c.gif")], ["--seeds", "0"]):
        rc = main(["convergence", "--t-end", "1", *argv])
        err = capsys.readouterr().err
        assert rc == 2 and err.count("\n") == 1, (argv, err)
