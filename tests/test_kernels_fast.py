"""The vectorised sin/cos, the serial/threaded kernels and their integrator.

Independent routes: NumPy's ``np.sin``/``np.cos`` for the sin/cos, the problem's NumPy
``rhs`` for the fused kernels, SciPy's DOP853 over that NumPy ``rhs`` for the compiled
integrator (step counts and trajectories), and the serial kernel for the threaded one.
"""

from __future__ import annotations

import math
import platform

import numpy as np
import pytest
from scipy.integrate import DOP853

from twistkit import KuramotoProblem, Params

numba = pytest.importorskip("numba")

from twistkit.solve.kernels import _numba as K  # noqa: E402
from twistkit.solve.kernels import _sincos as SC  # noqa: E402
from twistkit.solve.kernels import policy as kernels  # noqa: E402
from twistkit.solve.kernels._codegen import VECTOR_WIDTH  # noqa: E402
from twistkit.solve.kernels.integrator import integrate_spec  # noqa: E402
from twistkit.solve.options import BuildPolicy, ComputeOptions  # noqa: E402
from twistkit.solve.options import StepControl as S  # noqa: E402

NUMBA = BuildPolicy(native=False)
from twistkit.solve.kernels.numba_backend import NumbaRHS  # noqa: E402

HARD = dict(q=2, kappa=0.4, sigma=math.pi / 3, b1=0.255, b3=0.5)  # the oscillating hard case


def ulp_diff(x: np.ndarray, ref: np.ndarray) -> float:
    """Largest ``|x - ref|`` in units of the last place of ``ref``."""
    return float(np.max(np.abs(x - ref) / np.spacing(np.abs(ref))))


def test_sincos_within_two_ulp_of_numpy():
    rng = np.random.default_rng(11)
    k = np.arange(-60_000, 60_001) * 1.0  # |k pi/2| up to 9.4e4 < SINCOS_FAST_MAX
    quad = k * (np.pi / 2)
    u = np.concatenate([
        rng.uniform(-50.0, 50.0, 100_000),
        rng.uniform(-SC.SINCOS_FAST_MAX, SC.SINCOS_FAST_MAX, 100_000),
        quad, np.nextafter(quad, np.inf), np.nextafter(quad, -np.inf),  # zeros of sin/cos
        k * (np.pi / 4), np.nextafter(k * (np.pi / 4), np.inf),  # quadrant boundaries
        [0.0, -0.0, 1e-300, -1e-300, 5e-324],
    ])
    c, s = SC.sincos(u)
    assert ulp_diff(c, np.cos(u)) <= SC.SINCOS_ULP
    assert ulp_diff(s, np.sin(u)) <= SC.SINCOS_ULP
    # the ulp bound is not vacuous: one ulp of error at 1 is 2.2e-16 absolute
    assert np.max(np.abs(c - np.cos(u))) <= 2 * SC.SINCOS_ULP * 1.2e-16


def test_sincos_fallback_outside_the_fast_range():
    u = np.array([1.5e5, -3e7, 1e300, np.inf, -np.inf, np.nan, 2.0])
    c, s = SC.sincos(u)
    with np.errstate(invalid="ignore"):
        np.testing.assert_array_equal(c, np.cos(u))
        np.testing.assert_array_equal(s, np.sin(u))


@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="x86-64 assembly")
def test_sincos_loop_is_vectorised():
    # a fresh (uncached) compilation of the same source, so that its assembly can be read
    fresh = numba.njit(fastmath={"contract"}, error_model="numpy")(SC.sincos_range.py_func)
    x = np.linspace(-3.0, 3.0, 64)
    assert fresh(x.copy(), np.empty(64), 0, 64)
    asm = "\n".join(fresh.inspect_asm().values())
    packed = [op for op in ("mulpd", "addpd", "fmadd", "vfnmadd") if op in asm]
    assert packed, "no packed double-precision arithmetic in the sin/cos loop"


