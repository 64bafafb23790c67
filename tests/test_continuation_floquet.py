"""Floquet multipliers of rotating waves and the period-doubling / torus detectors.

* the Bloch-block eigenvalues against the dense eigenvalues of the same matrix;
* the multiplier formula ``mu = exp(lambda T - 2 pi i sign(c) j / l)`` against the monodromy
  of the discretised CL integrated over the symmetry-reduced time (independent route), at a
  period doubling the continuation finds (q = 2, kappa = 0.4, sigma = pi/3, b3 = 0);
* no period doubling reported where the monodromy has no multiplier near -1 (paper case);
* the detectors on a problem whose spectrum and multipliers are prescribed: period doubling
  (also when it is not the rightmost eigenvalue), torus, branch point and none.
"""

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
    Spectrum,
    continuation,
    solve_at,
)
from twistkit.continuation.detectors import ScanContext, TracedPoints, scan_branch
from twistkit.continuation.floquet import (
    Multipliers,
    bloch_eigenvalues,
    crossing_kind,
    floquet_multipliers,
    period_doubling_test,
)
from twistkit.continuation.points import PointAnalysis
from twistkit.continuation.problem import RelativeEquilibriumProblem

PALC = PseudoArclength()


@pytest.mark.parametrize("l", [2, 3, 4])
def test_bloch_eigenvalues_of_a_shift_invariant_matrix(l):
    """A random real matrix commuting with the shift by m = 5 nodes (block circulant)."""
    rng = np.random.default_rng(l)
    m = 5
    blocks = rng.standard_normal((l, m, m))
    a = np.block([[blocks[(s - t) % l] for s in range(l)] for t in range(l)])
    lam, j = bloch_eigenvalues(a[:m], m)
    dense = np.linalg.eigvals(a)
    assert lam.size == a.shape[0]
    for z in dense:  # every dense eigenvalue is among the block ones
        assert np.min(np.abs(lam - z)) < 1e-10 * np.max(np.abs(dense))
    assert sorted(set(j.tolist())) == list(range(l))


def _monodromy(prob, v, c, l=2):
    """Floquet multipliers of the discrete periodic orbit through ``v``: the variational
    equation over the reduced time tau = 1/(N |c|) (a shift by one node), composed with
    the shift: ``M_T = S^m R^m``, ``R = S^{-1} dPhi_tau``, ``m = N / l``."""
    n = v.size
    tau = 1.0 / (n * abs(c))

    def var(t, y):
        u, phi = y[:n], y[n:].reshape(n, n)
        return np.concatenate([prob.rhs(t, u), (prob.jacobian(u) @ phi).ravel()])

    sol = sint.solve_ivp(var, (0, tau), np.concatenate([v, np.eye(n).ravel()]),
                         method="DOP853", rtol=1e-10, atol=1e-12)
    shift = np.roll(np.eye(n), 1 if c > 0 else -1, axis=0)
    r = shift.T @ sol.y[n:, -1].reshape(n, n)
    m = n // l
    return np.linalg.eigvals(np.linalg.matrix_power(shift, m) @ np.linalg.matrix_power(r, m))


PD_CASE = dict(q=2, kappa=0.4, sigma=math.pi / 3, b3=0.0)


def test_period_doubling_found_and_confirmed_by_the_monodromy():
    modes = 96

    def cl(b1):
        return tk.ContinuumProblem(tk.Params(**PD_CASE, b1=b1), modes=modes, backend="numpy")

    res = continuation(cl(0.6), PALC, ContinuationOptions(start=0.6, stop=0.165, r_max=1.5))
    pd = [e for e in res.events if e.kind == "period-doubling"]
    assert len(pd) == 1
    ev, br = pd[0], res.branches[1]
    assert br.kind == "oscillating"
    rep = RelativeEquilibriumProblem(cl(0.6), "b1", br.mode)
    tests = {}
    for d in (0.003, -0.003):
        b1 = ev.value + d
        i = int(np.argmin(np.abs(br.values - b1) + 10 * np.abs(br.r - ev.r)))
        x = solve_at(rep, np.append(br.states[i], br.speed[i]), b1, NewtonOptions())
        mono = _monodromy(cl(b1), x[:-1], x[-1])
        bloch = rep.floquet(x, b1).mu
        # the leading multipliers agree (1: time shift; the one near -1), to the size of
        # the co-moving state's defect as a discrete orbit (km_orbit_defect: 7e-4 at M = 96)
        lead = np.sort_complex(mono[np.abs(mono) > 0.5])
        assert lead.size == 2
        for z in lead:
            assert np.min(np.abs(bloch - z)) < 1e-4
        assert np.min(np.abs(mono - 1.0)) < 1e-4
        tests[d] = (period_doubling_test(mono), period_doubling_test(bloch))
        assert abs(tests[d][0] - tests[d][1]) < 1e-4
    # the real negative multiplier is inside the unit circle above the event, outside below
    (ga, _), (gb, _) = tests[0.003], tests[-0.003]
    assert ga < 0 < gb
    root = ev.value + 0.003 - ga * (-0.006) / (gb - ga)  # linear interpolation
    assert abs(root - ev.value) < 1e-4
    # the branch is stable just above the period doubling and unstable just below
    near = np.abs(br.r - ev.r) < 0.05
    above = near & (br.values > ev.value + 1e-4)
    below = near & (br.values < ev.value - 1e-4)
    assert above.any() and below.any()
    assert br.stable[above].all() and not br.stable[below].any()


