"""The matrix-free linear algebra of continuation against the dense one: products,
preconditioner, agreement on every branch type, the automatic choice, no dense matrices."""

from __future__ import annotations

import numpy as np
import pytest

import twistkit as tk
from twistkit.continuation import (
    ContinuationOptions,
    EventOptions,
    PseudoArclength,
    SwitchOptions,
    continuation,
)
from twistkit.continuation.base import NewtonOptions, StepControl
from twistkit.continuation.linalg import (
    CROSSOVER_N,
    DenseJacobianError,
    linear_algebra_for,
)
from twistkit.continuation.linalg.dense import DenseLinearAlgebra
from twistkit.continuation.linalg.fold import fold_gradient
from twistkit.continuation.linalg.matrix_free import MatrixFreeLinearAlgebra
from twistkit.continuation.linalg.operators import (
    BlochBlock,
    Linearisation,
    circulant_symbol,
    essential_edge,
    symmetric_part_matvec,
)
from twistkit.continuation.newton import solve_at
from twistkit.continuation.problem import RelativeEquilibriumProblem
from twistkit.errors import ParameterError
from twistkit.theory import spectrum as sp

PI3 = np.pi / 3
TIGHT = NewtonOptions(tol=1e-12, maxiter=16)


def _km(n=60, q=2, sigma=0.0, b3=0.5, b1=0.4):
    return tk.KuramotoProblem(tk.Params(n=n, q=q, kappa=0.4, sigma=sigma, b1=b1, b3=b3),
                              backend="numpy")


def _cl(modes=64, sigma=0.0):
    return tk.ContinuumProblem(tk.Params(q=2, kappa=0.4, sigma=sigma, b1=0.4, b3=0.5),
                               modes=modes, backend="numpy")


@pytest.mark.parametrize("prob", [_km(sigma=0.0), _km(sigma=1.0), _cl(sigma=1.0)])
def test_linearisation_is_the_dense_comoving_jacobian(prob):
    rep = RelativeEquilibriumProblem(prob, "b1", 2)
    x = rep.x_nodes
    v = 0.4 * np.sin(4 * np.pi * x) + 0.1 * np.cos(2 * np.pi * x)
    c, p = 0.03, 0.35  # p != the base b1: the gain shift enters
    gx, _ = rep.jacobian(np.append(v, c), p)
    a = gx[:-1, :-1]
    eye = np.eye(rep.n)
    lin = Linearisation(rep, v, c, p)
    assert np.max(np.abs(np.column_stack([lin(e) for e in eye]) - a)) < 1e-12
    sym = np.column_stack([symmetric_part_matvec(rep, v, p, e) for e in eye])
    a0 = rep.jacobian(np.append(v, 0.0), p)[0][:-1, :-1]
    assert np.max(np.abs(sym - 0.5 * (a0 + a0.T))) < 1e-12


@pytest.mark.parametrize("sigma", [0.0, 1.0])
def test_circulant_symbol_at_the_twisted_state_is_its_exact_spectrum(sigma):
    prob = _km(n=50, sigma=sigma)
    rep = RelativeEquilibriumProblem(prob, "b1", 2)
    lam = circulant_symbol(rep, np.zeros(50), 0.0, 0.3)
    exact = sp.circulant_eigenvalues(prob.circulant_row(), 2, sigma, 0.3)
    assert np.max(np.abs(lam - exact)) < 1e-12


def test_bloch_block_eigenvalues_are_those_of_the_matrix():
    rep = RelativeEquilibriumProblem(_km(n=60), "b1", 2)
    v = 0.3 * np.sin(4 * np.pi * rep.x_nodes)
    lin = Linearisation(rep, v, 0.0, 0.4)
    a = rep.jacobian(np.append(v, 0.0), 0.4)[0][:-1, :-1]
    both = []
    for j in (0, 1):
        blk = BlochBlock(60, 30, j)
        op = blk.operator(lin)
        b = np.column_stack([op.matvec(e) for e in np.eye(30)])
        both.append(np.linalg.eigvalsh(0.5 * (b + b.T)))
    assert np.allclose(np.sort(np.concatenate(both)), np.linalg.eigvalsh(a), atol=1e-12)
    # the edge of the diagonal part bounds the cluster of the ring's eigenvalues from above
    assert essential_edge(rep, v, 0.4) < float(np.max(np.linalg.eigvalsh(a)))