def _compiled_functions(tree):
    """The functions of a kernel module that numba compiles: ``@njit``-decorated ones and
    the plain ``*_py`` sources that :func:`~twistkit.solve.kernels._numba.specialise` binds."""
    import ast

    for node in tree.body:
        if not isinstance(node, ast.FunctionDef):
            continue
        jit = any("njit" in ast.unparse(d) for d in node.decorator_list)
        if jit or node.name.endswith("_py"):
            yield node


@pytest.mark.parametrize("module", ["kernels/_numba.py", "kernels/_sincos.py", "kernels/_dop853.py",
                                    "kernels/_sde.py"])
def test_every_kernel_and_parallel_body_asks_for_wide_vectors(module):
    import ast
    from pathlib import Path

    import twistkit.solve as solve

    tree = ast.parse((Path(solve.__file__).parent / module).read_text())

    def calls_wide(stmt):
        return (isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Call)
                and ast.unparse(stmt.value.func) == "wide_vectors")

    funcs = list(_compiled_functions(tree))
    assert len(funcs) >= 1
    for fn in funcs:
        body = fn.body[1:] if isinstance(fn.body[0], ast.Expr) and isinstance(
            fn.body[0].value, ast.Constant) else fn.body  # after the docstring
        assert calls_wide(body[0]), f"{module}: {fn.name} does not start with wide_vectors()"
        for loop in ast.walk(fn):  # numba compiles a prange body as a function of its own
            if (isinstance(loop, ast.For) and isinstance(loop.iter, ast.Call)
                    and ast.unparse(loop.iter.func) == "prange"):
                assert calls_wide(loop.body[0]), f"{module}: a prange body of {fn.name}"


def test_wide_vectors_marks_the_function_and_widens_its_loops():
    import llvmlite.binding as ll

    fresh = numba.njit(fastmath={"contract"}, error_model="numpy")(SC.sincos_range.py_func)
    x = np.linspace(-3.0, 3.0, 64)
    assert fresh(x.copy(), np.empty(64), 0, 64)
    ir = "\n".join(fresh.inspect_llvm().values())
    assert f'"prefer-vector-width"="{VECTOR_WIDTH}"' in ir
    if "+avx512f" in ll.get_host_cpu_features().flatten().split(","):
        # on an AVX-512 machine the loop now runs on 8 doubles at a time (LLVM's tuning of
        # Intel's AVX-512 cores would otherwise give 4)
        assert "<8 x double>" in ir
        assert "zmm" in "\n".join(fresh.inspect_asm().values())


def _problems(n, sigma=0.4):
    out = []
    for kappa in (0.37, 0.5):  # ring and complete graph
        p = Params(n=n, q=3, kappa=kappa, sigma=sigma, b1=0.2, b3=0.3)
        out.append(KuramotoProblem(p, backend="numpy"))
    return out


@pytest.mark.parametrize("n", [50, 3 * K.RESUM + 17])
def test_serial_and_threaded_rhs_match_numpy_and_each_other(n, monkeypatch):
    monkeypatch.setattr(kernels, "PARALLEL_MIN_N", 1)  # the threaded path at small n too
    rng = np.random.default_rng(5)
    for prob in _problems(n):
        spec = prob.kernel_spec()
        for v in (rng.uniform(-np.pi, np.pi, n), 1e-3 * rng.standard_normal(n)):
            ref = prob.rhs(0.0, v)
            serial = NumbaRHS(spec, parallel=False)(0.0, v)
            threaded = NumbaRHS(spec, parallel=True)(0.0, v)
            auto = NumbaRHS(spec)(0.0, v)  # threshold 1: threaded whenever threads > 1
            assert np.max(np.abs(serial - ref)) <= 1e-12
            np.testing.assert_array_equal(threaded, serial)  # same arithmetic, same order
            np.testing.assert_array_equal(auto, serial)


