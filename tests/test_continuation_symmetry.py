"""The symmetry-reduced linear algebra of the continuation, each against
the plain dense route on the same matrix:

* the dihedral (Bloch blocks split by the reflection) eigensolver against ``eigvalsh`` of
  the full Jacobian, for l = 1 (one block), 2 (two real blocks, one antiperiodic), 3
  (a complex block pair) and 4, and its block-0 vectors against the full eigenproblem;
* the Jacobian rows of one period against the full Jacobian (KM and CL);
* the two lattice families of the KM's modulated branch (odd about a node / a midpoint)
  against simulations started on them;
* the secondary branch point of the modulated branch against the dense spectrum at the
  located point: an eigenvalue of the modes other than the (pinned) translation at zero,
  not the translation eigenvalue passing ``NEUTRAL_TOL``.
"""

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
    solve_at,
)
from twistkit.continuation.points import PointAnalysis
from twistkit.continuation.problem import (
    RelativeEquilibriumProblem,
    _reflection_permutation,
    rightmost_symmetric,
)

PALC = PseudoArclength()


def _state(prob, start, stop, at):
    opts = ContinuationOptions(start=start, stop=stop, events=EventOptions(at=(at,)))
    res = continuation(prob, PALC, opts)
    br = res.branches[1]
    i = int(np.flatnonzero(br.values == at)[0])
    rep = RelativeEquilibriumProblem(prob, "b1", br.mode)
    return rep, np.append(br.states[i], 0.0), at


@pytest.mark.parametrize("q, n, start, stop, at", [
    (1, 60, 0.0, 0.3, 0.2),       # l = 1: one block, split by the reflection only
    (2, 120, 0.6, 0.44, 0.47),    # l = 2: blocks 0 and the antiperiodic one
    (3, 120, 0.4, 0.25, 0.28),    # l = 3: block 0 and a complex pair
    (4, 120, 0.55, 0.40, 0.44),   # l = 4: two real blocks and a complex pair
])
def test_dihedral_blocks_give_the_full_spectrum(q, n, start, stop, at):
    kw = dict(kappa=0.4, b3=0.0 if q == 1 else 0.5)
    prob = tk.KuramotoProblem(tk.Params(n=n, q=q, **kw))
    rep, x, p = _state(prob, start, stop, at)
    v = x[:-1]
    m = rep._bloch_period(v)
    assert m == n // rep.mode
    refl = rep.reflection(v)
    assert refl is not None  # the phase condition picks the odd representative
    full = np.array(rep.jacobian(x, p)[0][:-1, :-1])
    rows = np.array(rep.jacobian(x, p, rows=m)[0][:m, :-1])
    assert np.array_equal(rows, full[:m])
    dense = np.sort(np.linalg.eigvalsh(0.5 * (full + full.T)))[::-1]
    lam, vec = rightmost_symmetric(rows, m, refl, check=True)
    got = np.sort(lam)[::-1]
    k = min(got.size, 7)
    scale = np.max(np.abs(dense))
    assert np.max(np.abs(got[:k] - dense[:k])) < 1e-11 * scale
    # without the reflection: the plain Bloch blocks agree too
    lam2, _ = rightmost_symmetric(rows, m, None, check=True)
    assert np.max(np.abs(np.sort(lam2)[::-1][:k] - dense[:k])) < 1e-11 * scale
    # block-0 vectors, tiled over the l periods, are eigenvectors of the full matrix
    for i in range(vec.shape[1]):
        w = np.tile(vec[:, i], rep.mode)
        assert np.linalg.norm(full @ w - lam[i] * w) < 1e-10 * scale * np.linalg.norm(w)


def test_reflection_permutation_of_the_grids():
    km = _reflection_permutation(np.arange(1, 9) / 8)      # KM nodes k / n, k = 1..n
    cl = _reflection_permutation(np.arange(8) / 8)         # CL collocation points
    for x, r in ((np.arange(1, 9) / 8, km), (np.arange(8) / 8, cl)):
        assert np.allclose(np.cos(2 * np.pi * (x + x[r])), 1.0)
        assert np.array_equal(r[r], np.arange(8))
    assert _reflection_permutation(np.array([0.0, 0.1, 0.5])) is None


def test_check_refuses_a_nonsymmetric_matrix():
    rng = np.random.default_rng(1)
    a = rng.standard_normal((8, 8))
    assert rightmost_symmetric(a[:4], 4, None, check=True) is None


