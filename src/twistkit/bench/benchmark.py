"""``twistkit benchmark``: twistkit against its baselines, measured side by side in one run.

Items (each a function returning a JSON-serialisable ``dict``):

(a) :func:`bench_rhs` -- ns per oscillator per right-hand-side evaluation, ring and complete
    graph, NumPy reference and numba backend, ``n = 1e3 .. 1e7``;
(b) :func:`bench_paper_run` -- the paper's run (``n = 1000, t = 1000, q = 2, kappa = 0.4,
    sigma = 0, b1 = 0.55, b3 = 0.5``) against the straightforward NumPy + SciPy code of
    :mod:`twistkit.bench.baselines`;
(c) :func:`bench_kuramoto` -- the uncontrolled problem against the PyPI ``kuramoto`` package;
(d) :func:`bench_reproduce` -- ``twistkit reproduce`` wall times (when available and asked for);
(e) :func:`bench_sweep` -- sweep throughput against workers (when ``twistkit.sweep`` exists);
(f) :func:`bench_memory` -- peak memory per oscillator of a large ring run (in a subprocess,
    so the peak RSS is that run's alone);
(g) :func:`bench_hard_case` -- the hard case (sigma = pi/3), warm and as one CLI call;
(h) :func:`bench_cold_start` -- the first ``twistkit simulate`` with an empty numba cache;
(i) :func:`bench_bandwidth` -- this machine's memory bandwidth, and the floor it puts under
    the ring rhs above the caches (:mod:`twistkit.bench.bandwidth`).

Timings are the best of several repeats (the machine may be shared); ratios are measured in
the same run.  :func:`write_report` writes the Markdown tables and the log-log plot.
"""

from __future__ import annotations

import json
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from twistkit.params import MIN_S_PER_OSC_EVAL, Params, RunSettings

__all__ = [
    "bench_rhs",
    "bench_paper_run",
    "bench_kuramoto",
    "bench_reproduce",
    "bench_sweep",
    "bench_memory",
    "best_scale_run",
    "bench_hard_case",
    "best_time",
    "bench_cold_start",
    "bench_bandwidth",
    "check_scale_run",
    "kernel_info",
    "goals",
    "GOALS",
    "scale_run",
    "run_benchmarks",
    "write_report",
    "PAPER_PARAMS",
]

#: The paper's run (section 5, Fig. 3).
PAPER_PARAMS: dict[str, Any] = dict(n=1000, q=2, kappa=0.4, sigma=0.0, b1=0.55, b3=0.5)


def best_time(fn: Callable[[], Any], min_time: float = 0.3, min_reps: int = 3,
          max_reps: int = 10_000) -> float:
    """Best wall time of one call of ``fn`` over repeats lasting at least ``min_time``."""
    best = math.inf
    total = 0.0
    reps = 0
    while reps < min_reps or (total < min_time and reps < max_reps):
        t0 = time.perf_counter()
        fn()
        dt = time.perf_counter() - t0
        best = min(best, dt)
        total += dt
        reps += 1
    return best


def machine_info() -> dict[str, Any]:
    """CPU, cores and load average at the time of the benchmark."""
    try:
        load = os.getloadavg()
    except OSError:  # pragma: no cover
        load = (float("nan"),) * 3
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:  # pragma: no cover
        pass
    import numba
    import numpy
    import scipy

    return {"cpu": cpu, "cores": os.cpu_count(), "loadavg": [round(x, 2) for x in load],
            "python": platform.python_version(), "numpy": numpy.__version__,
            "scipy": scipy.__version__, "numba": numba.__version__}


# ------------------------------------------------------------------------------- (a)
def bench_rhs(ns: tuple[int, ...] = (1000, 10_000, 100_000, 1_000_000, 10_000_000),
              graphs: tuple[str, ...] = ("ring", "complete"),
              backends: tuple[str, ...] = ("numpy", "numba"),
              min_time: float = 0.3, threads: int | None = None) -> list[dict[str, Any]]:
    """ns per oscillator per rhs evaluation (random state, paper's feedback gains).

    ``threads``: numba's thread count during the measurement (``None``: the default, i.e. the
    configuration a run uses; ``1``: one core).

    numba: the in-place kernel the integrators use (``NumbaRHS.into``); numpy: the reference
    :meth:`KuramotoProblem.rhs` (allocates its temporaries, as it always does).
    """
    import numba

    from twistkit.models.network import KuramotoProblem

    rows = []
    saved = numba.get_num_threads()
    if threads is not None:
        numba.set_num_threads(min(int(threads), numba.config.NUMBA_NUM_THREADS))
    try:
        rows = _bench_rhs_rows(ns, graphs, backends, min_time, KuramotoProblem)
    finally:
        numba.set_num_threads(saved)
    used = threads if threads is not None else saved
    for r in rows:
        r["threads"] = used
    return rows


def _bench_rhs_rows(ns, graphs, backends, min_time, KuramotoProblem) -> list[dict[str, Any]]:
    rows = []
    for n in ns:
        for graph in graphs:
            kappa = 0.5 if graph == "complete" else 0.4
            p = Params(n=n, q=2, kappa=kappa, b1=0.55, b3=0.5)
            prob = KuramotoProblem(p, graph, backend="numpy")
            v = prob.initial_deviation(0)
            for backend in backends:
                if backend == "numba":
                    from twistkit.solve.kernels.numba_backend import NumbaRHS

                    spec = prob.kernel_spec()
                    assert spec is not None  # ring and complete graphs have a kernel
                    rhs = NumbaRHS(spec)
                    out = np.empty(n)
                    rhs.into(v, out)
                    call = partial(rhs.into, v, out)
                else:
                    call = partial(prob.rhs, 0.0, v)

                dt = best_time(call, min_time=min_time, min_reps=2 if n >= 1e7 else 3)
                rows.append({"n": n, "graph": graph, "backend": backend,
                             "ns_per_osc": round(dt / n * 1e9, 3)})
    return rows


