"""The benchmark's timed items that run in this process (:mod:`twistkit.bench.benchmark`).

(a) :func:`bench_rhs` -- ns per oscillator per right-hand-side evaluation, ring and complete
    graph, NumPy reference and numba backend;
(b) :func:`bench_paper_run` -- the paper's run against :mod:`twistkit.bench.baselines`;
(c) :func:`bench_kuramoto` -- the uncontrolled problem against the PyPI ``kuramoto`` package;
(d) :func:`bench_reproduce` -- ``twistkit reproduce`` wall times;
(e) :func:`bench_sweep` -- sweep throughput against workers;
(g) :func:`bench_hard_case` -- the hard case (sigma = pi/3), warm and as one CLI call;
(i) :func:`bench_bandwidth` -- the memory bandwidth and the ring rhs's floor.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import time
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from twistkit.bench.timing import ROUNDS, best_time, cli_json, in_turn, load_line, median
from twistkit.params import Params, RunSettings

__all__ = [
    "PAPER_PARAMS",
    "HARD_PARAMS",
    "HARD_TOL",
    "bench_rhs",
    "bench_paper_run",
    "bench_kuramoto",
    "bench_reproduce",
    "bench_sweep",
    "bench_hard_case",
    "bench_bandwidth",
]

#: The paper's run (section 5, Fig. 3).
PAPER_PARAMS: dict[str, Any] = dict(n=1000, q=2, kappa=0.4, sigma=0.0, b1=0.55, b3=0.5)


# ------------------------------------------------------------------------------- (a)
def bench_rhs(ns: tuple[int, ...] = (1000, 10_000, 100_000, 1_000_000, 10_000_000),
              graphs: tuple[str, ...] = ("ring", "complete"),
              backends: tuple[str, ...] = ("numpy", "numba"),
              min_time: float = 0.3, threads: int | None = None,
              rounds: int = ROUNDS) -> list[dict[str, Any]]:
    """ns per oscillator per rhs evaluation (random state, paper's feedback gains).

    ``threads``: numba's thread count during the measurement (``None``: the default, i.e. the
    configuration a run uses; ``1``: one core).  Each numba figure is the median of
    ``rounds`` sweeps over all ``n`` (each the best of repeats lasting ``min_time``; all
    listed under ``runs``); the NumPy reference is timed in the first sweep only.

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
        rows = _bench_rhs_rows(ns, graphs, backends, min_time, KuramotoProblem, rounds)
    finally:
        numba.set_num_threads(saved)
    used = threads if threads is not None else saved
    for r in rows:
        r["threads"] = used
    return rows


def _bench_rhs_rows(ns, graphs, backends, min_time, KuramotoProblem, rounds
                    ) -> list[dict[str, Any]]:
    """The rows of :func:`bench_rhs`: at each ``n``, ``rounds`` rounds over the graphs and
    backends in turn (only one ``n``'s rows in memory at a time)."""
    rows = []
    for n in ns:
        calls = []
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
                calls.append(({"n": n, "graph": graph, "backend": backend}, call))
        runs: list[list[float]] = [[] for _ in calls]
        for r in range(max(1, rounds)):
            for (row, call), got in zip(calls, runs, strict=True):
                if r and row["backend"] != "numba":
                    continue
                dt = best_time(call, min_time=min_time, min_reps=2 if n >= 1e7 else 3)
                got.append(round(dt / n * 1e9, 3))
        rows += [{**row, "ns_per_osc": median(got), "runs": got}
                 for (row, _), got in zip(calls, runs, strict=True)]
        del calls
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
    walls: dict[str, list[float]] = {}
    for r in runs:
        if "error" not in r:
            walls.setdefault(f"{r['mode']}_{r['cache']}_s", []).append(r["wall_s"])
    for key, xs in walls.items():
        out[key] = median(xs)
    out["repeats"] = max(1, repeats)
    return out


# ------------------------------------------------------------------------------- (e)
def bench_sweep(quick: bool = True) -> dict[str, Any]:
    """Sweep throughput against workers (:func:`twistkit.bench.sweep.bench_sweep`): the
    configurable sweep, and the fixed ``long`` (points of >= 1 s) and ``short`` cases."""
    from twistkit.bench.sweep import bench_sweep as _bench_sweep

    return {"available": True, **_bench_sweep(quick=quick)}


