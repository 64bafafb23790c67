"""The fast paths of the continuation: each against the plain route.

* the symmetric / Bloch-block eigensolver of ``spectrum`` against the dense nonsymmetric
  eigenvalues of the same Jacobian;
* the chord (simplified) Newton against full Newton;
* user points landed on by the trace against independent fixed-parameter solves;
* the one-spectrum twisted branch in b1 against the spectrum at every value.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import twistkit as tk
from twistkit.continuation import (
    ContinuationOptions,
    EventOptions,
    NewtonOptions,
    PseudoArclength,
    continuation,
    solve_at,
)
from twistkit.continuation import problem as prob_mod
from twistkit.continuation.newton import bordered_newton
from twistkit.continuation.problem import RelativeEquilibriumProblem
from twistkit.continuation.twisted import _max_re, twisted_branch

PAPER = dict(q=2, kappa=0.4, b3=0.5)
PALC = PseudoArclength()


def _km(n, **kw):
    return tk.KuramotoProblem(tk.Params(n=n, **{**PAPER, **kw}), backend="numpy")


def _branch_state(prob, b1=0.47):
    opts = ContinuationOptions(start=0.6, stop=0.44, events=EventOptions(at=(b1,)))
    res = continuation(prob, PALC, opts)
    rep = RelativeEquilibriumProblem(prob, "b1", res.branches[1].mode)
    br = res.branches[1]
    i = int(np.flatnonzero(br.values == b1)[0])
    speed = 0.0 if br.speed is None else br.speed[i]
    return rep, np.append(br.states[i], speed), b1


def _dense_without_neutral(rep, x, p):
    gx, _ = rep.jacobian(x, p)
    lam = np.linalg.eigvals(np.array(gx[:-1, :-1]))
    lam = np.delete(lam, int(np.argmin(np.abs(lam))))  # the translation mode
    return lam[np.argsort(-lam.real)]


@pytest.mark.parametrize("n", [120, 240])  # all eigenvalues / the leading ones (> 200)
def test_symmetric_bloch_spectrum_matches_the_dense_eigenvalues(n):
    rep, x, p = _branch_state(_km(n))
    assert rep._bloch_period(x[:-1]) == n // 2  # the mode-2 state repeats after n/2 nodes
    spec = rep.spectrum(x, p)
    lam = spec.eigenvalues
    assert spec.neutral_found and abs(spec.neutral) < 1e-6
    dense = _dense_without_neutral(rep, x, p)
    assert np.max(np.abs(lam[:5].real - dense[:5].real)) < 1e-9
    assert np.all(lam.imag == 0)  # gradient system at sigma = 0: real spectrum


def _rotating_wave_state():
    """The KM rotating wave (n = 120, sigma = pi/3) at b1 = 0.24: ``(rep, (V, c))``."""
    prob = _km(120, sigma=math.pi / 3)
    opts = ContinuationOptions(start=0.35, stop=0.2, events=EventOptions(at=(0.24,)))
    res = continuation(prob, PALC, opts)
    br = res.branches[1]
    i = int(np.flatnonzero(br.values == 0.24)[0])
    return RelativeEquilibriumProblem(prob, "b1", br.mode), np.append(br.states[i], br.speed[i])


def test_nonsymmetric_case_keeps_the_general_eigensolver(monkeypatch):
    """sigma != 0 (rotating waves): not symmetric, so the general eigensolver is used (on
    Bloch blocks for a Z_l-symmetric state); it agrees with the dense spectrum."""
    rep, x = _rotating_wave_state()
    monkeypatch.setattr(prob_mod, "DENSE_EIG_MAX", 50)
    lam = rep.spectrum(x, 0.24).eigenvalues
    dense = _dense_without_neutral(rep, x, 0.24)
    assert abs(x[-1]) > 1e-3 and np.any(np.abs(dense.imag) > 1e-6)
    assert abs(lam[0].real - dense[0].real) < 1e-8


def test_state_without_symmetry_sigma_nonzero_arpack_matches_dense(monkeypatch):
    """sigma != 0 and no Z_l symmetry (a secondary branch's state): the spectrum comes from
    shift-invert ARPACK above DENSE_EIG_MAX.  For several such states its eigenvalues are
    the rightmost ones of the dense matrix, and a repeated call gives the same numbers
    (fixed starting vectors, not ARPACK's random start)."""
    rep, x0 = _rotating_wave_state()
    monkeypatch.setattr(prob_mod, "DENSE_EIG_MAX", 50)
    k = np.arange(120) / 120
    for mode, phase in [(1, 0.3), (1, 2.0), (3, 1.1)]:
        x = x0.copy()
        x[:-1] += 0.05 * np.cos(2 * np.pi * mode * k + phase)  # breaks the Z_2 symmetry
        assert rep._bloch_period(x[:-1]) is None
        spec = rep.spectrum(x, 0.24)
        lam = spec.eigenvalues
        assert 1 <= lam.size <= prob_mod.LEADING
        again = [rep.spectrum(x, 0.24).eigenvalues for _ in range(5)]
        assert all(np.array_equal(lam, b) for b in again)
        a = np.array(rep.jacobian(x, 0.24)[0][:-1, :-1])
        dense = np.linalg.eigvals(a)
        if spec.neutral_found:
            dense = np.delete(dense, int(np.argmin(np.abs(dense - spec.neutral))))
        dense = dense[np.argsort(-dense.real)]
        # the leading ones, complex pairs included (both members), in the same order
        assert np.max(np.abs(lam.real - dense[:lam.size].real)) < 1e-8
        for z in lam:
            assert np.min(np.abs(dense - z)) < 1e-8


def test_chord_newton_finds_the_full_newton_solution():
    rep, x, p = _branch_state(_km(80))
    guess = np.append(x * (1 + 0.02 * np.cos(np.arange(x.size))), p)
    n1 = bordered_newton(rep, guess, NewtonOptions(tol=1e-12, maxiter=30, chord=True))
    n2 = bordered_newton(rep, guess, NewtonOptions(tol=1e-12, maxiter=30, chord=False))
    (y1, ok1), (y2, ok2) = (n1.y, n1.converged), (n2.y, n2.converged)
    assert ok1 and ok2 and np.max(np.abs(y1 - y2)) < 1e-10
    assert np.max(np.abs(y1[:-1] - x)) < 1e-8


def test_user_points_landed_on_equal_independent_solves():
    prob = _km(100)
    at = (0.45, 0.47, 0.49, 0.51)
    opts = ContinuationOptions(start=0.6, stop=0.44, events=EventOptions(at=at))
    res = continuation(prob, PALC, opts)
    br = res.branches[1]
    # the trace stepped onto the user points away from onset (near onset the branch is
    # nearly vertical in b1, |tau_p| < LAND_MIN, and the point is solved separately)
    landed = set(at) & set(br.values.tolist())
    assert {0.45, 0.47, 0.49} <= landed
    assert len([u for u in res.points if u.branch == 1]) == len(at)
    rep = RelativeEquilibriumProblem(prob, "b1", br.mode)
    for u in (u for u in res.points if u.branch == 1 and u.value in landed):
        i = int(np.flatnonzero(br.values == u.value)[0])
        guess = np.append(br.states[i] + 1e-3 * np.sin(4 * np.pi * prob.x), 0.0)
        x = solve_at(rep, guess, u.value, NewtonOptions())
        assert x is not None and abs(rep.r(x) - u.r) < 1e-9
        assert np.max(np.abs(rep.residual(np.append(br.states[i], 0.0), u.value))) < 1e-9


def test_twisted_branch_in_b1_uses_the_shifted_spectrum():
    prob = _km(60)
    opts = ContinuationOptions(start=0.6, stop=0.3)
    br = twisted_branch(prob, opts, points=11)
    direct = np.array([_max_re(prob, "b1", v)[0] for v in br.values])
    assert np.max(np.abs(br.max_re - direct)) < 1e-12


def test_folded_solve_on_the_symmetric_subspace_equals_the_full_solve():
    """The Z_l-equivariant bordered system solved on the fixed subspace (folded, n/l
    unknowns) against the full LU solve, for a right-hand side with the symmetry."""
    from twistkit.continuation.newton import BorderedFactors, periodic_fold

    rep, x, p = _branch_state(_km(120))
    gx, gp = rep.jacobian(x, p)
    y = np.append(x, p)
    fold = periodic_fold(y, rep.n, rep.fold_period(y))
    assert fold == (120, 60)
    a = np.zeros((122, 122))
    a[:121, :121] = gx
    a[:121, 121] = gp
    a[121] = rep.weights * np.append(np.tile(np.linspace(0, 1, 60), 2), [0.3, 1.0])
    rhs = np.append(np.tile(np.sin(np.arange(60.0)), 2), [0.1, 0.2])
    full = np.linalg.solve(a, rhs)
    assert np.max(np.abs(BorderedFactors(a, fold).solve(rhs) - full)) < 1e-10 * np.max(np.abs(full))
    # a state without the symmetry is not folded
    v = x[:-1].copy()
    v[3] += 1e-6
    assert periodic_fold(np.append(v, [0.0, p]), rep.n, rep.fold_period(v)) is None


@pytest.mark.parametrize("npts", [5, 8, 64, 999, 1000])
def test_spectral_derivative_by_fft_is_the_matrix(npts):
    from twistkit.continuation.jacobian import (
        spectral_derivative,
        spectral_derivative_matrix,
    )

    rng = np.random.default_rng(npts)
    v = rng.normal(size=npts)
    ref = spectral_derivative_matrix(npts) @ v
    got = spectral_derivative(v)
    assert np.max(np.abs(got - ref)) <= 1e-14 * max(np.max(np.abs(ref)), 1.0) * np.log2(npts)
    # exact on the trigonometric polynomials below the Nyquist mode, with it dropped
    x = np.arange(npts) / npts
    top = (npts - 1) // 2
    np.testing.assert_allclose(spectral_derivative(np.sin(2 * np.pi * top * x)),
                               2 * np.pi * top * np.cos(2 * np.pi * top * x),
                               atol=1e-13 * 2 * np.pi * top * npts, rtol=0)
    if npts % 2 == 0:
        assert np.max(np.abs(spectral_derivative(np.cos(np.pi * npts * x)))) < 1e-12