# ------------------------------------------------------------------------------- (b)
def bench_paper_run(t_end: float = 1000.0, repeats: int = 2) -> dict[str, Any]:
    """The paper's run: twistkit (compiled DOP853) against the NumPy + SciPy baseline.

    Both are timed ``repeats`` times and the best is kept.
    """
    from twistkit.bench.baselines import numpy_scipy_run
    from twistkit.experiments.simulate import simulate
    from twistkit.models.spec import ModelSpec

    p = Params(**PAPER_PARAMS)
    st = RunSettings(t_end=t_end, method="dop853-numba")
    simulate(p, st.replace(t_end=1.0))  # load the compiled code
    runs = [simulate(p, st) for _ in range(repeats)]
    walls = [r.wall_s for r in runs]
    res = runs[-1]
    scipy_numba = simulate(p, st.replace(method="DOP853"))
    scipy_numpy = simulate(p, st.replace(method="DOP853"), ModelSpec(backend="numpy"))
    base = min((numpy_scipy_run(p, t_end=t_end, rtol=st.rtol, atol=st.atol, seed=st.seed)
                for _ in range(repeats)), key=lambda b: b["wall_s"])
    ours = float(min(walls))
    u_final = res.u[-1]
    return {
        "params": PAPER_PARAMS, "t_end": t_end, "rtol": st.rtol, "atol": st.atol,
        "paper_run_s": round(ours, 4),
        "paper_run_nfev": res.solution.nfev,
        "paper_run_ns_per_osc_eval": round(ours / res.solution.nfev / p.n * 1e9, 2),
        "scipy_dop853_numba_rhs_s": round(scipy_numba.wall_s, 4),
        "scipy_dop853_numpy_rhs_s": round(scipy_numpy.wall_s, 4),
        "baseline_run_s": round(base["wall_s"], 4),
        "baseline_nfev": base["nfev"],
        "ratio_vs_baseline": round(base["wall_s"] / ours, 2),
        "max_deviation": res.summary()["max_deviation"],
        "max_abs_diff_vs_baseline": float(np.max(np.abs(u_final - base["u"][-1]))),
    }


# ------------------------------------------------------------------------------- (c)
def bench_kuramoto(ns: tuple[int, ...] = (1000, 2000), t_end: float = 20.0,
                   dt: float = 0.1) -> dict[str, Any]:
    """The uncontrolled problem (sigma = b1 = b3 = 0) against the ``kuramoto`` package."""
    from twistkit.bench.baselines import kuramoto_available, kuramoto_package_run
    from twistkit.experiments.simulate import simulate

    if not kuramoto_available():
        return {"available": False,
                "message": "skipped: the kuramoto package is not installed "
                "(pip install 'twistkit[baselines]')"}
    rows = []
    for n in ns:
        p = Params(n=n, q=1, kappa=0.4)
        st = RunSettings(t_end=t_end, save_every=dt, method="dop853-numba")
        simulate(p, st.replace(t_end=dt))
        res = min((simulate(p, st) for _ in range(2)), key=lambda r: r.wall_s)
        u0 = res.u[0]
        kur = kuramoto_package_run(n, p.kappa, u0, t_end, dt, omega=p.omega)
        diff = float(np.max(np.abs(kur["u"][-1] - res.u[-1])))
        rows.append({
            "n": n, "t_end": t_end,
            "twistkit_s": round(res.wall_s, 4), "twistkit_nfev": res.solution.nfev,
            "kuramoto_s": round(kur["wall_s"], 3), "kuramoto_nfev": kur["nfev"],
            "ratio": round(kur["wall_s"] / res.wall_s, 1),
            "per_eval_ratio": round((kur["wall_s"] / kur["nfev"])
                                    / (res.wall_s / res.solution.nfev), 1),
            "max_abs_diff_final": diff,
        })
    return {"available": True, "tolerances": "twistkit rtol 1e-10 atol 1e-12 (DOP853); "
            "kuramoto: odeint defaults (rtol = atol = 1.49e-8)", "runs": rows}


# ------------------------------------------------------------------------------- (d)
def bench_reproduce(modes: tuple[str, ...] = ("default", "full"),
                    fresh: bool = True, repeats: int = 1) -> dict[str, Any]:
    """Wall times of ``twistkit reproduce``, each mode in a fresh folder.

    ``warm``: in this process (compiled code loaded).  ``fresh`` (default mode only): one
    ``twistkit reproduce`` process with an empty numba cache, which is what the first run on
    a fresh clone sees (``NUMBA_CACHE_DIR`` pointing at a new folder).  The default mode's
    warm and fresh runs are timed ``repeats`` times each (all listed in ``runs``);
    ``<mode>_<cache>_s`` is the best of them, as for the other timings of this module.
    """
    try:
        from twistkit.reproduce import reproduce
    except ImportError:
        return {"available": False, "message": "twistkit.reproduce is not available"}
    runs: list[dict[str, Any]] = []
    out: dict[str, Any] = {"available": True, "runs": runs}
    for mode in modes:
        for _ in range(max(1, repeats) if mode == "default" else 1):
            with tempfile.TemporaryDirectory(prefix="twistkit-bench-repro-") as tmp:
                t0 = time.perf_counter()
                reproduce(Path(tmp) / "out", mode=mode, progress=False)
                runs.append({"mode": mode, "cache": "warm",
                             "wall_s": round(time.perf_counter() - t0, 1)})
    for _ in range(max(1, repeats) if fresh else 0):
        with tempfile.TemporaryDirectory(prefix="twistkit-bench-repro-") as tmp:
            env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(tmp) / "numba-cache")}
            t0 = time.perf_counter()
            proc = subprocess.run([sys.executable, "-m", "twistkit", "reproduce", "--out",
                                   str(Path(tmp) / "out")], capture_output=True, text=True,
                                  env=env, timeout=1800)
            wall = time.perf_counter() - t0
            row: dict[str, Any] = {"mode": "default", "cache": "fresh",
                                   "wall_s": round(wall, 1)}
            if proc.returncode != 0:
                row["error"] = (proc.stderr.strip().splitlines() or ["?"])[-1]
            runs.append(row)
    for r in runs:
        if "error" in r:
            continue
        key = f"{r['mode']}_{r['cache']}_s"
        out[key] = min(out.get(key, math.inf), r["wall_s"])
    return out


# ------------------------------------------------------------------------------- (e)
def bench_sweep(quick: bool = True) -> dict[str, Any]:
    """Sweep throughput against workers (:func:`twistkit.bench.sweep.bench_sweep`): the
    configurable sweep, and the fixed ``long`` (points of >= 1 s) and ``short`` cases."""
    from twistkit.bench.sweep import bench_sweep as _bench_sweep

    return {"available": True, **_bench_sweep(quick=quick)}


# ------------------------------------------------------------------------------- (f)
def _peak_rss_kb() -> int:
    """Peak RSS of this process image: ``VmHWM`` (reset by ``exec``), else ``getrusage``.

    ``ru_maxrss`` survives ``fork + exec`` on Linux, so a child of a large process would
    report its parent's peak; ``VmHWM`` belongs to the child's own address space.
    """
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:  # pragma: no cover
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def _rss_now_kb() -> int:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") // 1024