def test_no_period_doubling_on_the_paper_hopf_branch():
    """q = 2, kappa = 0.4, sigma = pi/3, b3 = 0.5 (KM, n = 40): no event after the Hopf, and
    the monodromy's real negative multipliers, if any, are inside the unit circle."""
    prob = tk.KuramotoProblem(tk.Params(n=40, q=2, kappa=0.4, sigma=math.pi / 3, b3=0.5))
    opts = ContinuationOptions(start=0.4, stop=0.19, events=EventOptions(at=(0.2,)))
    res = continuation(prob, PALC, opts)
    assert [e.kind for e in res.events] == ["hopf"]
    br = res.branches[1]
    rep = RelativeEquilibriumProblem(prob, "b1", br.mode)
    analysis = PointAnalysis(rep)
    pds = [analysis.at(np.append(s, c), p).pd_test
           for s, c, p in zip(br.states, br.speed, br.values, strict=True)]
    assert all(g is None or g < 0 for g in pds)
    i = int(np.flatnonzero(br.values == 0.2)[0])
    x = np.append(br.states[i], br.speed[i])
    mono = _monodromy(tk.KuramotoProblem(tk.Params(**{**prob.params.to_dict(), "b1": 0.2})),
                      x[:-1], x[-1])
    g = period_doubling_test(mono)
    assert g is None or g < 0
    assert np.sum(np.abs(mono) > 1 + 1e-6) == 0  # stable, as reported
    assert br.stable[i]


def test_complex_block_multipliers_match_the_monodromy():
    """l = 3 (q = 3): the phase factor exp(-2 pi i sign(c) j / l) of the complex Bloch
    blocks j = 1, 2 against the monodromy of the KM orbit (defect 1e-4 at n = 36)."""
    n = 36
    prob = tk.KuramotoProblem(tk.Params(n=n, q=3, kappa=0.4, sigma=math.pi / 3, b3=0.5))
    opts = ContinuationOptions(start=0.3, stop=0.12, events=EventOptions(at=(0.13,)))
    res = continuation(prob, PALC, opts)
    br = res.branches[1]
    assert br.mode == 3 and br.kind == "oscillating"
    i = int(np.flatnonzero(br.values == 0.13)[0])
    x = np.append(br.states[i], br.speed[i])
    at = tk.KuramotoProblem(tk.Params(**{**prob.params.to_dict(), "b1": 0.13}))
    mono = _monodromy(at, x[:-1], x[-1], l=3)
    fl = RelativeEquilibriumProblem(prob, "b1", 3).floquet(x, 0.13)
    matched = []
    for z in mono[np.abs(mono) > 0.02]:  # the smaller ones are at integration error
        k = int(np.argmin(np.abs(fl.mu - z)))
        assert abs(fl.mu[k] - z) < 1e-5
        matched.append(k)
    assert any(fl.block[k] in (1, 2) and abs(fl.mu[k].imag) > 1e-3 for k in matched)