# ------------------------------------------------------------------------------- (g)
#: The hard case of the paper (sigma = pi/3, an oscillating state), at rtol 1e-9, atol 1e-11.
HARD_PARAMS: dict[str, Any] = dict(n=1000, q=2, kappa=0.4, sigma=math.pi / 3, b1=0.255, b3=0.5)
HARD_TOL: dict[str, Any] = dict(rtol=1e-9, atol=1e-11)


def _hard_cli_args(t_end: float) -> list[str]:
    p = HARD_PARAMS
    return ["simulate", "--n", str(p["n"]), "--q", str(p["q"]), "--kappa", str(p["kappa"]),
            "--sigma", "pi/3", "--b1", str(p["b1"]), "--b3", str(p["b3"]),
            "--t-end", f"{t_end:g}", "--rtol", f"{HARD_TOL['rtol']:g}",
            "--atol", f"{HARD_TOL['atol']:g}"]


def bench_hard_case(t_end: float = 1000.0, repeats: int = ROUNDS) -> dict[str, Any]:
    """The hard case (sigma = pi/3, q = 2, kappa = 0.4, b1 = 0.255, b3 = 0.5, n = 1000).

    Three timings of the same run, with the same tolerances, taken in turn ``repeats`` times
    (:func:`~twistkit.bench.timing.in_turn`): twistkit in a warm process, one
    ``twistkit simulate`` CLI call (its reported ``wall_s``, first-call overhead included,
    and the whole process), and the plain NumPy + SciPy DOP853 baseline.  Every figure is
    the median of its runs (all listed under ``runs``); the first-call overhead is the
    median of the CLI's ``wall_s`` minus the warm wall time of the same round.
    """
    from twistkit.bench.baselines import numpy_scipy_run
    from twistkit.experiments.simulate import simulate

    p = Params(**HARD_PARAMS)
    st = RunSettings(t_end=t_end, **HARD_TOL)
    simulate(p, st.replace(t_end=1.0))  # load the compiled code
    keep: dict[str, Any] = {}
    cli_walls: list[float] = []

    def warm() -> float:
        keep["warm"] = simulate(p, st)
        return float(keep["warm"].wall_s)

    def cli() -> float:
        out, process = cli_json(_hard_cli_args(t_end))
        cli_walls.append(float(out["wall_s"]))
        return process

    def baseline() -> float:
        keep["base"] = numpy_scipy_run(p, t_end=t_end, seed=st.seed, **HARD_TOL)
        return float(keep["base"]["wall_s"])

    runs = in_turn({"warm": warm, "cli_process": cli, "baseline": baseline}, max(1, repeats))
    w, b = median(runs["warm"]), median(runs["baseline"])
    cw = median(cli_walls)
    best, base = keep["warm"], keep["base"]
    nfev = best.solution.nfev
    return {
        "params": {**HARD_PARAMS, "sigma": "pi/3"}, "t_end": t_end, **HARD_TOL,
        "method": st.method, "statistic": f"median of {len(runs['warm'])} runs taken in turn",
        "warm_s": round(w, 4), "nfev": nfev, "nsteps": best.solution.nsteps,
        "ns_per_osc_eval": round(w / nfev / p.n * 1e9, 2),
        "cli_wall_s": round(cw, 4), "cli_process_s": round(median(runs["cli_process"]), 3),
        "first_call_overhead_s": round(max(median(
            [c - x for c, x in zip(cli_walls, runs["warm"], strict=True)]), 0.0), 4),
        "baseline_s": round(b, 4), "baseline_nfev": base["nfev"],
        "nfev_ratio_vs_baseline": round(nfev / base["nfev"], 4),
        "ratio_warm": round(b / w, 2),
        "ratio_cli": round(b / cw, 2),
        "max_abs_diff_vs_baseline": float(np.max(np.abs(best.u[-1] - base["u"][-1]))),
        "runs": {"warm_s": runs["warm"], "cli_wall_s": cli_walls,
                 "cli_process_s": runs["cli_process"], "baseline_s": runs["baseline"]},
        "load": load_line(),
    }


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
