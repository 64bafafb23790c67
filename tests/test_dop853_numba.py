"""The compiled DOP853 against SciPy's DOP853 (same method, same step-size control)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import DOP853

from twistkit import ContinuumProblem, KuramotoProblem, ModelSpec, Params, RunSettings, simulate
from twistkit.solve.integrate import METHODS, FunctionProblem, Status, integrate

pytest.importorskip("numba")

from twistkit.solve.kernels.integrator import integrate_spec  # noqa: E402
from twistkit.solve.options import BuildPolicy, ComputeOptions, OutputOptions  # noqa: E402
from twistkit.solve.options import StepControl as S  # noqa: E402

NUMBA = BuildPolicy(native=False)


def run(problem, y0, t_eval, method, **tolerances):
    """integrate() with the settings given as keywords."""
    t_end = float(t_eval[-1])
    st = RunSettings(t_end=t_end, save_every=t_end, method=method, **tolerances)
    return integrate(problem, y0, t_eval, st)


def scipy_steps(rhs, y0, t_end, rtol, atol, max_step=np.inf):
    """Accepted steps, rhs evaluations (no dense output) and final state of SciPy's DOP853."""
    solver = DOP853(rhs, 0.0, y0, t_end, rtol=rtol, atol=atol, max_step=max_step)
    steps = 0
    while solver.status == "running":
        solver.step()
        steps += 1
    assert solver.status == "finished"
    return steps, solver.nfev, solver.y


PAPER = dict(q=2, kappa=0.4, b1=0.55, b3=0.5)


def test_registered():
    assert "dop853-numba" in METHODS
    assert RunSettings(method="dop853-numba").method == "dop853-numba"


@pytest.mark.parametrize(
    "case, t_end",
    [
        (dict(n=200, **PAPER), 200.0),
        (dict(n=150, q=1, kappa=0.3, sigma=math.pi / 3, b1=0.255), 100.0),
        (dict(n=120, q=1, kappa=0.35), 60.0),  # uncontrolled
    ],
)
def test_matches_scipy(case, t_end):
    p = Params(**case)
    prob = KuramotoProblem(p, backend="numpy")
    y0 = prob.initial_deviation(1)
    rtol, atol = 1e-10, 1e-12
    t_eval = np.linspace(0.0, t_end, 41)  # outputs inside steps: dense output
    ref = run(prob, y0, t_eval, "DOP853", rtol=rtol, atol=atol)
    sol = run(prob, y0, t_eval, "dop853-numba", rtol=rtol, atol=atol)
    assert sol.success and ref.success and sol.method == "dop853-numba"
    np.testing.assert_array_equal(sol.t, ref.t)
    # two runs of one method differing by rounding: their difference is bounded by the
    # global error, a small multiple of the tolerance-scaled local error
    scale = atol + rtol * np.max(np.abs(ref.y))
    assert np.max(np.abs(sol.y - ref.y)) <= 200 * scale
    assert np.max(np.abs(sol.y[0] - y0)) == 0.0  # t0 is the initial state exactly
    steps, nfev, y_end = scipy_steps(prob.rhs, y0, t_end, rtol, atol)
    assert abs(sol.nsteps - steps) <= max(2, 0.03 * steps)
    assert np.max(np.abs(sol.y[-1] - y_end)) <= 200 * scale
    # nfev without the dense-output stages equals 2 + 12 (steps + rejections)
    no_dense = integrate_spec(prob.kernel_spec(), y0, np.array([0.0, t_end]), S(rtol, atol))
    assert abs(no_dense.nfev - nfev) <= max(24, 0.03 * nfev)
    assert no_dense.nfev == 2 + 12 * (no_dense.nsteps + no_dense.extra["nrejected"])


def test_simulate_paper_run_and_determinism():
    p = Params(n=300, **PAPER)
    st = RunSettings(t_end=150.0, method="dop853-numba")
    a = simulate(p, st)
    b = simulate(p, st)
    ref = simulate(p, st.replace(method="DOP853"), ModelSpec(backend="numpy"))
    np.testing.assert_array_equal(a.v, b.v)
    assert a.summary()["max_deviation"] < 0.01 * np.max(np.abs(a.v[0]))  # converging
    assert np.max(np.abs(a.v - ref.v)) <= 200 * (1e-12 + 1e-10 * np.pi)


