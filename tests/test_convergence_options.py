"""The convergence studies' option objects (ConvergenceOptions, InitialProfile), the shared
finite-n critical gain, and the results of the option API against the old keyword API.

``tests/data/convergence_reference.json`` was written once by the keyword API of
``convergence_study`` / ``graphon_convergence_study`` at commit 48a09a5 (before the options
existed), on small cases; the same inputs through the options must give the same numbers.
"""

from __future__ import annotations

import inspect
import json
import math
from pathlib import Path

import numpy as np
import pytest

import twistkit as tk
from twistkit.errors import ParameterError
from twistkit.experiments.convergence import convergence_study
from twistkit.experiments.convergence_options import (
    ContinuumResolution,
    ConvergenceOptions,
    CriticalGain,
    InitialProfile,
    StudyNetworks,
    StudyRuns,
    check_ns,
    finite_n_critical_gain,
)
from twistkit.experiments.graphon_convergence import graphon_convergence_study
from twistkit.graphs import GraphSpec, make_graph
from twistkit.models.network import KuramotoProblem
from twistkit.theory.spectrum import finite_n_critical_b1

REFERENCE = json.loads((Path(__file__).parent / "data" / "convergence_reference.json")
                       .read_text())["cases"]


def _prof(x):
    return 0.3 * np.sin(2 * np.pi * x) - 0.2 * np.cos(6 * np.pi * x)


PROF = InitialProfile(_prof, "0.3 sin(2 pi x) - 0.2 cos(6 pi x)")
P = tk.Params(q=1, kappa=0.4, sigma=0.5, b1=0.3, b3=0.5)
PG = tk.Params(q=1, sigma=0.3, b1=0.2, b3=0.1)
O = ConvergenceOptions
N, R, C, G = StudyNetworks, StudyRuns, ContinuumResolution, CriticalGain

# the same inputs as the reference file's, through the option objects
CASES = {
    "ring": lambda: convergence_study(P, "ring", O(
        N(ns=[16, 32]), R(t_end=1.0, save_every=0.25),
        C(modes=16, max_modes=64, quad_points=3))),
    "w-random": lambda: convergence_study(P, "w-random", O(
        N(ns=[16, 24], seeds=2, graph_seed=5), R(t_end=1.0), C(modes=16),
        G(max_dense_n=16)), initial=PROF),
    "sparse-random": lambda: convergence_study(P, "sparse-random", O(
        N(ns=[16, 32], sparsity=0.3), R(t_end=1.0, rtol=1e-8, atol=1e-10), C(modes=16),
        G(critical=False))),
    "complete": lambda: convergence_study(P.replace(kappa=0.5), "complete",
                                          O(N(ns=[8, 16]), R(t_end=1.0), C(modes=16))),
    "kernel": lambda: convergence_study(PG, "ring", O(N(ns=(16, 32)), R(t_end=1.0),
                                                      C(modes=32)), kernel="exp:0.2"),
    "graphon-weighted": lambda: graphon_convergence_study(
        PG, "1 - max(x, y)", O(N(ns=(8, 16)), R(t_end=1.0), C(modes=64))),
    "graphon-w-random": lambda: graphon_convergence_study(
        PG, "1 - max(x, y)", O(N(ns=(8, 16), seeds=2, graph_seed=3),
                               R(t_end=1.0, save_every=0.5), C(modes=32), G(critical=False)),
        network="w-random", initial=PROF),
    "graphon-sparse": lambda: graphon_convergence_study(
        PG, "0.2 + x*y", O(N(ns=(8, 16), sparsity=0.25), R(t_end=1.0),
                           critical_gain=G(max_dense_n=8)),
        network="sparse-random"),
}


def _same(got, ref, path="") -> None:
    """Equal structure; floats equal to 1e-14 relative (nan == nan)."""
    if isinstance(ref, dict):
        assert set(got) >= set(ref), path
        for k in ref:
            _same(got[k], ref[k], f"{path}.{k}")
    elif isinstance(ref, list):
        assert isinstance(got, list | tuple) and len(got) == len(ref), path
        for i, (a, b) in enumerate(zip(got, ref, strict=True)):
            _same(a, b, f"{path}[{i}]")
    elif isinstance(ref, float):
        assert isinstance(got, float), (path, got)
        if math.isnan(ref):
            assert math.isnan(got), path
        else:
            assert got == pytest.approx(ref, rel=1e-14, abs=1e-300), path
    else:
        assert got == ref, (path, got, ref)