def scale_run(n: int, t_end: float = 100.0, *, seed: int = 0, rtol: float = 1e-10,
              atol: float = 1e-12, progress: Callable[[float], None] | None = None
              ) -> dict[str, Any]:
    """One large ring run (paper's parameters) keeping only the final state.

    Reports wall time, steps, the final-state observables and the peak RSS
    (:func:`_peak_rss_kb`) above the RSS before the run, per oscillator.
    """
    from twistkit import estimators as est
    from twistkit.models.network import KuramotoProblem, paper_initial_deviation
    from twistkit.solve.kernels.integrator import integrate_spec
    from twistkit.solve.options import BuildPolicy, ComputeOptions, OutputOptions, StepControl

    # load the compiled code (and LLVM) before taking the reference RSS
    small = KuramotoProblem(Params(n=64, q=2, kappa=0.4, b1=0.55, b3=0.5), backend="numpy")
    small_spec = small.kernel_spec()
    assert small_spec is not None
    # the large run takes the numba path (threaded when that pays at this n), so warm up
    # that path, not the native library of small serial runs
    from twistkit.solve.kernels import use_parallel

    integrate_spec(small_spec, small.initial_deviation(0), np.array([0.0, 1.0]),
                   compute=ComputeOptions(parallel=use_parallel(n)),
                   build=BuildPolicy(native=False))
    rss0 = _rss_now_kb()
    p = Params(n=n, q=2, kappa=0.4, b1=0.55, b3=0.5)
    t0 = time.perf_counter()
    prob = KuramotoProblem(p, backend="numpy")
    spec = prob.kernel_spec()
    assert spec is not None
    y0 = paper_initial_deviation(n, seed)
    max0 = float(np.max(np.abs(y0)))
    # the final state alone is asked for (the initial one's figure is taken above), so no
    # copy of the initial state is kept: 8 B per oscillator
    sol = integrate_spec(spec, y0, np.array([0.0, t_end]), StepControl(rtol, atol),
                         output=OutputOptions(save_initial=False, overwrite_y0=True),
                         progress=progress)
    wall = time.perf_counter() - t0
    del y0
    v = sol.y[-1]
    fit = est.leading_term(prob.theta + v, p.q, offset=1)
    peak = _peak_rss_kb()
    return {
        "n": n, "t_end": t_end, "status": sol.status.name.lower(), "wall_s": round(wall, 2),
        "nfev": sol.nfev, "nsteps": sol.nsteps,
        "ns_per_osc_eval": round(wall / sol.nfev / n * 1e9, 2),
        "max_deviation_initial": max0, "max_deviation_final": float(np.max(np.abs(v))),
        "r_final": float(fit.r), "Omega_t_final": float(fit.Omega_t),
        "rss_before_mb": round(rss0 / 1024, 1), "peak_rss_mb": round(peak / 1024, 1),
        "bytes_per_osc": round((peak - rss0) * 1024 / n, 1),
    }