@pytest.mark.parametrize("model", ["km", "cl"])
def test_model_jacobian_rows_equal_the_full_rows(model):
    params = tk.Params(n=48, q=2, kappa=0.4, b3=0.5, b1=0.3, sigma=0.4)
    prob = tk.KuramotoProblem(params) if model == "km" else \
        tk.ContinuumProblem(params, modes=48)
    v = 0.3 * np.sin(2 * np.pi * np.arange(48) / 48 * 3 + 0.2)
    full = prob.jacobian(v)
    assert np.array_equal(prob.jacobian(v, rows=17), full[:17])


@pytest.mark.parametrize("model, size", [("km", 120), ("cl", 48)])
def test_secondary_branch_point_is_a_zero_eigenvalue_not_the_pinned_translation(model, size):
    """The modulated branch (q = 2, kappa = 0.4, b3 = 0.5) of a discrete ring or grid: its
    translation eigenvalue grows past NEUTRAL_TOL (lattice pinning), which makes the points
    unstable (noted on the branch) but is no event; the branch point is where an eigenvalue
    of the other modes crosses zero.  Checked on the full dense Jacobian at the located
    point: an eigenvalue within rounding of zero whose eigenvector is orthogonal to D V
    and antiperiodic under the half-ring shift (Bloch block 1: it breaks the Z_2 symmetry
    of the mode-2 state)."""
    params = tk.Params(n=size, q=2, kappa=0.4, b3=0.5)
    prob = tk.KuramotoProblem(params) if model == "km" else \
        tk.ContinuumProblem(params, modes=size)
    opts = ContinuationOptions(start=0.6, stop=0.34)
    res = continuation(prob, PALC, opts)
    bps = [e for e in res.events if e.kind == "branch-point"]
    assert len(bps) == 1
    ev = bps[0]
    br = res.branches[1]
    assert "pinned" in br.message and "not a bifurcation" in br.message
    rep = RelativeEquilibriumProblem(prob, "b1", br.mode)
    i = int(np.argmin(np.abs(br.values - ev.value)))
    x = solve_at(rep, np.append(br.states[i], 0.0), ev.value, opts.newton)
    assert x is not None
    gx, _ = rep.jacobian(x, ev.value)
    a = gx[:-1, :-1]
    lam, vec = np.linalg.eigh(0.5 * (a + a.T))
    j = int(np.argmin(np.abs(lam)))
    # eigenvalue slope ~ 0.3 per unit b1 near the crossing: locate_tol 1e-8 -> ~3e-9
    assert abs(lam[j]) < 1e-7
    e = vec[:, j]
    dv = rep.D @ x[:-1]
    assert abs(e @ dv) / np.linalg.norm(dv) < 1e-8
    assert np.max(np.abs(np.roll(e, size // 2) + e)) < 1e-8
    # the translation (aligned) eigenvalue there is positive and past NEUTRAL_TOL or
    # about to be: the two effects are distinct
    d = PointAnalysis(rep).at(x, ev.value)
    assert d.aligned_re is not None and d.aligned_re > 0
    assert abs(d.unaligned_max) < 1e-7


@pytest.mark.parametrize("n", [120, 240])  # below / above DENSE_EIG_MAX
def test_rotating_wave_spectrum_by_blocks_matches_the_dense_eigenvalues(n):
    """sigma != 0: A = dF/dv + c D is not symmetric; its eigenvalues by Bloch block (dense
    per block) against the dense eigenvalues of the whole matrix, neutral mode removed."""
    prob = tk.KuramotoProblem(tk.Params(n=n, q=2, kappa=0.4, b3=0.5, sigma=np.pi / 3))
    opts = ContinuationOptions(start=0.35, stop=0.2, events=EventOptions(at=(0.24,)))
    res = continuation(prob, PALC, opts)
    br = res.branches[1]
    i = int(np.flatnonzero(br.values == 0.24)[0])
    x = np.append(br.states[i], br.speed[i])
    rep = RelativeEquilibriumProblem(prob, "b1", br.mode)
    assert rep._bloch_period(x[:-1]) == n // 2 and abs(x[-1]) > 1e-3
    spec = rep.spectrum(x, 0.24)
    lam = spec.eigenvalues
    assert spec.neutral_found and abs(spec.neutral) < 1e-6
    a = np.array(rep.jacobian(x, 0.24)[0][:-1, :-1])
    dense = np.linalg.eigvals(a)
    dense = np.delete(dense, int(np.argmin(np.abs(dense))))
    dense = dense[np.argsort(-dense.real)]
    assert lam.size == n - 1
    assert np.max(np.abs(lam[:6].real - dense[:6].real)) < 1e-9
    assert np.any(np.abs(dense[:6].imag) > 1e-6)
    for z in dense[:6]:  # the complex ones too
        assert np.min(np.abs(lam - z)) < 1e-9


def test_two_lattice_families_of_the_km_and_their_stability_against_simulation():
    """On the ring the modulated equilibria odd about a node and odd about a midpoint are
    distinct solutions with nearly the same r.  At b1 = 0.38 (n = 120) the lattice makes
    the first unstable and the second stable; a simulation from the second (plus 1e-7
    noise) stays on it, one from the first leaves it for the second (half a node over)."""
    import scipy.integrate as sint

    n, b1 = 120, 0.38
    prob = tk.KuramotoProblem(tk.Params(n=n, q=2, kappa=0.4, b3=0.5))
    got = {}
    for lattice in ("node", "midpoint"):
        opts = ContinuationOptions(start=0.6, stop=0.35, events=EventOptions(at=(b1,)),
                                   switching=SwitchOptions(lattice=lattice))
        res = continuation(prob, PALC, opts)
        br = res.branches[1]
        i = int(np.flatnonzero(br.values == b1)[0])
        pt = [p for p in res.points if p.branch == 1 and p.value == b1][0]
        rep = RelativeEquilibriumProblem(prob, "b1", 2, lattice=lattice)
        x = np.append(br.states[i], 0.0)
        assert np.max(np.abs(rep.residual(x, b1))) < 1e-9
        refl = _reflection_permutation(rep.x_nodes, rep.center)
        assert np.max(np.abs(br.states[i][refl] + br.states[i])) < 1e-10
        got[lattice] = (br.states[i], pt)
    (v_node, p_node), (v_mid, p_mid) = got["node"], got["midpoint"]
    assert not p_node.stable and p_mid.stable
    assert abs(p_node.r - p_mid.r) < 5e-3
    # distinct solutions: no whole-node shift maps one onto the other
    assert min(np.max(np.abs(np.roll(v_node, s) - v_mid)) for s in range(n)) > 1e-3
    at = tk.KuramotoProblem(tk.Params(n=n, q=2, kappa=0.4, b3=0.5, b1=b1))
    noise = 1e-7 * np.random.default_rng(0).standard_normal(n)
    for v, stays in ((v_mid, True), (v_node, False)):
        sol = sint.solve_ivp(at.rhs, (0.0, 1500.0), v + noise, method="DOP853", rtol=1e-10,
                             atol=1e-12)
        drift = float(np.max(np.abs(sol.y[:, -1] - v)))
        # stable: the noise decays (rate <= -0.03 over t = 1500); unstable: the state
        # moves by a sizeable part of its profile (growth rate ~ +0.05 from 1e-7)
        assert (drift < 1e-9) if stays else (drift > 1e-2)


def test_lattice_both_follows_the_two_families_and_saves_them(tmp_path):
    """``lattice="both"``: branch 1 is the node family, branch 2 the midpoint family, with
    the same points as the single-family runs; the result round-trips through NetCDF."""
    from twistkit.continuation import open_branches

    prob = tk.KuramotoProblem(tk.Params(n=120, q=2, kappa=0.4, b3=0.5))
    events = EventOptions(at=(0.38,))
    both = continuation(prob, PALC, ContinuationOptions(
        start=0.6, stop=0.35, events=events, switching=SwitchOptions(lattice="both")))
    assert [b.kind for b in both.branches] == ["twisted", "modulated", "modulated-midpoint"]
    for index, lattice in ((1, "node"), (2, "midpoint")):
        one = continuation(prob, PALC, ContinuationOptions(
            start=0.6, stop=0.35, events=events, switching=SwitchOptions(lattice=lattice)))
        assert np.array_equal(both.branches[index].states, one.branches[1].states)
        pb = [p for p in both.points if p.branch == index][0]
        p1 = [p for p in one.points if p.branch == 1][0]
        assert (pb.r, pb.stable, pb.max_re) == (p1.r, p1.stable, p1.max_re)
        assert both.branches[index].message.startswith(f"lattice family: {lattice}")
    assert [e.branch for e in both.events if e.kind == "branch-point"] == [1]
    both.save(tmp_path)
    assert open_branches(tmp_path).to_dict() == both.to_dict()