def _pair(prob, opts_kw):
    out = []
    for la in ("dense", "matrix-free"):
        opts = ContinuationOptions(**opts_kw, newton=TIGHT, linear_algebra=la)
        out.append(continuation(prob, PseudoArclength(), opts))
    return out


CASES = {
    # modulated (sigma = 0), supercritical q = 2
    "modulated": (_km(n=300), dict(start=0.6, stop=0.4,
                                   events=EventOptions(at=(0.45, 0.5)))),
    # oscillating (sigma = pi/3): rotating waves of the KM, Arnoldi with shift-invert
    "oscillating": (_km(n=80, sigma=PI3), dict(start=0.3, stop=0.2,
                                                step=StepControl(ds=0.02, max_steps=8),
                                                 events=EventOptions(at=(0.25,)))),
    # subcritical (q = 1, b3 = 0), through its fold
    "subcritical": (_km(n=200, q=1, b3=0.0), dict(start=0.05, stop=0.4,
                                                 events=EventOptions(at=(0.15,)))),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_dense_and_matrix_free_paths_agree(case):
    prob, kw = CASES[case]
    dense, free = _pair(prob, kw)
    assert [b.kind for b in dense.branches] == [b.kind for b in free.branches]
    assert len(dense.branches) == 2
    assert free.params["linear_algebra"] == "matrix-free"
    # in order: a branch through a fold passes a user value twice
    pd, pm = dense.points, free.points
    assert [(u.branch, u.value) for u in pd] == [(u.branch, u.value) for u in pm]
    assert any(u.branch == 1 for u in pd)
    for a, b in zip(pd, pm, strict=True):
        assert abs(a.r - b.r) < 1e-9
        assert abs(a.max_re - b.max_re) < 1e-8
        assert a.stable == b.stable
    assert [e.kind for e in dense.events] == [e.kind for e in free.events]
    for a, b in zip(dense.events, free.events, strict=True):
        # folds by Newton on the minimally augmented system on both paths
        assert abs(a.value - b.value) < 1e-9


def test_user_points_beside_a_fold_are_solved_on_both_sides():
    # 0.3082 lies 2.8e-4 below the fold (0.30848) and inside a traced segment on each side
    prob, kw = CASES["subcritical"]
    dense, free = _pair(prob, dict(kw, events=EventOptions(at=(0.3082,))))
    for res in (dense, free):
        near = sorted(u.r for u in res.points if u.branch == 1 and u.value == 0.3082)
        assert len(near) == 2 and near[1] - near[0] > 0.02
    rd = sorted(u.r for u in dense.points if u.branch == 1)
    rf = sorted(u.r for u in free.points if u.branch == 1)
    assert np.max(np.abs(np.subtract(rd, rf))) < 1e-9


@pytest.mark.parametrize("sigma", [0.0, 1.0])
def test_fold_test_function_derivatives_are_those_of_the_dense_jacobian(sigma):
    prob = _km(n=40, q=1, sigma=sigma, b3=0.3)
    for param in ("b1", "b3", "sigma"):
        dense = RelativeEquilibriumProblem(prob, param, 1)
        free = RelativeEquilibriumProblem(prob, param, 1, linalg=MatrixFreeLinearAlgebra())
        rng = np.random.default_rng(3)
        v = 0.4 * np.sin(2 * np.pi * free.x_nodes) + 0.1 * rng.standard_normal(40)
        p = getattr(prob.params, param) + 0.01
        y = np.append(v, [0.03, p])
        gx = dense.jacobian(y[:-1], p)[0]
        lin = Linearisation(free, v, 0.03, p)
        at = np.column_stack([lin.transpose(e) for e in np.eye(40)])
        assert np.max(np.abs(at - gx[:-1, :-1].T)) < 1e-12
        phi, psi = rng.standard_normal((2, 41))
        grad = fold_gradient(free, y, phi, psi)
        h = 1e-6
        fd = []
        for k in range(42):
            e = np.zeros(42)
            e[k] = h
            hi = dense.jacobian((y + e)[:-1], (y + e)[-1])[0]
            lo = dense.jacobian((y - e)[:-1], (y - e)[-1])[0]
            fd.append(-psi @ ((hi - lo) @ phi) / (2 * h))
        assert np.max(np.abs(grad - np.array(fd))) < 1e-6 * np.max(np.abs(grad))


def test_matrix_free_fold_is_the_dense_one():
    prob = _km(n=120, q=1, b3=0.0)
    res = continuation(prob, PseudoArclength(), ContinuationOptions(
        start=0.05, stop=0.4, newton=TIGHT, linear_algebra="dense"))
    fold = next(e for e in res.events if e.kind == "fold")
    br = res.branches[1]
    i = int(np.argmin(np.abs(br.values - fold.value)))
    free = RelativeEquilibriumProblem(prob, "b1", 1, linalg=MatrixFreeLinearAlgebra())
    x0 = np.append(br.states[i], 0.0)
    tau = np.append(np.gradient(br.states, axis=0)[i], [0.0, 0.0])
    got = free.linalg.locate_fold(free, x0, float(br.values[i]), TIGHT, tau)
    assert got.converged and abs(got.p - fold.value) < 1e-10
    assert np.max(np.abs(free.residual(got.x, got.p))) < 1e-11


@pytest.mark.parametrize("n", [300, 20000])
def test_spectrum_estimates_are_cheaper_and_agree(n):
    prob = _km(n=n, b1=0.45)
    la = MatrixFreeLinearAlgebra()
    rep = RelativeEquilibriumProblem(prob, "b1", 2, linalg=la)
    x = solve_at(rep, np.append(0.78 * np.sin(4 * np.pi * rep.x_nodes), 0.0), 0.45,
                 NewtonOptions(maxiter=30))
    assert x is not None
    full = la.spectrum(rep, x, 0.45)
    products = la.stats.eig_products
    la._blocks.clear()
    la.reset_stats()
    with la.estimates():
        est = la.spectrum(rep, x, 0.45)
    assert la.stats.eig_products < products
    assert abs(est.max_re - full.max_re) < 1e-6
    assert abs(est.unaligned_max - full.unaligned_max) < 1e-6
    assert not la._estimate  # the context is left


def test_spectrum_estimates_near_zero_are_computed_in_full(monkeypatch):
    import twistkit.continuation.linalg.matrix_free as mf

    rep = RelativeEquilibriumProblem(_km(n=300, b1=0.45), "b1", 2,
                                     linalg=MatrixFreeLinearAlgebra())
    la = rep.linalg
    x = solve_at(rep, np.append(0.78 * np.sin(4 * np.pi * rep.x_nodes), 0.0), 0.45,
                 NewtonOptions(maxiter=30))
    full = la.spectrum(rep, x, 0.45)
    la._blocks.clear()
    monkeypatch.setattr(mf, "ESTIMATE_MARGIN", 1.0)  # every test value is "near zero"
    monkeypatch.setattr(mf, "ESTIMATE_TOL", 1e-1)
    with la.estimates():
        got = la.spectrum(rep, x, 0.45)
    assert np.array_equal(got.eigenvalues, full.eigenvalues)


def test_leading_eigenvalues_and_multipliers_agree_at_a_rotating_wave():
    prob = _km(n=120, sigma=PI3)
    dense = RelativeEquilibriumProblem(prob, "b1", 2, linalg=DenseLinearAlgebra())
    free = RelativeEquilibriumProblem(prob, "b1", 2, linalg=MatrixFreeLinearAlgebra())
    res = continuation(prob, PseudoArclength(), ContinuationOptions(
        start=0.3, stop=0.2, step=StepControl(ds=0.02, max_steps=6), newton=TIGHT))
    br = res.branches[1]
    x = np.append(br.states[-1], br.speed[-1])
    p = float(br.values[-1])
    sd, sf = dense.spectrum(x, p), free.spectrum(x, p)
    def pairs(lam):  # a conjugate pair in either order
        return np.sort_complex(lam.real + 1j * np.abs(lam.imag))

    assert np.max(np.abs(pairs(sd.eigenvalues[:5]) - pairs(sf.eigenvalues[:5]))) < 1e-8
    md, mf = dense.floquet(x, p), free.floquet(x, p)
    assert md is not None and mf is not None
    top = mf.lam[np.argsort(-mf.lam.real)[:4]]
    near = [md.mu[int(np.argmin(np.abs(md.lam - lam)))] for lam in top]
    got = [mf.mu[int(np.argmin(np.abs(mf.lam - lam)))] for lam in top]
    assert np.allclose(near, got, atol=1e-8)


def test_matrix_free_path_never_forms_a_dense_jacobian(monkeypatch):
    prob = _km(n=300)

    def refuse(*args, **kwargs):
        raise AssertionError("a dense model Jacobian was formed")

    monkeypatch.setattr(prob, "jacobian", refuse)
    monkeypatch.setattr(type(prob), "jacobian", refuse)
    opts = ContinuationOptions(start=0.6, stop=0.45, events=EventOptions(at=(0.5,)),
                               linear_algebra="matrix-free")
    res = continuation(prob, PseudoArclength(), opts)
    assert len(res.branches) == 2 and res.branches[1].status == "success"
    assert [p.branch for p in res.points].count(1) == 1
    rep = RelativeEquilibriumProblem(_km(n=40), "b1", 2, linalg=MatrixFreeLinearAlgebra())
    with pytest.raises(DenseJacobianError):
        rep.jacobian(np.zeros(41), 0.4)
    assert rep._dmat is None  # the dense spectral derivative is never built


def test_newton_krylov_solves_a_point_to_newton_accuracy():
    prob = _km(n=200)
    free = RelativeEquilibriumProblem(prob, "b1", 2, linalg=MatrixFreeLinearAlgebra())
    dense = RelativeEquilibriumProblem(prob, "b1", 2)
    x0 = np.append(0.5 * np.sin(4 * np.pi * free.x_nodes), 0.0)
    xf, xd = solve_at(free, x0, 0.45, TIGHT), solve_at(dense, x0, 0.45, TIGHT)
    assert xf is not None and xd is not None
    assert np.max(np.abs(free.residual(xf, 0.45))) < 1e-12
    assert np.max(np.abs(xf - xd)) < 1e-10
    assert free.linalg.stats.krylov_iterations > 0


def test_newton_krylov_on_the_symmetric_subspace_is_the_whole_ring_solution():
    from twistkit.continuation.newton import Border, periodic_fold

    prob = _km(n=400, b1=0.45)
    la = MatrixFreeLinearAlgebra()
    rep = RelativeEquilibriumProblem(prob, "b1", 2, linalg=la)
    x = solve_at(rep, np.append(0.78 * np.sin(4 * np.pi * rep.x_nodes), 0.0), 0.45, TIGHT)
    assert x is not None
    y = np.append(x, 0.45)
    fold = periodic_fold(y, 400, rep.fold_period(y))
    assert fold == (400, 200)
    prev = np.zeros(402)
    prev[-1] = -1.0
    whole, folded = [la.tangent(rep, y, prev, f)[0] for f in (None, fold)]
    assert np.max(np.abs(whole - folded)) < 1e-6
    pred = y + 0.02 * folded
    row = rep.weights * folded
    got = [la.newton(rep, pred, TIGHT, Border(row, float(row @ pred)), fold=f)
           for f in (None, fold)]
    assert all(g.converged for g in got)
    assert np.max(np.abs(got[0].y - got[1].y)) < 1e-10
    assert periodic_fold(got[1].y, 400, 200) == fold  # the iterates keep the symmetry


def test_automatic_choice_by_size():
    assert linear_algebra_for("auto", CROSSOVER_N).name == "dense"
    assert linear_algebra_for("auto", CROSSOVER_N + 1).name == "matrix-free"
    assert linear_algebra_for("dense", 10**6).name == "dense"
    assert linear_algebra_for("matrix-free", 10).name == "matrix-free"
    res = continuation(_km(n=100), PseudoArclength(),
                       ContinuationOptions(start=0.6, stop=0.5,
                                           switching=SwitchOptions(switch=False)))
    assert res.params["linear_algebra"] == "dense"
    with pytest.raises(ParameterError, match="linear_algebra"):
        ContinuationOptions(linear_algebra="sparse")


def test_dense_limit_applies_only_to_the_dense_path():
    big = _km(n=5000)
    opts = ContinuationOptions(start=0.6, stop=0.5, linear_algebra="dense")
    with pytest.raises(ParameterError, match="matrix-free"):
        continuation(big, PseudoArclength(), opts)


def test_cli_records_the_choice_and_refuses_a_bad_one(tmp_path, capsys):
    import json

    from twistkit.cli import main

    rc = main(["continue", "--n", "200", "--q", "2", "--b1", "0.6", "--to", "0.5",
               "--linear-algebra", "matrix-free", "--json", "--no-progress"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["linear_algebra"] == "matrix-free"
    rc = main(["continue", "--n", "200", "--b1", "0.6", "--to", "0.5", "--linear-algebra",
               "sparse", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.count("\n") == 0 and "--linear-algebra" in err
    assert not (tmp_path / "o").exists()


def test_options_are_validated():
    with pytest.raises(ParameterError, match="rtol"):
        MatrixFreeLinearAlgebra(rtol=2.0)
    with pytest.raises(ParameterError, match="restart"):
        MatrixFreeLinearAlgebra(restart=1)