def best_scale_run(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """The fastest of repeated :func:`bench_memory` runs, with every run's wall time
    (``wall_all``) and the largest peak memory per oscillator (``bytes_per_osc_all``); a
    failed run is reported only if every run failed.

    Examples
    --------
    >>> best_scale_run([{"wall_s": 2.0, "bytes_per_osc": 9.0}, {"wall_s": 1.0,
    ...                 "bytes_per_osc": 9.5}])["wall_s"]
    1.0
    >>> best_scale_run([{"error": ["x"]}])
    {'error': ['x']}
    """
    good = [r for r in runs if "error" not in r and "wall_s" in r]
    if not good:
        return runs[-1]
    best = dict(min(good, key=lambda r: r["wall_s"]))
    best["wall_all"] = [r["wall_s"] for r in good]
    best["bytes_per_osc_all"] = [r.get("bytes_per_osc") for r in good]
    return best


#: Seconds the scale run's interpreter may take (:func:`bench_memory`).
SCALE_TIMEOUT_S = 900.0
#: Peak bytes per oscillator of the scale run (96 B measured since the seventh stop of issue
#: 14, with a margin) and of its interpreter (numba, NumPy, SciPy loaded: about 150 MB).
SCALE_BYTES_PER_OSC = 120.0
SCALE_BASE_BYTES = 3e8


def check_scale_run(n: int, t_end: float, timeout: float = SCALE_TIMEOUT_S) -> None:
    """Refuse a scale run (item (f)) that cannot fit in memory or finish in ``timeout``.

    Raises :class:`~twistkit.params.ParameterError` (one line: the parameter, its range and
    why) before anything runs: the memory from :data:`SCALE_BYTES_PER_OSC`, the time from
    one evaluation per unit time at :data:`~twistkit.params.MIN_S_PER_OSC_EVAL` (the scale
    run takes 8.5 evaluations per unit time), so only runs that would certainly be killed
    are refused.

    Examples
    --------
    >>> check_scale_run(10_000_000, 100.0)  # the benchmark's own: fits, about a minute
    >>> check_scale_run(10_000_000, 1e5)  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: scale_t = 100000.0 is too large: ...
    """
    from twistkit.params import ParameterError, require_memory

    require_memory("scale_n", n, SCALE_BYTES_PER_OSC * n + SCALE_BASE_BYTES,
                   "the scale run (f)")
    least = MIN_S_PER_OSC_EVAL * n * t_end
    if least > timeout:
        raise ParameterError(
            "scale_t", t_end, f"scale_n * scale_t <= {timeout / MIN_S_PER_OSC_EVAL:.3g}",
            f"too large: the scale run at n = {n:g} would take at least {least / 60:.0f} min, "
            f"over its limit of {timeout / 60:.0f} min")


def bench_memory(n: int = 1_000_000, t_end: float = 10.0,
                 timeout: float = SCALE_TIMEOUT_S) -> dict[str, Any]:
    """:func:`scale_run` in a fresh interpreter, so the peak RSS is that run's."""
    import twistkit

    src = str(Path(twistkit.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": src + os.pathsep + os.environ.get("PYTHONPATH", "")}
    code = ("import json,sys; from twistkit.bench.benchmark import scale_run; "
            f"print(json.dumps(scale_run({int(n)}, {float(t_end)!r})))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=timeout)
    if proc.returncode != 0:
        return {"n": n, "t_end": t_end, "error": proc.stderr.strip().splitlines()[-1:]}
    return json.loads(proc.stdout.strip().splitlines()[-1])


# ------------------------------------------------------------------------------- (g)
#: The hard case of the paper (sigma = pi/3, an oscillating state), at the tolerances of
#: issue 14: rtol 1e-9, atol 1e-11.
HARD_PARAMS: dict[str, Any] = dict(n=1000, q=2, kappa=0.4, sigma=math.pi / 3, b1=0.255, b3=0.5)
HARD_TOL: dict[str, Any] = dict(rtol=1e-9, atol=1e-11)


def _cli_json(args: list[str], env: dict[str, str] | None = None,
              timeout: float = 600) -> tuple[dict[str, Any], float]:
    """Run ``python -m twistkit ARGS --json`` in a fresh interpreter: (its JSON, process wall s)."""
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "twistkit", *args, "--json"],
                          capture_output=True, text=True, env=env, timeout=timeout)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"twistkit {' '.join(args)} failed: "
                           + (proc.stderr.strip().splitlines() or ["?"])[-1])
    return json.loads(proc.stdout), wall


def _hard_cli_args(t_end: float) -> list[str]:
    p = HARD_PARAMS
    return ["simulate", "--n", str(p["n"]), "--q", str(p["q"]), "--kappa", str(p["kappa"]),
            "--sigma", "pi/3", "--b1", str(p["b1"]), "--b3", str(p["b3"]),
            "--t-end", f"{t_end:g}", "--rtol", f"{HARD_TOL['rtol']:g}",
            "--atol", f"{HARD_TOL['atol']:g}"]


def bench_hard_case(t_end: float = 1000.0, repeats: int = 2) -> dict[str, Any]:
    """The hard case (sigma = pi/3, q = 2, kappa = 0.4, b1 = 0.255, b3 = 0.5, n = 1000).

    Three timings of the same run, with the same tolerances, in this run: twistkit in a warm
    process (best of ``repeats``), one ``twistkit simulate`` CLI call (its reported
    ``wall_s``, first-call overhead included, and the whole process), and the plain NumPy +
    SciPy DOP853 baseline (best of ``repeats``).  The first-call overhead is the CLI's
    ``wall_s`` minus the warm wall time.
    """
    from twistkit.bench.baselines import numpy_scipy_run
    from twistkit.experiments.simulate import simulate

    p = Params(**HARD_PARAMS)
    st = RunSettings(t_end=t_end, **HARD_TOL)
    simulate(p, st.replace(t_end=1.0))  # load the compiled code
    runs = [simulate(p, st) for _ in range(repeats)]
    best = min(runs, key=lambda r: r.wall_s)
    cli, cli_process = _cli_json(_hard_cli_args(t_end))
    base = min((numpy_scipy_run(p, t_end=t_end, seed=st.seed, **HARD_TOL)
                for _ in range(repeats)), key=lambda b: b["wall_s"])
    nfev = best.solution.nfev
    cli_wall = float(cli["wall_s"])
    return {
        "params": {**HARD_PARAMS, "sigma": "pi/3"}, "t_end": t_end, **HARD_TOL,
        "method": st.method,
        "warm_s": round(best.wall_s, 4), "nfev": nfev, "nsteps": best.solution.nsteps,
        "ns_per_osc_eval": round(best.wall_s / nfev / p.n * 1e9, 2),
        "cli_wall_s": round(cli_wall, 4), "cli_process_s": round(cli_process, 3),
        "first_call_overhead_s": round(max(cli_wall - best.wall_s, 0.0), 4),
        "baseline_s": round(base["wall_s"], 4), "baseline_nfev": base["nfev"],
        "nfev_ratio_vs_baseline": round(nfev / base["nfev"], 4),
        "ratio_warm": round(base["wall_s"] / best.wall_s, 2),
        "ratio_cli": round(base["wall_s"] / cli_wall, 2),
        "max_abs_diff_vs_baseline": float(np.max(np.abs(best.u[-1] - base["u"][-1]))),
    }


# ------------------------------------------------------------------------------- (h)
def bench_cold_start(t_end: float = 50.0) -> dict[str, Any]:
    """First ``twistkit simulate`` with an empty numba cache against a warm one, and ``--help``.

    Each call is a fresh interpreter with ``NUMBA_CACHE_DIR`` pointing at a new empty folder
    (what a fresh clone sees; the native library lives there too).

    * ``cold_s``: the first simulate there, as a user gets it (``TWISTKIT_COLD_START``
      unset: the reference path while a background warm-up compiles,
      :mod:`twistkit.solve.kernels.coldstart`); ``cold_fallback`` says whether it took it,
      ``background_warmup_s`` how long after that call the warm-up was done.
    * ``warm_s``: the same call once the cache is filled (best of two).
    * ``cold_compile_s``: the first simulate in another empty folder with
      ``TWISTKIT_COLD_START=compile`` (it compiles before it runs).
    * ``warmup_s``, ``first_after_warmup_s``: ``twistkit warmup`` in a third empty folder,
      then the first simulate.

    All are whole-process wall times.
    """
    from twistkit.solve.kernels import coldstart

    args = ["simulate", "--n", "1000", "--q", "2", "--kappa", "0.4", "--b1", "0.55",
            "--b3", "0.5", "--t-end", f"{t_end:g}"]
    base = {k: v for k, v in os.environ.items() if k != coldstart.ENV}
    with tempfile.TemporaryDirectory(prefix="twistkit-bench-cache-") as cache:
        env = {**base, "NUMBA_CACHE_DIR": cache}
        first, cold = _cli_json(args, env)
        t0 = time.perf_counter()
        time.sleep(0.5)  # the warm-up takes its lock within milliseconds of its start
        while coldstart.warmup_running(cache) and time.perf_counter() - t0 < 600:
            time.sleep(0.1)
        background = time.perf_counter() - t0
        _, warm = _cli_json(args, env)
        warm = min(warm, _cli_json(args, env)[1])
    with tempfile.TemporaryDirectory(prefix="twistkit-bench-cache-") as cache:
        _, cold_compile = _cli_json(args, {**base, "NUMBA_CACHE_DIR": cache,
                                           coldstart.ENV: "compile"})
    with tempfile.TemporaryDirectory(prefix="twistkit-bench-cache-") as cache:
        env = {**base, "NUMBA_CACHE_DIR": cache}
        _, warmup = _cli_json(["warmup"], env)
        _, after = _cli_json(args, env)
    helps = []
    for _ in range(3):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "twistkit", "--help"], capture_output=True,
                       check=True)
        helps.append(time.perf_counter() - t0)
    return {"t_end": t_end, "cold_s": round(cold, 2), "warm_s": round(warm, 2),
            "cold_minus_warm_s": round(cold - warm, 2),
            "cold_fallback": "cold_start" in first,
            "background_warmup_s": round(background, 2),
            "cold_compile_s": round(cold_compile, 2),
            "cold_compile_minus_warm_s": round(cold_compile - warm, 2),
            "warmup_s": round(warmup, 2),
            "first_after_warmup_s": round(after, 2),
            "after_warmup_minus_warm_s": round(after - warm, 2), "help_s": round(min(helps), 3)}