@pytest.mark.parametrize("name", sorted(CASES))
def test_options_api_reproduces_the_keyword_api(name):
    d = CASES[name]().to_dict()
    assert d["initial"]["name"]  # the profile is recorded (new key: not in the reference)
    _same(d, REFERENCE[name])


def test_the_reference_is_not_trivial():
    # the reference really exercises the dynamics, the seeds and the critical gains
    ring, wr = REFERENCE["ring"], REFERENCE["w-random"]
    assert ring["modes"] == 64 and ring["quad_points"] == 3 and ring["save_every"] == 0.25
    assert wr["seeds"] == 2 and wr["error_nodal_std"][0] > 0  # the two graphs differ
    assert wr["critical_b1"][1] is None and wr["critical_b1"][0] is not None
    assert REFERENCE["graphon-w-random"]["critical_b1"] == [None, None]
    assert REFERENCE["graphon-sparse"]["modes"] == 512  # the default Nystrom M


@pytest.mark.parametrize("field, value", [
    ("ns", [64]), ("ns", [64, 64]), ("ns", [2, 8]), ("ns", [8, "a"]), ("ns", [8, 12.5]),
    ("ns", "128,256"), ("ns", [True, 8]),
    ("t_end", 0), ("t_end", -1.0), ("t_end", "abc"), ("t_end", math.inf), ("t_end", True),
    ("ns", [8, math.inf]), ("seeds", 0), ("seeds", 1.5), ("seeds", math.nan),
    ("max_dense_n", math.inf), ("seeds", True), ("seeds", "2"),
    ("graph_seed", -1), ("sparsity", 0.7), ("sparsity", 0.0), ("sparsity", "x"),
    ("modes", 4), ("modes", 16.5), ("save_every", 0.0), ("save_every", 50.0),
    ("rtol", 0.0), ("atol", 2.0), ("method", "euler"), ("quad_points", 0),
    ("max_modes", 4), ("critical", "yes"), ("max_dense_n", 0),
])
def test_bad_options_raise_one_line_naming_the_field(field, value):
    with pytest.raises(ParameterError) as err:
        ConvergenceOptions().replace(**{field: value})
    name = "n" if field == "ns" else field
    assert err.value.name == name
    text = str(err.value)
    assert "\n" not in text and text.startswith(f"{name} = ")
    assert "--" not in text  # library messages never name CLI flags


def test_options_are_validated_and_normalised():
    o = ConvergenceOptions(N(ns=np.array([256, 64, 128]), seeds=2.0), R(t_end="pi"),
                           C(modes=64.0))
    n, r = o.networks, o.runs
    assert n.ns == (64, 128, 256) and all(type(k) is int for k in n.ns)
    assert r.t_end == pytest.approx(math.pi) and n.seeds == 2 and type(o.resolution.modes) is int
    s = o.settings()
    assert s.save_every == pytest.approx(math.pi / 40) and s.method == "DOP853"
    assert (s.rtol, s.atol) == (1e-10, 1e-12) and s.t_eval()[-1] == o.runs.t_end
    assert o.replace(t_end=2).settings().save_every == 0.05
    with pytest.raises(ParameterError, match="seeds"):
        o.replace(seeds=0)
    with pytest.raises(AttributeError):
        o.runs.t_end = 3.0  # type: ignore[misc]
    assert ConvergenceOptions() == ConvergenceOptions()
    json.dumps(o.to_dict())
    # n > 2 q needs the twist: checked by the studies
    assert o.sizes((8, 16), tk.Params(q=2)) == [64, 128, 256]
    with pytest.raises(ParameterError, match="n > 2 q"):
        ConvergenceOptions(N(ns=(4, 8))).sizes((), tk.Params(q=2))
    assert check_ns((16, 8), 3) == [8, 16]