def test_max_step_and_continuum():
    p = Params(n=129, q=1, kappa=0.3, b1=0.2)
    prob = ContinuumProblem(p, 64, backend="numpy")
    v0 = 0.5 * np.sin(2 * np.pi * prob.x)
    t_eval = np.linspace(0, 20, 11)
    ref = run(prob, v0, t_eval, "DOP853", rtol=1e-9, atol=1e-11, max_step=0.5)
    sol = run(prob, v0, t_eval, "dop853-numba", rtol=1e-9, atol=1e-11, max_step=0.5)
    assert sol.nsteps >= 40
    assert np.max(np.abs(sol.y - ref.y)) <= 200 * (1e-11 + 1e-9)


def test_failures_are_reported_not_raised():
    p = Params(n=50, q=1, kappa=0.3)
    spec = KuramotoProblem(p, backend="numpy").kernel_spec()
    y0 = np.random.default_rng(0).uniform(-3, 3, 50)
    sol = integrate_spec(spec, y0, np.array([0.0, 10.0]), S(rtol=1e-300, atol=1e-300))
    assert sol.status is Status.SOLVER_FAILED and "stopped at t" in sol.message
    bad = y0.copy()
    bad[3] = np.nan
    sol = integrate_spec(spec, bad, np.array([0.0, 1.0, 10.0]), S(rtol=1e-8, atol=1e-10))
    assert sol.status is Status.NONFINITE


def test_problems_without_a_kernel_fall_back_to_scipy():
    sol = run(FunctionProblem(lambda t, y: -y, 3), np.ones(3), np.linspace(0, 1, 5),
              "dop853-numba", rtol=1e-10, atol=1e-12)
    assert sol.success and "fallback" in sol.extra
    assert np.allclose(sol.y[-1], np.exp(-1.0), atol=1e-9, rtol=0)


@pytest.mark.parametrize("sigma,b1,t_end", [(0.0, 0.55, 300.0), (math.pi / 3, 0.255, 200.0)])
def test_lean_and_dense_layouts_take_the_same_steps(sigma, b1, t_end):
    """Without interior outputs the integrator keeps 9 stage rows and forms ``y_new`` in one
    of them (``_layout.LEAN_YNEW_ROW``); with them, 16 rows and a row of its own.  The steps
    do not depend on the outputs: the same steps and rejections, and final states equal to
    rounding (each stage sums its terms in row order, which the lean layout permutes; about
    2e-13 here, against the tolerance rtol = 1e-10), far below the integration error.
    """
    prob = KuramotoProblem(Params(n=400, q=2, kappa=0.4, sigma=sigma, b1=b1, b3=0.5),
                           backend="numpy")
    spec = prob.kernel_spec()
    y0 = prob.initial_deviation(0)
    lean = integrate_spec(spec, y0, np.array([0.0, t_end]), S(1e-10, 1e-12), build=NUMBA)
    dense = integrate_spec(spec, y0, np.linspace(0.0, t_end, 7), S(1e-10, 1e-12),
                           build=NUMBA)
    assert lean.status is Status.SUCCESS and dense.status is Status.SUCCESS
    assert lean.nsteps == dense.nsteps and lean.extra["nrejected"] == dense.extra["nrejected"]
    assert np.array_equal(lean.y[0], y0)
    assert np.max(np.abs(lean.y[-1] - dense.y[-1])) < 1e-11
    # the dense layout pays the three extra stages on the steps holding an interior output
    assert dense.nfev > lean.nfev


def test_stiffness_test_is_the_same_in_both_layouts():
    """Hairer's test needs ``Y_12``, whose stage rows the lean layout reuses (stage 12 is
    written over one of them, ``y_new`` over another): there stage 12 keeps its argument on
    the test's steps, and both layouts stop at the same step, in the same state to
    rounding."""
    prob = ModelSpec("km", "ring").build(Params(n=60, q=1, kappa=0.4, b1=1e12, b3=0.5))
    spec = prob.kernel_spec()
    y0 = prob.initial_deviation(0)
    lean = integrate_spec(spec, y0, np.array([0.0, 10.0]), S(1e-10, 1e-12), build=NUMBA)
    dense = integrate_spec(spec, y0, np.linspace(0.0, 10.0, 11), S(1e-10, 1e-12),
                           build=NUMBA)
    assert lean.status is Status.STIFF and dense.status is Status.STIFF
    assert lean.nsteps == dense.nsteps > 1000
    assert np.max(np.abs(lean.y[-1] - dense.y[-1])) <= 1e-12 * np.max(np.abs(dense.y[-1]))