def kernel_info() -> dict[str, Any]:
    """Whether SVML and numba threads are active, and the kernels' own description."""
    import numba

    info: dict[str, Any] = {"svml": bool(numba.config.USING_SVML),
                            "threads": int(numba.get_num_threads())}
    try:
        from twistkit.solve import kernels

        extra = getattr(kernels, "kernel_info", None)
        if extra is not None:
            info.update(extra())
    except Exception as err:  # pragma: no cover - reported, not fatal
        info["error"] = str(err)
    try:
        info["threading_layer"] = numba.threading_layer()
    except ValueError:  # no parallel region has run yet
        info.setdefault("threading_layer", None)
    return info


# ------------------------------------------------------------------------------- (i)
def bench_bandwidth(n: int = 10_000_000, repeats: int = 3) -> dict[str, Any]:
    """Memory bandwidth on one core and on numba's threads, and the ring rhs's floor.

    :func:`twistkit.bench.bandwidth.bandwidth` (read, write and update GB/s of rows of ``n``
    nodes) and :func:`~twistkit.bench.bandwidth.ring_floor_ns`: the ns per node that the
    ring rhs's traffic (:data:`~twistkit.bench.bandwidth.RING_TRAFFIC`) takes at those
    bandwidths.  Measured at the largest ``n`` of item (a), so that it compares with the rhs
    figure at that ``n`` (above the caches at n = 1e7; at smaller ``n`` the rows may be in
    the last-level cache, and the floor is that cache's).
    """
    import numba

    from twistkit.bench.bandwidth import RING_TRAFFIC, bandwidth, ring_floor_ns

    one = bandwidth(n, threads=1, repeats=repeats)
    par = bandwidth(n, threads=numba.get_num_threads(), repeats=repeats)
    return {"n": n, "one_core": one, "threads": par, "traffic_bytes_per_node": RING_TRAFFIC,
            "floor_ns_per_osc": {"n": n, "one_core": ring_floor_ns(one),
                                 "threads": ring_floor_ns(par), "thread_count": par["threads"]}}