def test_threshold_and_thread_count_choose_the_path(monkeypatch):
    n = 1000
    monkeypatch.setattr(kernels, "PARALLEL_MIN_N", n + 1)
    assert not kernels.use_parallel(n)
    monkeypatch.setattr(kernels, "PARALLEL_MIN_N", n)
    threads = numba.get_num_threads()
    assert kernels.use_parallel(n) == (threads > 1)
    prob = _problems(n)[0]
    spec = prob.kernel_spec()
    v0 = prob.initial_deviation(0)
    t_eval = np.array([0.0, 2.0])
    try:
        numba.set_num_threads(1)
        assert not kernels.use_parallel(n)
        assert kernels.kernel_info()["threads"] == 1
        sol = integrate_spec(spec, v0, t_eval)
        assert sol.extra["parallel"] is False
    finally:
        numba.set_num_threads(threads)
    if threads > 1:
        par = integrate_spec(spec, v0, t_eval)
        assert par.extra["parallel"] is True
        # the same arithmetic in the same order: bitwise the same run, whatever the threads
        assert (par.nsteps, par.nfev) == (sol.nsteps, sol.nfev)
        np.testing.assert_array_equal(par.y, sol.y)


def test_kernel_info_keys():
    info = kernels.kernel_info()
    assert {"svml", "threads", "threading_layer", "parallel_threshold", "sincos"} <= set(info)
    assert info["svml"] == bool(numba.config.USING_SVML)
    assert info["threads"] == numba.get_num_threads()
    assert info["parallel_threshold"] == kernels.PARALLEL_MIN_N
    assert isinstance(info["sincos"], str) and info["sincos"]
    import llvmlite.binding as ll

    features = ll.get_host_cpu_features().flatten().split(",")
    assert info["vector_bits"] == (512 if "+avx512f" in features else
                                   256 if "+avx2" in features else 128)


def _scipy(prob, v0, t_end, rtol, atol):
    solver = DOP853(prob.rhs, 0.0, v0, t_end, rtol=rtol, atol=atol)
    steps = 0
    while solver.status == "running":
        solver.step()
        steps += 1
    assert solver.status == "finished"
    return steps, solver.y


@pytest.mark.parametrize("parallel", [False, True])
def test_hard_case_trajectory_and_steps_match_scipy_dop853(parallel):
    """The hard case (sigma = pi/3, oscillating) on a small ring."""
    p = Params(n=120, **HARD)
    prob = KuramotoProblem(p, backend="numpy")
    v0 = prob.initial_deviation(0)
    rtol, atol, t_end = 1e-9, 1e-11, 150.0
    steps, y_ref = _scipy(prob, v0, t_end, rtol, atol)
    sol = integrate_spec(prob.kernel_spec(), v0, np.array([0.0, t_end]), S(rtol, atol),
                         compute=ComputeOptions(parallel=parallel))
    assert sol.success and sol.extra["parallel"] is parallel
    assert abs(sol.nsteps - steps) <= 0.03 * steps
    # the same method and controller: the step sequences agree up to rounding, so the final
    # states agree far inside the local tolerance
    scale = atol + rtol * np.max(np.abs(y_ref))
    assert np.max(np.abs(sol.y[-1] - y_ref)) <= 10 * scale
    assert np.max(np.abs(y_ref)) > 1e-3  # the deviation has not decayed: a real test


def test_lean_outputs_need_no_dense_stages():
    """Outputs only at the ends: no dense-output stages are evaluated (12 per step + 2)."""
    prob = _problems(200)[0]
    v0 = prob.initial_deviation(1)
    sol = integrate_spec(prob.kernel_spec(), v0, np.array([0.0, 20.0]))
    assert sol.nfev == 12 * (sol.nsteps + sol.extra["nrejected"]) + 2
    inner = integrate_spec(prob.kernel_spec(), v0, np.linspace(0.0, 20.0, 41))
    assert inner.nfev > sol.nfev  # outputs inside steps cost the three extra stages
    np.testing.assert_allclose(inner.y[-1], sol.y[-1], rtol=0, atol=1e-12)


# ----------------------------------------------------------------- ahead-of-time library
def _native_or_skip():
    from twistkit.solve.kernels import _native

    if not _native.sys.platform.startswith("linux") or _native.shutil.which("cc") is None:
        pytest.skip("the native library needs Linux and a C compiler")
    path = _native.build()
    assert path is not None and path.is_file()
    fn = _native.load()
    assert fn is not None
    return _native