# ---------------------------------------------------------------- prescribed spectra
class _Prescribed:
    """A rotating wave whose co-moving eigenvalues (with their Bloch blocks) are given
    functions of the parameter: the solution is fixed, only the spectrum moves."""

    n = 1
    weights = np.ones(3)

    def __init__(self, mode, eigs, c=0.05):
        self.mode, self.eigs, self.x0 = mode, eigs, np.array([0.1, c])

    def residual(self, x, p):
        return x - self.x0

    def jacobian(self, x, p, rows=None):
        return np.eye(2), np.zeros(2)

    def fold_period(self, y):
        return None

    def r(self, x):
        return 1.0

    def _lam(self, p):
        lam, block = zip(*self.eigs(p), strict=True)
        return np.array(lam, dtype=complex), np.array(block)

    def spectrum(self, x, p):
        lam, _ = self._lam(p)
        return Spectrum(lam[np.argsort(-lam.real)], 0j, None, float(np.max(lam.real)))

    def floquet(self, x, p, blocks=None):
        lam, block = self._lam(p)
        lam, block = np.append(lam, 0.0), np.append(block, 0)  # the trivial multiplier
        keep = np.ones(lam.size, bool) if blocks is None else np.isin(block, blocks)
        full = floquet_multipliers(lam[keep], block[keep], self.mode, float(self.x0[-1]))
        return Multipliers(full.lam, full.block, full.mu, full.period)


def _events(rep, p_star=0.3):
    opts = ContinuationOptions(start=0.5, stop=0.1)
    ps = np.linspace(0.5, 0.1, 9)
    pts = [(rep.x0.copy(), float(p)) for p in ps]
    analysis = PointAnalysis(rep)
    data = [analysis.at(x, p) for x, p in pts]
    taus = [np.array([0.0, 0.0, -1.0])] * len(pts)
    context = ScanContext(rep, analysis, opts.newton, opts.events.locate_tol, 1, True)
    events = scan_branch(TracedPoints(pts, taus, data), context, opts.events.detectors).events
    return [(e.kind, e.value) for e in events], opts.events.locate_tol


P_STAR = 0.3123456


@pytest.mark.parametrize("name, mode, eigs, kind", [
    # a real eigenvalue of the antiperiodic block l/2 crosses: multiplier -exp(lam T) = -1
    ("period doubling", 2, lambda p: [(P_STAR - p, 1), (-0.5, 0)], "period-doubling"),
    # the same while another mode is already unstable (max_re never changes sign)
    ("period doubling, not rightmost", 2,
     lambda p: [(P_STAR - p, 1), (0.2, 0)], "period-doubling"),
    # a complex pair crosses: multipliers -exp((a +- 0.3 i) T), a complex pair
    ("torus, complex pair", 2,
     lambda p: [(P_STAR - p + 0.3j, 1), (P_STAR - p - 0.3j, 1), (-0.5, 0)], "torus"),
    # a real eigenvalue of a complex block (l = 3): multipliers exp(-+2 pi i / 3)
    ("torus, complex block", 3, lambda p: [(P_STAR - p, 1), (-0.5, 0)], "torus"),
    # a real eigenvalue of block 0: multiplier +1
    ("branch point", 2, lambda p: [(P_STAR - p, 0), (-0.5, 1)], "branch-point"),
])
def test_detectors_on_prescribed_multipliers(name, mode, eigs, kind):
    found, tol = _events(_Prescribed(mode, eigs))
    assert [k for k, _ in found] == [kind], name
    assert abs(found[0][1] - P_STAR) < 10 * tol


def test_no_event_where_no_multiplier_crosses():
    rep = _Prescribed(2, lambda p: [(-0.3 + 0.1 * p, 1), (-0.5 + 0.2j, 0), (-0.5 - 0.2j, 0)])
    found, _ = _events(rep)
    assert found == []
    assert PointAnalysis(rep).at(rep.x0, 0.2).pd_test < 0


def test_crossing_kind_and_period_doubling_test():
    assert crossing_kind(np.exp(1j * 0.5), 0.1j, True) == "torus"
    assert crossing_kind(1.0 + 0j, 0.0, True) == "branch-point"
    assert crossing_kind(-1.0 + 0j, 0.0, True) == "period-doubling"
    assert crossing_kind(None, 0.0, False) == "branch-point"
    assert period_doubling_test(np.array([-1.1, 0.9 + 0.2j])) == pytest.approx(math.log(1.1))
    # odd l: no negative real multiplier from a real eigenvalue
    m = floquet_multipliers(np.array([0.01, -0.02]), np.array([0, 1]), 3, -0.1)
    assert period_doubling_test(m.mu) is None


def test_floquet_docstring_examples():
    import doctest

    from twistkit.continuation import floquet

    failed, tried = doctest.testmod(floquet, optionflags=doctest.ELLIPSIS)
    assert failed == 0 and tried >= 5