# ------------------------------------------------------------------------------- all
def run_benchmarks(quick: bool = False, *, rhs_max_n: int | None = None,
                   scale_n: int | None = None, scale_t: float | None = None,
                   with_reproduce: bool = False, kuramoto: bool = True,
                   cold_start: bool = True,
                   log: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run items (a)-(i) and summarise issue 14's goals (:func:`goals`).

    ``quick`` keeps the whole run to a few minutes (smaller n, fewer repeats, a smaller
    memory run).  The full run measures the scale goal itself (``n = 1e7, t = 100``).
    """
    log = log or (lambda s: None)
    sn = scale_n or (200_000 if quick else 10_000_000)
    st = scale_t or (10.0 if quick else 100.0)
    check_scale_run(sn, st)  # before anything runs
    t_start = time.perf_counter()
    out: dict[str, Any] = {"quick": quick, "machine": machine_info()}
    out["kernels"] = kernel_info()
    max_n = rhs_max_n or (1_000_000 if quick else 10_000_000)
    ns = tuple(n for n in (1000, 10_000, 100_000, 1_000_000, 10_000_000) if n <= max_n)
    log(f"(a) rhs cost for n = {', '.join(f'{n:.0e}' for n in ns)}")
    rows = bench_rhs(ns, min_time=0.15 if quick else 0.5)
    out["rhs"] = rows
    out["rhs_ns_per_osc"] = {str(r["n"]): r["ns_per_osc"] for r in rows
                             if r["graph"] == "ring" and r["backend"] == "numba"}
    out["rhs_ns_per_osc_numpy"] = {str(r["n"]): r["ns_per_osc"] for r in rows
                                   if r["graph"] == "ring" and r["backend"] == "numpy"}
    out["rhs_ns_per_osc_complete"] = {str(r["n"]): r["ns_per_osc"] for r in rows
                                      if r["graph"] == "complete" and r["backend"] == "numba"}
    log("(a') rhs cost on one core")
    single = bench_rhs(ns, backends=("numba",), min_time=0.15 if quick else 0.5, threads=1)
    out["rhs_single_core"] = single
    out["rhs_ns_per_osc_single_core"] = {str(r["n"]): r["ns_per_osc"] for r in single
                                         if r["graph"] == "ring"}
    out["rhs_ns_per_osc_complete_single_core"] = {
        str(r["n"]): r["ns_per_osc"] for r in single if r["graph"] == "complete"}
    log(f"(i) memory bandwidth at n = {ns[-1]:.0e}, and the floor it puts under the ring rhs")
    out["bandwidth"] = bench_bandwidth(ns[-1], repeats=2 if quick else 3)
    out["rhs_floor_ns_per_osc"] = out["bandwidth"]["floor_ns_per_osc"]
    log("(b) the paper's run against NumPy + SciPy")
    paper = bench_paper_run(repeats=2 if quick else 3)
    out["paper_run"] = paper
    for k in ("paper_run_s", "baseline_run_s", "ratio_vs_baseline"):
        out[k] = paper[k]
    log("(g) the hard case (sigma = pi/3) against NumPy + SciPy, warm and one CLI call")
    hard = bench_hard_case(repeats=2 if quick else 3)
    out["hard_case"] = hard
    for k in ("ratio_warm", "ratio_cli", "ns_per_osc_eval", "first_call_overhead_s"):
        out[f"hard_case_{k}"] = hard[k]
    if kuramoto:
        log("(c) the uncontrolled problem against the kuramoto package")
        out["kuramoto"] = bench_kuramoto((1000,) if quick else (1000, 2000),
                                         t_end=5.0 if quick else 20.0)
    else:
        out["kuramoto"] = {"available": False, "message": "skipped (--no-kuramoto)"}
    if with_reproduce:
        log("(d) twistkit reproduce (warm, then a fresh numba cache)")
        out["reproduce"] = bench_reproduce(("default",) if quick else ("default", "full"),
                                           repeats=1 if quick else 2)
    else:
        import importlib.util

        avail = importlib.util.find_spec("twistkit.reproduce") is not None
        out["reproduce"] = {"available": avail, "message": (
            "not run (pass --with-reproduce; it takes minutes)" if avail
            else "twistkit.reproduce is not available")}
    log("(e) sweep throughput")
    try:
        out["sweep"] = bench_sweep(quick=quick)
    except Exception as err:  # the sweep engine is someone else's; report, don't die
        out["sweep"] = {"available": False, "message": f"bench_sweep failed: {err}"}
    if cold_start:
        log("(h) cold start: first twistkit simulate with an empty numba cache")
        out["cold_start"] = bench_cold_start()
    else:
        out["cold_start"] = {"available": False, "message": "skipped (--no-cold-start)"}
    log(f"(f) memory and scale: ring n = {sn:.0e}, t = {st:g}")
    out["memory"] = best_scale_run([bench_memory(sn, st) for _ in range(1 if quick else 2)])
    out["memory_bytes_per_osc"] = out["memory"].get("bytes_per_osc")
    out["goals"] = goals(out)
    try:
        out["machine"]["loadavg_end"] = [round(x, 2) for x in os.getloadavg()]
    except OSError:  # pragma: no cover
        pass
    out["total_s"] = round(time.perf_counter() - t_start, 1)
    return out


#: Issue 14's goals: (key, description, target, 'min' (figure >= target) or 'max').
GOALS: tuple[tuple[str, str, float, str], ...] = (
    ("hard_warm", "hard case, warm process: speed-up vs NumPy + SciPy", 10.0, "min"),
    ("hard_cli", "hard case, one CLI call: speed-up vs NumPy + SciPy", 5.0, "min"),
    ("first_call", "first-call overhead of one CLI call (s)", 0.1, "max"),
    ("hard_ns", "hard case: ns per oscillator per evaluation (n = 1000)", 8.0, "max"),
    ("rhs_threads", "rhs at n >= 1e5, default threads (ns/osc, worst n)", 3.0, "max"),
    ("rhs_single", "rhs at n >= 1e5, one core (ns/osc, worst n)", 5.0, "max"),
    ("sweep_long", "sweep, 2 workers / 1 worker, points >= 1 s", 1.8, "min"),
    ("sweep_short", "sweep, 2 workers / 1 worker, short points", 1.0, "min"),
    ("cold", "first simulate, empty cache, minus a warm one (s)", 2.0, "max"),
    ("cold_warmup", "the same after the install's twistkit warmup (s)", 2.0, "max"),
    ("help", "twistkit --help (s)", 0.2, "max"),
    ("reproduce_warm", "twistkit reproduce, warm (s)", 15.0, "max"),
    ("reproduce_fresh", "twistkit reproduce, fresh numba cache (s)", 25.0, "max"),
    ("reproduce_full", "twistkit reproduce --full, warm (s)", 60.0, "max"),
    ("scale_time", "ring n = 1e7, t = 100: wall (s)", 60.0, "max"),
    ("scale_memory", "ring n = 1e7, t = 100: bytes per oscillator", 100.0, "max"),
)


def goals(res: dict[str, Any]) -> list[dict[str, Any]]:
    """Each goal of issue 14 with the figure this run measured and whether it holds.

    A figure this run did not measure (item skipped, or the scale run at another n) is
    reported as ``None`` with ``met: None``.
    """
    hard = res.get("hard_case", {})
    big = {k: v for k, v in res.get("rhs_ns_per_osc", {}).items() if int(k) >= 100_000}
    big1 = {k: v for k, v in res.get("rhs_ns_per_osc_single_core", {}).items()
            if int(k) >= 100_000}
    sw = res.get("sweep", {})
    cold = res.get("cold_start", {})
    rep = res.get("reproduce", {})
    mem = res.get("memory", {})
    at_scale = mem.get("n") == 10_000_000 and mem.get("t_end") == 100.0 and "error" not in mem
    figure: dict[str, Any] = {
        "hard_warm": hard.get("ratio_warm"), "hard_cli": hard.get("ratio_cli"),
        "first_call": hard.get("first_call_overhead_s"), "hard_ns": hard.get("ns_per_osc_eval"),
        "rhs_threads": max(big.values()) if big else None,
        "rhs_single": max(big1.values()) if big1 else None,
        "sweep_long": (sw.get("long") or {}).get("ratio"),
        "sweep_short": (sw.get("short") or {}).get("ratio"),
        "cold": cold.get("cold_minus_warm_s"), "help": cold.get("help_s"),
        "cold_warmup": cold.get("after_warmup_minus_warm_s"),
        "reproduce_warm": rep.get("default_warm_s"),
        "reproduce_fresh": rep.get("default_fresh_s"),
        "reproduce_full": rep.get("full_warm_s"),
        "scale_time": mem.get("wall_s") if at_scale else None,
        "scale_memory": mem.get("bytes_per_osc") if at_scale else None,
    }
    out = []
    for key, text, target, sense in GOALS:
        x = figure.get(key)
        met = None if x is None else (x >= target if sense == "min" else x <= target)
        out.append({"goal": key, "what": text, "target": target,
                    "sense": ">=" if sense == "min" else "<=", "measured": x, "met": met})
    return out


def _num(x: Any, fmt: str) -> str:
    """``x`` formatted, or ``-`` for a figure that was not measured (None or NaN)."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return format(x, fmt)


def write_report(res: dict[str, Any], md_path: str | os.PathLike | None = None,
                 png_path: str | os.PathLike | None = None) -> str:
    """Markdown tables of a :func:`run_benchmarks` result (and the log-log rhs plot)."""
    from twistkit.io import write_text_atomic

    lines = []
    m = res["machine"]
    kin = res.get("kernels", {})
    load_end = m.get("loadavg_end")
    lines += ["## Measured results", "",
              f"Machine: {m['cpu']}, {m['cores']} cores, load average {m['loadavg']} at the "
              f"start" + (f" and {load_end} at the end" if load_end else "") + f"; Python "
              f"{m['python']}, NumPy {m['numpy']}, SciPy {m['scipy']}, numba {m['numba']}.  "
              f"numba threads: {kin.get('threads')} (threading layer "
              f"{kin.get('threading_layer')}), SVML: {'on' if kin.get('svml') else 'off'}"
              + (f", sin/cos: {kin['sincos']}" if kin.get("sincos") else "")
              + (f", {kin['vector_bits']}-bit vectors" if kin.get("vector_bits") else "")
              + (f", parallel above n = {kin['parallel_threshold']}"
                 if kin.get("parallel_threshold") else "")
              + ".  Times are the best of several repeats; the machine may be shared.", ""]
    if res.get("goals"):
        lines += ["### Goals of round two", "", "| goal | target | measured | met |",
                  "|---|---:|---:|:---:|"]
        for g in res["goals"]:
            x = g["measured"]
            mark = "-" if g["met"] is None else ("yes" if g["met"] else "**no**")
            lines.append(f"| {g['what']} | {g['sense']} {g['target']:g} | "
                         f"{'not measured' if x is None else f'{x:g}'} | {mark} |")
        lines.append("")
        fl = res.get("rhs_floor_ns_per_osc")
        if fl:
            lines += [f"The ring rhs's floor at n = {fl['n']:.0e}, from its traffic and this "
                      f"machine's memory bandwidth (item (i)): {fl['one_core']:.2f} ns per "
                      f"oscillator on one core, {fl['threads']:.2f} ns with "
                      f"{fl['thread_count']} threads.", ""]
    lines += ["### (a) Right-hand side, ns per oscillator per evaluation", "",
              "| n | ring numpy | ring numba | ring numba, 1 core | complete numpy | "
              "complete numba | complete numba, 1 core |",
              "|---:|---:|---:|---:|---:|---:|---:|"]
    table: dict[int, dict[str, float]] = {}
    for r in res["rhs"]:
        table.setdefault(r["n"], {})[f"{r['graph']} {r['backend']}"] = r["ns_per_osc"]
    for r in res.get("rhs_single_core", []):
        table.setdefault(r["n"], {})[f"{r['graph']} {r['backend']} 1"] = r["ns_per_osc"]
    for n, d in sorted(table.items()):
        cells = [d.get(k) for k in ("ring numpy", "ring numba", "ring numba 1",
                                    "complete numpy", "complete numba", "complete numba 1")]
        lines.append(f"| {n:.0e} | " + " | ".join("-" if c is None else f"{c:.2f}"
                                                  for c in cells) + " |")
    p = res["paper_run"]
    lines += ["", "### (b) The paper's run (n = 1000, t = 1000, q = 2, kappa = 0.4, sigma = 0, "
              "b1 = 0.55, b3 = 0.5; rtol 1e-10, atol 1e-12)", "",
              "| implementation | wall s | rhs evaluations |", "|---|---:|---:|",
              f"| twistkit dop853-numba (compiled integrator + kernels) | {p['paper_run_s']:.3f} "
              f"| {p['paper_run_nfev']} |",
              f"| twistkit, SciPy DOP853 + numba rhs | {p['scipy_dop853_numba_rhs_s']:.3f} | |",
              f"| twistkit, SciPy DOP853 + NumPy rhs | {p['scipy_dop853_numpy_rhs_s']:.3f} | |",
              f"| baseline: plain NumPy + SciPy DOP853, u-state | {p['baseline_run_s']:.3f} | "
              f"{p['baseline_nfev']} |", "",
              f"Speed-up against the baseline: **{p['ratio_vs_baseline']:.1f}x**; final phases "
              f"agree to {p['max_abs_diff_vs_baseline']:.1e}; final max deviation "
              f"{p['max_deviation']:.1e}."]
    h = res.get("hard_case")
    if h and "warm_s" in h:
        lines += ["", "### (g) The hard case (n = 1000, t = 1000, q = 2, kappa = 0.4, "
                  "sigma = pi/3, b1 = 0.255, b3 = 0.5; rtol 1e-9, atol 1e-11)", "",
                  "| run | wall s | rhs evaluations | speed-up |", "|---|---:|---:|---:|",
                  f"| twistkit {h['method']}, warm process | {h['warm_s']:.3f} | {h['nfev']} | "
                  f"{h['ratio_warm']:.1f}x |",
                  f"| one `twistkit simulate` call (its `wall_s`) | {h['cli_wall_s']:.3f} | | "
                  f"{h['ratio_cli']:.1f}x |",
                  f"| the same call, whole process | {h['cli_process_s']:.2f} | | |",
                  f"| baseline: plain NumPy + SciPy DOP853 | {h['baseline_s']:.3f} | "
                  f"{h['baseline_nfev']} | 1x |", "",
                  f"{h['ns_per_osc_eval']:.1f} ns per oscillator per evaluation; first-call "
                  f"overhead {h['first_call_overhead_s']:.3f} s; evaluations "
                  f"{h['nfev_ratio_vs_baseline']:.3f} of the baseline's; final phases agree to "
                  f"{h['max_abs_diff_vs_baseline']:.1e}."]
    c = res.get("cold_start")
    if c and "cold_s" in c:
        lines += ["", "### (h) Cold start (fresh interpreter each; `NUMBA_CACHE_DIR` empty for "
                  "the first call)", "", "| call | process wall s |", "|---|---:|",
                  f"| first `twistkit simulate` (n = 1000, t = {c['t_end']:g}), empty cache"
                  + (" (reference path, background warm-up)"
                     if c.get("cold_fallback") else "") + f" | {c['cold_s']:.2f} |",
                  f"| the background warm-up, done after | "
                  f"{_num(c.get('background_warmup_s'), '.2f')} |",
                  f"| the same call, cache filled | {c['warm_s']:.2f} |",
                  f"| first call with `TWISTKIT_COLD_START=compile`, empty cache | "
                  f"{_num(c.get('cold_compile_s'), '.2f')} |",
                  f"| `twistkit warmup` (install step), empty cache | "
                  f"{_num(c.get('warmup_s'), '.2f')} |",
                  f"| first `twistkit simulate` after it | "
                  f"{_num(c.get('first_after_warmup_s'), '.2f')} |",
                  f"| `twistkit --help` | {c['help_s']:.3f} |"]
    k = res["kuramoto"]
    lines += ["", "### (c) Uncontrolled problem against the `kuramoto` package", ""]
    if k.get("available"):
        lines += [f"Tolerances: {k['tolerances']}.", "",
                  "| n | t | twistkit s | kuramoto s | ratio | per-evaluation ratio | "
                  "max abs diff of final phases |", "|---:|---:|---:|---:|---:|---:|---:|"]
        for r in k["runs"]:
            lines.append(f"| {r['n']} | {r['t_end']:g} | {r['twistkit_s']:.4f} | "
                         f"{r['kuramoto_s']:.2f} | {r['ratio']:.0f}x | "
                         f"{r['per_eval_ratio']:.0f}x | {r['max_abs_diff_final']:.1e} |")
    else:
        lines.append(k.get("message", "not available"))
    lines += ["", "### (d) Reproduction wall times", ""]
    rep = res["reproduce"]
    if rep.get("runs"):
        lines += ["| mode | numba cache | wall s |", "|---|---|---:|"] + [
            f"| {r['mode']} | {r.get('cache', 'warm')} | {r['wall_s']:.1f} |"
            for r in rep["runs"]]
    else:
        lines.append(rep.get("message", "not available"))
    lines += ["", "### (e) Sweep throughput", ""]
    sw = res["sweep"]
    if sw.get("available") and sw.get("runs"):
        lines += ["| workers | wall s | points/s |", "|---:|---:|---:|"] + [
            f"| {r['workers']} | {r['wall_s']} | {r['points_per_s']} |" for r in sw["runs"]]
        if "ratio" in sw:
            lines.append(f"\nThroughput ratio: {sw['ratio']}.")
        for key, name in (("long", "long points"), ("short", "short points")):
            part = sw.get(key)
            if part:
                lines.append(f"\n{name.capitalize()}: {part['points']} points of about "
                             f"{part['point_s']:.3g} s; 1 worker {part['t1_s']:.2f} s, 2 workers "
                             f"{part['t2_s']:.2f} s; ratio {part['ratio']:.2f}.")
    else:
        lines.append(sw.get("message", "not available"))
    bw = res.get("bandwidth")
    if bw:
        tr = bw["traffic_bytes_per_node"]
        measured = {"one_core": res.get("rhs_ns_per_osc_single_core", {}).get(str(bw["n"])),
                    "threads": res.get("rhs_ns_per_osc", {}).get(str(bw["n"]))}
        lines += ["", f"### (i) Memory bandwidth (rows of n = {bw['n']:.0e}) and the ring "
                  "rhs's floor", "",
                  f"The ring rhs moves, per node and evaluation, {tr['read']} B read, "
                  f"{tr['write']} B written and {tr['update']} B updated in place "
                  "(`twistkit.bench.bandwidth`); the floor is the sum of each over its "
                  "bandwidth.", "",
                  "| | threads | read GB/s | write GB/s | update GB/s | floor ns/osc | "
                  "rhs measured ns/osc |", "|---|---:|---:|---:|---:|---:|---:|"]
        for key, name in (("one_core", "one core"), ("threads", "default threads")):
            b = bw[key]
            lines.append(f"| {name} | {b['threads']} | {b['read']:.1f} | {b['write']:.1f} | "
                         f"{b['update']:.1f} | {bw['floor_ns_per_osc'][key]:.2f} | "
                         f"{_num(measured[key], '.2f')} |")
    mem = res["memory"]
    lines += ["", "### (f) Memory and wall time of a large ring run", ""]
    if "nsteps" not in mem:
        lines.append(f"failed: {mem.get('error', 'not measured')}")
    elif "error" in mem:
        lines.append(f"failed: {mem['error']}")
    else:
        lines += ["| n | t | wall s | steps | rhs evals | ns/osc/eval | peak RSS MB | "
                  "bytes/osc |", "|---:|---:|---:|---:|---:|---:|---:|---:|",
                  f"| {mem['n']:.0e} | {mem['t_end']:g} | {mem['wall_s']} | {mem['nsteps']} | "
                  f"{mem['nfev']} | {mem['ns_per_osc_eval']} | {mem['peak_rss_mb']} | "
                  f"{mem['bytes_per_osc']} |"]
        if len(mem.get("wall_all", [])) > 1:
            lines.append(f"\nBest of {len(mem['wall_all'])} runs (wall s: "
                         + ", ".join(f"{w:g}" for w in mem["wall_all"]) + ").")
    lines.append("")
    text = "\n".join(lines)
    if png_path is not None:
        plot_rhs(res["rhs"], png_path, res.get("rhs_single_core"), res.get("goals"))
    if md_path is not None:
        write_text_atomic(md_path, text)
    return text


def plot_rhs(rows: list[dict[str, Any]], path: str | os.PathLike,
             single: list[dict[str, Any]] | None = None,
             goal_rows: list[dict[str, Any]] | None = None) -> None:
    """The benchmark's figure: rhs cost against n, and (with ``goal_rows``) the goals.

    Left: ns per oscillator per rhs evaluation against n (log n), NumPy and numba, ring and
    complete graph, the default thread count and (``single``) one core, with the 3 and 5 ns
    goals.  Right: each goal's figure as a multiple of its target, oriented so that 1 or
    more means met.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from twistkit.io import atomic_path

    ncols = 2 if goal_rows else 1
    fig, axes = plt.subplots(1, ncols, figsize=(6.2 * ncols, 4.4), squeeze=False)
    ax = axes[0, 0]
    series = [(rows, "numpy", "o--", ""), (rows, "numba", "s-", ""),
              (single or [], "numba", "^:", ", 1 core")]
    for graph, color in (("ring", "C0"), ("complete", "C1")):
        for src, backend, style, tag in series:
            sel = [r for r in src if r["graph"] == graph and r["backend"] == backend]
            if not sel:
                continue
            threads = sel[0].get("threads")
            label = f"{graph}, {backend}{tag}"
            if backend == "numba" and not tag and threads:
                label += f" ({threads} thread{'s' if threads != 1 else ''})"
            n = np.array([r["n"] for r in sel], dtype=float)
            ax.semilogx(n, [r["ns_per_osc"] for r in sel], style, color=color,
                        alpha=0.55 if backend == "numpy" else 1.0, label=label)
    ax.axhline(3.0, color="green", lw=0.8, ls="--", label="goal, both cores (3 ns)")
    ax.axhline(5.0, color="gray", lw=0.8, ls="--", label="goal, one core (5 ns)")
    ax.set_yscale("log")
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi * 8)  # room for the legend above the curves
    ax.set_xlabel("n (oscillators)")
    ax.set_ylabel("ns per oscillator per rhs evaluation")
    ax.set_title("right-hand side cost")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6.5, ncol=2, loc="upper center")
    if goal_rows:
        ax2 = axes[0, 1]
        sel = [g for g in goal_rows if g["measured"] not in (None, 0)]
        # a "<=" figure at or below zero (a difference) is met by any margin: drawn at 10
        score = [min((g["measured"] / g["target"]) if g["sense"] == ">=" else
                     (g["target"] / g["measured"] if g["measured"] > 0 else 10.0), 10.0)
                 for g in sel]
        y = np.arange(len(sel))[::-1]
        ax2.barh(y, score, color=["C2" if g["met"] else "C3" for g in sel])
        ax2.axvline(1.0, color="k", lw=1)
        ax2.set_yticks(y)
        ax2.set_yticklabels([g["what"] for g in sel], fontsize=6.5)
        ax2.set_xscale("log")
        from matplotlib.ticker import FormatStrFormatter, NullFormatter

        ax2.xaxis.set_major_formatter(FormatStrFormatter("%g"))
        ax2.xaxis.set_minor_formatter(NullFormatter())
        ax2.set_xlabel("figure relative to the goal (>= 1: met)")
        ax2.set_title("goals of round two (green: met)")
        ax2.grid(True, axis="x", which="both", alpha=0.3)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