@pytest.mark.parametrize("outputs", ["ends", "inside"])
def test_native_library_is_bitwise_the_numba_integrator(outputs):
    _native_or_skip()
    p = Params(n=300, **HARD)
    prob = KuramotoProblem(p, backend="numpy")
    v0 = prob.initial_deviation(2)
    t_eval = np.array([0.0, 30.0]) if outputs == "ends" else np.linspace(0.0, 30.0, 31)
    nat = integrate_spec(prob.kernel_spec(), v0, t_eval, S(1e-9, 1e-11),
                         compute=ComputeOptions(parallel=False))
    ref = integrate_spec(prob.kernel_spec(), v0, t_eval, S(1e-9, 1e-11),
                         compute=ComputeOptions(parallel=False), build=NUMBA)
    assert nat.extra["native"] is True and ref.extra["native"] is False
    assert (nat.nfev, nat.nsteps, nat.status) == (ref.nfev, ref.nsteps, ref.status)
    np.testing.assert_array_equal(nat.y, ref.y)  # the same compiled code


def test_native_simulation_does_not_start_numba(tmp_path):
    import subprocess
    import sys

    _native_or_skip()
    code = ("import sys, twistkit as tk; "
            "r = tk.simulate(tk.Params(n=200, q=2, kappa=0.4, b1=0.55, b3=0.5), "
            "tk.RunSettings(t_end=5.0)); "
            "print(r.solution.extra['native'], 'numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=tmp_path)
    assert out.stdout.split() == ["True", "False"]


def test_library_built_by_another_process_is_opened_after_none_was_found(monkeypatch):
    """A process that looked for the library before another one built it (parallel test
    workers, cluster workers) opens it once ``build()`` finds it."""
    from twistkit.solve.kernels import _native

    _native_or_skip()
    monkeypatch.setattr(_native, "_LOADED", {"fn": None})  # an earlier load() found none
    assert _native.build() is not None
    assert _native.load() is not None


def test_native_switch_and_key(monkeypatch):
    native = _native_or_skip()
    monkeypatch.setenv("TWISTKIT_NATIVE", "0")
    assert native.load() is None
    prob = _problems(100)[0]
    sol = integrate_spec(prob.kernel_spec(), prob.initial_deviation(0), np.array([0.0, 1.0]))
    assert sol.extra["native"] is False
    monkeypatch.delenv("TWISTKIT_NATIVE")
    # the library's name follows the kernel sources: an edited kernel is a different library
    assert native._key() in str(native.library_path())


@pytest.mark.skipif(not platform.system() == "Linux", reason="the native path is Linux only")
def test_ensure_built_tries_once_and_remembers_a_failure(tmp_path, monkeypatch):
    from twistkit.solve.kernels import _native

    calls = []
    monkeypatch.setattr(_native, "cache_dirs", lambda: [tmp_path])
    monkeypatch.setattr(_native, "build", lambda quiet=True: calls.append(1))  # fails: None
    monkeypatch.setattr(_native, "_LOADED", {})
    monkeypatch.delenv("TWISTKIT_NATIVE", raising=False)
    _native.ensure_built()
    _native.ensure_built()  # the same process: no second attempt
    assert calls == [1]
    assert list(tmp_path.glob("*.failed"))
    monkeypatch.setattr(_native, "_LOADED", {})
    _native.ensure_built()  # another process: the marker stops it
    assert calls == [1]


def test_short_work_rows_still_give_the_right_rhs():
    """Work rows sized as before the ring scratch existed (n // BLOCK + 2) still work."""
    prob = _problems(5000)[0]
    spec = prob.kernel_spec()
    v = np.random.default_rng(9).uniform(-np.pi, np.pi, 5000)
    out = np.empty(5000)
    nb = 5000 // K.BLOCK + 2
    K.rhs_into(*spec.args(), v, out, np.empty(5000), np.empty(5000), np.empty(nb), np.empty(nb))
    assert np.max(np.abs(out - prob.rhs(0.0, v))) <= 1e-12


@pytest.mark.parametrize("outputs", ["ends", "inside"])
def test_threaded_integration_is_bitwise_the_serial_one(outputs):
    """Several RESUM chunks: the threaded rhs and error norm reproduce the serial run."""
    n = 3 * K.RESUM + 17
    prob = KuramotoProblem(Params(n=n, **HARD), backend="numpy")
    v0 = prob.initial_deviation(4)
    t_eval = np.array([0.0, 3.0]) if outputs == "ends" else np.linspace(0.0, 3.0, 7)
    ser = integrate_spec(prob.kernel_spec(), v0, t_eval, S(1e-9, 1e-11),
                         compute=ComputeOptions(parallel=False), build=NUMBA)
    par = integrate_spec(prob.kernel_spec(), v0, t_eval, S(1e-9, 1e-11),
                         compute=ComputeOptions(parallel=True))
    assert ser.success and par.extra["parallel"] is True
    assert (par.nsteps, par.nfev) == (ser.nsteps, ser.nfev)
    np.testing.assert_array_equal(par.y, ser.y)


@pytest.mark.parametrize("n", [7, 300, K.BLOCK * 5, 2 * K.DIFF_RUN + 3 * K.RESUM + 11])
@pytest.mark.parametrize("q", [1, 3])
def test_generated_target_offsets_are_bitwise_the_array(n, q, monkeypatch):
    """The one-value form ``[2 pi q]`` of ``theta`` (the kernels generate the offsets) gives
    bit for bit the result of the model's ``theta`` array, in pass 1 (also its libm fallback
    for huge phases, and a stage combination) and through the threaded kernels."""
    monkeypatch.setattr(kernels, "PARALLEL_MIN_N", 1)
    prob = KuramotoProblem(Params(n=n, q=q, kappa=0.4, sigma=0.7, b1=0.3, b3=0.5),
                           backend="numpy")
    spec = prob.kernel_spec()
    assert spec.theta.shape == (1,)
    full = (spec.ipar, spec.fpar, prob.theta, spec.w)
    rng = np.random.default_rng(n + q)
    v = rng.uniform(-np.pi, np.pi, n)
    v[n // 2] = 3e5  # outside the fast sin/cos range: that block takes libm
    for parallel in (False, True):
        rhs = NumbaRHS(spec, parallel=parallel)
        ref = prob.rhs(0.0, v)
        got = rhs(0.0, v)
        np.testing.assert_array_equal(got, NumbaRHS(type(spec)(*full), parallel=parallel)(0.0, v))
        assert np.max(np.abs(got - ref)) <= 1e-9  # |u| = 3e5: NumPy's own rounding of u
    stages = rng.standard_normal((3, n))
    a = np.array([0.2, 0.0, -0.1])
    outs = []
    for args in (spec.args(), full):
        out, cw, sw = np.empty(n), np.empty(n), np.empty(n)
        bc, bs = np.empty(K.work_len(n)), np.empty(K.work_len(n))
        K.stage_rhs(*args, v, stages, a, np.int64(3), 0.01, out, cw, sw, bc, bs, out[:0])
        outs.append(out)
    np.testing.assert_array_equal(outs[0], outs[1])


def test_ring_pass2_does_not_depend_on_the_run_length():
    """The window differences are formed over runs of any multiple of SEG: the same bits
    (the running sums go piece by piece whatever the run); and the theory's value."""
    n = 3 * K.DIFF_RUN + 1234
    prob = _problems(n)[0]
    spec = prob.kernel_spec()
    v = np.random.default_rng(2).uniform(-np.pi, np.pi, n)
    results = []
    for extra in (K.SEG, 3 * K.SEG, K.DIFF_RUN):
        nb = n // K.BLOCK + 2 + extra
        out = np.empty(n)
        K.rhs_into(*spec.args(), v, out, np.empty(n), np.empty(n), np.empty(nb), np.empty(nb))
        results.append(out)
    for out in results[1:]:
        np.testing.assert_array_equal(out, results[0])
    assert np.max(np.abs(results[0] - prob.rhs(0.0, v))) <= 1e-12


def test_kernel_spec_refuses_a_theta_of_another_length():
    """The kernels read theta without bounds checks: only n offsets or [2 pi q] pass."""
    spec = _problems(40)[0].kernel_spec()
    with pytest.raises(ValueError, match="n = 40 offsets or the one value"):
        type(spec)(spec.ipar, spec.fpar, np.zeros(39), spec.w)
    with pytest.raises(ValueError, match="n = 40"):
        type(spec)(spec.ipar, spec.fpar, np.zeros(0), spec.w)
    assert type(spec)(spec.ipar, spec.fpar, np.zeros(40), spec.w).theta.shape == (40,)


@pytest.mark.parametrize("kappa", [0.4, 0.5])  # the ring's window sum, the complete graph
@pytest.mark.parametrize("parallel", [False, True])
def test_a_stage_may_write_over_rows_it_reads(kappa, parallel):
    """Pass 1 reads a block's stage rows before it writes the block, so ``out`` and
    ``keep`` may be rows of ``K`` that the stage itself reads (the lean layout's stage 12
    does: ``_dop853.LEAN_SLOT``): bitwise what separate rows give, also in a block that
    takes the libm fallback; ``keep`` holds the stage's argument, and ``out`` is the NumPy
    right-hand side at it."""
    n = 2 * K.DIFF_RUN + 3 * K.RESUM + 11
    prob = KuramotoProblem(Params(n=n, q=2, kappa=kappa, sigma=0.7, b1=0.3, b3=0.5),
                           backend="numpy")
    spec = prob.kernel_spec()
    rng = np.random.default_rng(5)
    y = rng.uniform(-np.pi, np.pi, n)
    y[n // 3] = 3e5  # outside the fast sin/cos range: that block takes libm
    stages = 0.1 * rng.standard_normal((4, n))
    a = np.array([0.3, -0.2, 0.5, 0.1])
    h = 0.01
    fn = K.stage_rhs_par if parallel else K.stage_rhs

    def work():
        return np.empty(n), np.empty(n), np.empty(K.work_len(n)), np.empty(K.work_len(n))

    ref, arg = np.empty(n), np.empty(n)
    fn(*spec.args(), y, stages.copy(), a, np.int64(4), h, ref, *work(), arg)
    acc = stages[0] * a[0]
    for j in range(1, 4):
        acc = acc + stages[j] * a[j]
    assert np.max(np.abs(arg - (y + acc * h))) <= 4 * np.spacing(3e5)  # FMA contraction
    assert np.max(np.abs(ref - prob.rhs(0.0, arg))) <= 1e-9
    for j_out, j_keep in ((0, 3), (2, 1), (3, 0)):  # the first, a middle and the last row
        S = stages.copy()
        fn(*spec.args(), y, S, a, np.int64(4), h, S[j_out], *work(), S[j_keep])
        np.testing.assert_array_equal(S[j_out], ref)
        np.testing.assert_array_equal(S[j_keep], arg)


def test_the_unchecked_sincos_is_the_checked_one_in_range():
    """Pass 1 tests the phases' range as it forms them and then calls the sin/cos without
    the test: bitwise the tested routine's values (and NumPy's within SINCOS_ULP)."""
    u = np.random.default_rng(3).uniform(-SC.SINCOS_FAST_MAX, SC.SINCOS_FAST_MAX, 4099)
    c1, s1, c2, s2 = u.copy(), np.empty_like(u), u.copy(), np.empty_like(u)
    assert SC.sincos_range(c1, s1, 0, u.size)
    SC.sincos_inrange(c2, s2, 0, u.size)
    np.testing.assert_array_equal(c1, c2)
    np.testing.assert_array_equal(s1, s2)
    assert ulp_diff(c2, np.cos(u)) <= SC.SINCOS_ULP and ulp_diff(s2, np.sin(u)) <= SC.SINCOS_ULP
    big = u.copy()
    big[17] = 2 * SC.SINCOS_FAST_MAX
    assert not SC.sincos_range(big, np.empty_like(u), 0, u.size)
