"""Nystrom CL of general graphons and ``twistkit convergence --graphon``."""

from __future__ import annotations

import json

import numpy as np
import pytest

import twistkit as tk
from twistkit.cli import main
from twistkit.errors import ParameterError
from twistkit.experiments.graphon_convergence import graphon_convergence_study
from twistkit.graphs.graphons import graphon_network, parse_graphon
from twistkit.models.graphon import GraphonContinuumProblem


@pytest.mark.parametrize("text, why", [("x - y", "negative"), ("0*x*y", "identically zero"),
                                       ("1 - max(x, z)", "unknown name"),
                                       ("1/(x - y)", "not finite")])
def test_bad_graphons(text, why):
    with pytest.raises(ParameterError, match=why):
        parse_graphon(text)


def test_nystrom_of_a_translation_invariant_graphon_is_the_fourier_cl():
    """Independent route: the Fourier CL with the exp kernel (analytic multipliers).

    The midpoint Nystrom sum of the periodic kernel exp(-d/ell) (a kink at d = 0) converges as
    O(M^-2) to the convolution.
    """
    p = tk.Params(n=64, q=1, kappa=0.4, sigma=0.4, b1=0.1, b3=0.1)
    graphon = "exp(-min(abs(x - y), 1 - abs(x - y))/0.2)"
    errs = []
    for m in (64, 128, 256):
        nys = GraphonContinuumProblem(p, graphon, m)
        fine = tk.ContinuumProblem(p, 4 * m, "numpy", kernel="exp:0.2")
        xs = fine.x
        v = 0.5 * np.sin(2 * np.pi * xs) + 0.2 * np.cos(6 * np.pi * xs)
        ref = fine.rhs(0.0, v)[2::4]  # the fine grid's points (i + 1/2)/m
        got = nys.rhs(0.0, v[2::4]) + (nys.Omega - fine.Omega)  # frames rotate differently
        errs.append(np.max(np.abs(got - ref)))
        assert nys.target_residual < 1e-12  # translation invariant: the target is exact
    assert errs[0] / errs[1] == pytest.approx(4, rel=0.1)
    assert errs[1] / errs[2] == pytest.approx(4, rel=0.1)


def test_networks_from_a_graphon():
    g = parse_graphon("1 - max(x, y)")
    w = graphon_network(g, 40).dense()
    assert w.shape == (40, 40) and np.allclose(w, w.T)
    assert w[0, 5] == pytest.approx(1 - 5.5 / 40, rel=1e-13)  # linear off the diagonal
    # the diagonal cell holds the kink: 4-point Gauss per direction, O(1e-4) (graphons.py)
    assert w[0, 0] == pytest.approx(1 - 2 / 3 / 40, abs=5e-4)
    r = graphon_network(g, 200, "w-random", graph_seed=3).dense()
    assert set(np.unique(r)) <= {0.0, 1.0}
    assert r.mean() == pytest.approx(w.mean(), abs=0.02)


def test_convergence_on_a_non_translation_invariant_graphon_reports_a_rate():
    p = tk.Params(n=64, q=1, sigma=0.3, b1=0.2, b3=0.1)
    opts = tk.ConvergenceOptions(tk.StudyNetworks(ns=(8, 16, 32)), tk.StudyRuns(t_end=2.0),
                                 tk.ContinuumResolution(modes=128))
    res = graphon_convergence_study(p, "1 - max(x, y)", opts)
    assert res.rate == pytest.approx(1.0, abs=0.1)
    assert res.cl_self_error < 1e-2 * min(res.error)
    assert min(res.target_residual) > 1e-3  # the twisted state is not a solution here
    assert all(abs(b - res.critical_b1_cl) < 0.01 for b in res.critical_b1)


def test_cli_convergence_graphon(capsys):
    assert main(["convergence", "--graphon", "1 - max(x, y)", "--n", "8,16,32", "--t-end", "1",
                 "--modes", "128", "--b1", "0.2", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["graph"] == "graphon-weighted" and 0.8 < d["rate"] < 1.2
    for bad in (["--graphon", "x - y"], ["--graphon", "1 - max(x, y)", "--graph", "ring"],
                ["--graphon", "1 - x*y", "--modes", "100"]):
        assert main(["convergence", *bad, "--n", "8,16"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "Traceback" not in err


def test_low_rank_nystrom_equals_dense():
    p = tk.Params(n=64, q=2, sigma=0.3, b1=0.2, b3=0.1)
    v = np.random.default_rng(0).normal(size=256) * 0.3
    for text, rank in (("0.2 + x*y", 2), ("(1 + cos(2*pi*(x - y)))/2", 3)):
        low = GraphonContinuumProblem(p, text, 256)
        dense = GraphonContinuumProblem(p, text, 256, low_rank=False)
        assert low.coupling.kind == "low-rank" and low.coupling.rank == rank
        assert np.max(np.abs(low.rhs(0.0, v) - dense.rhs(0.0, v))) < 1e-13
        assert low.Omega == pytest.approx(dense.Omega, abs=1e-14)
    assert GraphonContinuumProblem(p, "1 - max(x, y)", 256).coupling.kind == "dense"
    with pytest.raises(ParameterError, match="not low rank"):
        GraphonContinuumProblem(p, "1 - max(x, y)", 256, low_rank=True)


def test_sparse_random_network_from_a_graphon():
    g = parse_graphon("1 - max(x, y)")
    w = graphon_network(g, 400, "sparse-random", graph_seed=1, sparsity=0.25).dense()
    weight = 400**0.25
    assert set(np.unique(w)) <= {0.0, weight}
    assert w.mean() == pytest.approx(graphon_network(g, 400).dense().mean(), rel=0.05)