def test_the_lean_layout_is_checked_and_has_nine_rows():
    """The lean layout's rows are checked at import time (no stage is overwritten while
    it is still needed); moved rows that would clobber a live stage are refused."""
    from twistkit.solve.kernels import _dop853 as D

    assert D.LEAN_ROWS == 9 and D.LEAN_SLOT.max() == 8
    D._check_rows(D.LEAN_SLOT, D.LEAN_YNEW_ROW)
    # (zero-based stage, row); the comments name the stages one-based
    for stage, row in ((11, 0),   # stage 12 over K[0], which y_new and the error read
                       (11, 3),   # over the row that keeps Y_12
                       (10, 4),   # stage 11 over stage 5, which stage 12 reads
                       (12, 4),   # f(y_new) over stage 12 (the stiffness test)
                       (12, 0)):  # f(y_new) over K[0] (a rejected step restarts from it)
        bad = D.LEAN_SLOT.copy()
        bad[stage] = row
        with pytest.raises(AssertionError):
            D._check_rows(bad, D.LEAN_YNEW_ROW)


def test_save_initial_false_keeps_the_later_outputs_only():
    """``save_initial=False``: the outputs are those at ``t_eval[1:]``, bit for bit, and the
    run allocates one row of n fewer than with the initial state kept (numpy reports its
    arrays to tracemalloc)."""
    import tracemalloc

    n = 20_000
    prob = KuramotoProblem(Params(n=n, q=2, kappa=0.4, b1=0.55, b3=0.5), backend="numpy")
    spec = prob.kernel_spec()
    y0 = prob.initial_deviation(0)
    te = np.array([0.0, 5.0])
    both = integrate_spec(spec, y0, te, S(1e-10, 1e-12), build=NUMBA)
    peaks = {}
    for keep in (True, False):
        y = y0.copy()
        tracemalloc.start()
        sol = integrate_spec(spec, y, te, S(1e-10, 1e-12), build=NUMBA,
                             output=OutputOptions(save_initial=keep, overwrite_y0=True))
        peaks[keep] = tracemalloc.get_traced_memory()[1] / (8 * n)
        tracemalloc.stop()
        assert sol.status is Status.SUCCESS
    assert np.array_equal(sol.t, te[1:]) and np.array_equal(sol.y, both.y[1:])
    # allocated (tracemalloc counts untouched pages too): 9 stage rows, cos and sin, the
    # output rows (the final one is written after the run, when the others are freed) and
    # the small work rows; the state is y itself
    from twistkit.solve.kernels._layout import work_len

    small = 2 * work_len(n) / n
    for keep, outputs in ((True, 2), (False, 1)):
        assert 9 + 2 + outputs + small <= peaks[keep] < 9 + 2 + outputs + small + 0.05, peaks
    with pytest.raises(ValueError, match="save_initial"):
        integrate_spec(spec, y0, np.array([0.0]), output=OutputOptions(save_initial=False))


def test_stiffness_steps_keep_y12_alike_on_the_threads():
    """The threaded lean integrator keeps ``Y_12`` on the stiffness test's steps as the
    serial one does: a run stopped by the test stops at the same step on both, and a run
    that passes the test's steps (every 1000th) ends in bitwise the same state."""
    for b1, n, t_end, status in ((1e12, 60, 10.0, Status.STIFF),
                                 (0.3, 30, 3e4, Status.SUCCESS)):
        prob = ModelSpec("km", "ring").build(Params(n=n, q=1, kappa=0.4, b1=b1, b3=0.5))
        spec = prob.kernel_spec()
        y0 = prob.initial_deviation(0)
        te = np.array([0.0, t_end])
        ser = integrate_spec(spec, y0, te, S(1e-10, 1e-12), build=NUMBA,
                             compute=ComputeOptions(parallel=False))
        par = integrate_spec(spec, y0, te, S(1e-10, 1e-12),
                             compute=ComputeOptions(parallel=True))
        assert ser.status is status and par.status is status
        assert par.extra["parallel"] is True
        assert (par.nsteps, par.nfev, par.message) == (ser.nsteps, ser.nfev, ser.message)
        assert ser.nsteps > 1000  # the stiffness test ran
        np.testing.assert_array_equal(par.y, ser.y)