def test_studies_refuse_what_is_not_an_option_object():
    p = tk.Params()
    with pytest.raises(ParameterError, match="options"):
        convergence_study(p, "ring", {"ns": [16, 32]})  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="initial"):
        convergence_study(p, "ring", O(N(ns=[16, 32])), initial=np.sin)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="initial"):
        graphon_convergence_study(p, "1 - x*y", O(N(ns=[8, 16])),
                                  initial=np.sin)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="n > 2 q"):
        convergence_study(tk.Params(q=3), "ring", O(N(ns=[6, 12])))


@pytest.mark.parametrize("fn", [convergence_study, graphon_convergence_study])
def test_study_signatures_take_option_objects(fn):
    sig = inspect.signature(fn)
    assert len(sig.parameters) <= 8
    assert "options" in sig.parameters and "profile" not in sig.parameters
    assert tk.convergence_study is convergence_study and tk.ConvergenceOptions is O
    assert tk.InitialProfile is InitialProfile


def test_initial_profile():
    g = InitialProfile.from_expr("0.5*cos(2*pi*x) + 0.1")
    x = np.arange(8) / 8
    np.testing.assert_allclose(g(x), 0.5 * np.cos(2 * np.pi * x) + 0.1, rtol=0, atol=1e-15)
    assert g.describe()["name"] == "0.5*cos(2*pi*x) + 0.1"
    assert InitialProfile(lambda x: 0.25)(x).tolist() == [0.25] * 8  # a constant broadcasts
    with pytest.raises(ParameterError, match="initial"):
        InitialProfile.from_expr("sin(2*pi*y)")
    with pytest.raises(ParameterError, match="not callable"):
        InitialProfile(np.zeros(4))  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="no name"):
        InitialProfile(np.sin, "")
    with pytest.raises(ParameterError, match="shape"):
        InitialProfile(lambda x: np.zeros(3), "three")(x)
    with pytest.raises(ParameterError, match="finite"):
        InitialProfile(lambda x: np.full_like(x, np.inf), "inf")(x)
    # the default is the study's default profile: same result with and without it
    opts = O(N(ns=[8, 16]), R(t_end=0.5), C(modes=16, max_modes=32), G(critical=False))
    a = convergence_study(P, "ring", opts).error
    b = convergence_study(P, "ring", opts, initial=InitialProfile()).error
    assert a == b


def test_finite_n_critical_gain_against_the_dense_jacobian():
    # ring: the FFT route equals finite_n_critical_b1 and the eigenvalues of the Jacobian
    p = tk.Params(n=40, q=1, kappa=0.4, sigma=0.5)
    ring = make_graph("ring", 40, 0.4)
    b, mode = finite_n_critical_gain(ring, p, O())
    assert (b, mode) == finite_n_critical_b1(40, 1, 0.4, 0.5)
    eig = np.linalg.eigvals(KuramotoProblem(p).jacobian())
    eig = eig[np.argsort(np.abs(eig))][1:]  # the neutral eigenvalue 0 (mode 1) dropped
    assert b == pytest.approx(eig.real.max(), abs=1e-12)
    # a non-circulant random graph: dense route up to max_dense_n, then None
    cpl = GraphSpec("w-random", graph_seed=2).build(40, 0.4)
    b_r, mode_r = finite_n_critical_gain(cpl, p, O())
    assert mode_r is None and b_r is not None and abs(b_r - b) < 0.2
    assert finite_n_critical_gain(cpl, p, O(critical_gain=G(max_dense_n=39))) == (None, None)
    assert finite_n_critical_gain(ring, p, O(critical_gain=G(critical=False))) == (None, None)


def test_quad_points_are_bounded_before_any_work(capsys):
    from twistkit.cli import main
    from twistkit.errors import ParameterError
    from twistkit.experiments.convergence_options import MAX_QUAD_POINTS, ContinuumResolution

    assert ContinuumResolution(quad_points=MAX_QUAD_POINTS).quad_points == MAX_QUAD_POINTS
    with pytest.raises(ParameterError, match="quad_points"):
        ContinuumResolution(quad_points=MAX_QUAD_POINTS + 1)
    # leggauss(1e9) would solve a 1e9 x 1e9 eigenproblem: refused in the options
    assert main(["convergence", "--n", "128,256", "--quad-points", "1e9"]) == 2
    err = capsys.readouterr().err
    assert "--quad-points" in err and len(err.strip().splitlines()) == 1
