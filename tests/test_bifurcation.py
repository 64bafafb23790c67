"""Tests of twistkit.experiments.bifurcation: theory coefficients, diagrams and the CLI command."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from twistkit import ModelSpec, Params, RunSettings
from twistkit.cli import main
from twistkit.experiments.bifurcation import bifurcation_diagram, predicted_r, theory
from twistkit.experiments.cluster import Execution
from twistkit.experiments.steady import SteadyOptions, run_to_steady_state
from twistkit.theory.normal_form import coefficients
from twistkit.viz.bifurcation import plot_bifurcation


@pytest.mark.parametrize("sigma", [0.0, math.pi / 3])
def test_beta_against_cl_simulations(sigma):
    # Independent route for beta (eq. (23)): the steady amplitude of the CL at two
    # distances mu = b1q - b1, extrapolated linearly in mu to mu = 0, gives 1 / beta.
    q, kappa, b3 = 1, 0.5, 0.5
    co = coefficients(q, kappa, sigma, b3)
    est = []
    for mu in (0.01, 0.005):
        p = Params(n=64, q=q, kappa=kappa, sigma=sigma, b1=co.b1q - mu, b3=b3)
        ss = run_to_steady_state(p, RunSettings(t_end=300),
                                 SteadyOptions(t_max=20000, rtol_r=1e-5, atol_r=1e-9),
                                 ModelSpec("cl", modes=32))
        assert ss.converged
        est.append(mu / ss.r**2)
    beta_num = 2 * est[1] - est[0]
    assert co.beta == pytest.approx(beta_num, rel=0.01)


def test_predicted_r_branches():
    th = theory(2, 0.4, math.pi / 3, 0.5, n=1000)
    r = predicted_r(np.array([th.b1q - 0.01, th.b1q + 0.01]), 2, 0.4, math.pi / 3, 0.5)
    assert r[1] == 0 and r[0] == pytest.approx(math.sqrt(0.01 / th.beta))
    assert np.all(th.r(np.array([th.b1c_n - 1e-3]), finite_n=True) > 0)


def test_bifurcation_diagram_and_plot(tmp_path):
    from matplotlib.figure import Figure

    b1 = [0.40, 0.46, 0.52]  # kappa = 1/2, sigma = 0: b1q = 1/2
    ds = bifurcation_diagram(Params(n=100, q=1, kappa=0.5, b3=0.5), b1, RunSettings(t_end=100),
                             tmp_path / "d", steady=SteadyOptions(t_max=1000),
                             execution=Execution(processes=False, workers=2,
                                                 progress=False)).dataset
    assert ds.attrs["theory_b1q"] == pytest.approx(0.5)
    r = ds.r.values
    assert r[0] > r[1] > 0.05 and r[2] < 1e-5
    expect = np.sqrt((0.5 - np.array(b1[:2])) / ds.attrs["theory_beta"])
    np.testing.assert_allclose(r[:2], expect, rtol=0.1)
    fig = plot_bifurcation(ds)
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert len(ax.lines) >= 3 and ax.get_xlabel() == "$b_1$"


def test_cli_bifurcation(tmp_path, capsys):
    png = tmp_path / "d.png"
    rc = main(["bifurcation", "--q", "1", "--kappa", "1/2", "--b3", "0.5", "--b1",
               "0.40:0.52:2", "--n", "100", "--t-end", "100", "--t-max", "1000",
               "--threads", "--workers", "1", "--out", str(tmp_path / "d"), "--plot",
               str(png), "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["points"] == 2 and out["theory_b1q"] == pytest.approx(0.5)
    assert png.exists() and png.read_bytes()[:4] == b"\x89PNG"
    rc = main(["bifurcation", "--q", "1", "--b1", "0.1:0.2:0", "--out", str(tmp_path / "x")])
    assert rc == 2
