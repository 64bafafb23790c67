"""Benchmark of the compiled kernels; prints one JSON object.

Sections (each can be skipped):

``sincos``
    ns per element of the vectorised sin/cos against ``np.sin`` + ``np.cos`` and its largest
    difference from NumPy in ulp (random sample on ``[-1e5, 1e5]``).
``rhs``
    ns per oscillator per evaluation of ``NumbaRHS.into`` (what the benchmark's item (a)
    times), serial and threaded, ring and complete graph.
``hard``
    the hard case (``sigma = pi/3``, ``q = 2``, ``kappa = 0.4``, ``b1 = 0.255``,
    ``b3 = 0.5``, ``n = 1000``, ``t = 1000``, rtol 1e-9, atol 1e-11) in this process (warm),
    against the NumPy + SciPy baseline and SciPy's DOP853 over the same equations; also one
    ``twistkit simulate --json`` call of the same run (its ``wall_s``, first-call overhead
    included) and the first-call overhead of a fresh process (first minus second call).
``cold``
    ``twistkit simulate`` (n = 1000, t = 50) with an empty numba cache (``NUMBA_CACHE_DIR``
    in a temporary folder: what a fresh clone sees), then again with that cache.
``scale``
    :func:`twistkit.bench.scale.bench_memory` (wall time, peak RSS per oscillator) for
    ``--scale-n`` and ``--scale-t`` (long for n = 1e7: off unless asked).

Timings on a shared machine are noisy; ratios taken in the same process are more stable.

Usage::

    python benchmarks/bench_kernels.py [--skip cold,hard] [--scale-n 10000000 --scale-t 100]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
sys.path.insert(0, str(SRC))

import numpy as np  # noqa: E402

from twistkit.bench.timing import best_time as _best  # noqa: E402

HARD = dict(n=1000, q=2, kappa=0.4, sigma=math.pi / 3, b1=0.255, b3=0.5)
HARD_TOL = dict(rtol=1e-9, atol=1e-11)


def bench_sincos(n: int = 1_000_000) -> dict:
    from twistkit.solve.kernels import _numba as K

    u = np.random.default_rng(0).uniform(-K.SINCOS_FAST_MAX, K.SINCOS_FAST_MAX, n)
    c = u.copy()
    s = np.empty(n)

    def ours():
        c[:] = u
        K._sincos_range(c, s, 0, n)

    def copy_only():
        c[:] = u

    K.sincos(u[:10])
    ours()
    t_ours = _best(ours) - _best(copy_only)
    t_np = _best(lambda: (np.cos(u), np.sin(u)))
    cc, ss = K.sincos(u)
    ulp = max(float(np.max(np.abs(cc - np.cos(u)) / np.spacing(np.abs(np.cos(u))))),
              float(np.max(np.abs(ss - np.sin(u)) / np.spacing(np.abs(np.sin(u))))))
    return {"n": n, "ns_per_elem": round(t_ours / n * 1e9, 3),
            "numpy_ns_per_elem": round(t_np / n * 1e9, 3), "max_ulp_vs_numpy": ulp}


def bench_rhs(ns=(1000, 10_000, 100_000, 1_000_000)) -> list[dict]:
    from twistkit import KuramotoProblem, Params
    from twistkit.solve.kernels.numba_backend import NumbaRHS

    rows = []
    for n in ns:
        for graph, kappa in (("ring", 0.4), ("complete", 0.5)):
            prob = KuramotoProblem(Params(n=n, q=2, kappa=kappa, b1=0.55, b3=0.5), graph,
                                   backend="numpy")
            v = prob.initial_deviation(0)
            out = np.empty(n)
            row = {"n": n, "graph": graph}
            for name, par in (("serial", False), ("threaded", True)):
                rhs = NumbaRHS(prob.kernel_spec(), parallel=par)
                rhs.into(v, out)
                call = partial(rhs.into, v, out)
                row[f"{name}_ns_per_osc"] = round(_best(call) / n * 1e9, 3)
            rows.append(row)
    return rows


def _cli(args: list[str], env: dict | None = None) -> tuple[dict, float]:
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "twistkit", *args, "--json"],
                          capture_output=True, text=True, env=env, check=True)
    return json.loads(proc.stdout), time.perf_counter() - t0


def _hard_flags(t_end: float = 1000.0) -> list[str]:
    return ["simulate", "--n", str(HARD["n"]), "--q", str(HARD["q"]), "--kappa",
            str(HARD["kappa"]), "--sigma", "pi/3", "--b1", str(HARD["b1"]), "--b3",
            str(HARD["b3"]), "--t-end", str(t_end), "--rtol", "1e-9", "--atol", "1e-11"]


def _env() -> dict:
    return {**os.environ, "PYTHONPATH": str(SRC) + os.pathsep + os.environ.get("PYTHONPATH", "")}


def bench_first_call() -> dict:
    """First and second ``simulate()`` (t = 1) in a fresh process with a warm cache."""
    code = ("import time, math, json; t0 = time.perf_counter(); import twistkit as tk; "
            "t1 = time.perf_counter(); p = tk.Params(n=1000, q=2, kappa=0.4, sigma=math.pi/3, "
            "b1=0.255, b3=0.5); st = tk.RunSettings(t_end=1.0, rtol=1e-9, atol=1e-11); "
            "a = tk.simulate(p, st).wall_s; b = tk.simulate(p, st).wall_s; "
            "print(json.dumps({'import_s': t1 - t0, 'first_s': a, 'second_s': b}))")
    subprocess.run([sys.executable, "-c", code], capture_output=True, env=_env(), check=True)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=_env(), check=True)
    res = json.loads(out.stdout.strip().splitlines()[-1])
    res["first_call_overhead_s"] = res["first_s"] - res["second_s"]
    return {k: round(v, 4) for k, v in res.items()}


def bench_hard(repeats: int = 3) -> dict:
    from scipy.integrate import solve_ivp

    import twistkit as tk
    from twistkit.bench.baselines import numpy_scipy_run

    p = tk.Params(**HARD)
    st = tk.RunSettings(t_end=1000.0, method="dop853-numba", **HARD_TOL)
    tk.simulate(p, st.replace(t_end=1.0))
    runs = [tk.simulate(p, st) for _ in range(repeats)]
    ours = min(r.wall_s for r in runs)
    sol = runs[-1].solution
    base = min((numpy_scipy_run(p, t_end=1000.0, seed=st.seed, **HARD_TOL)
                for _ in range(repeats)), key=lambda b: b["wall_s"])
    prob = tk.KuramotoProblem(p, backend="numpy")
    v0 = prob.initial_deviation(st.seed)
    ref = solve_ivp(prob.rhs, (0.0, 1000.0), v0, method="DOP853", t_eval=st.t_eval(),
                    **HARD_TOL)
    cli, cli_total = _cli(_hard_flags(), _env())
    return {
        "params": {**HARD, "sigma": "pi/3"}, "t_end": 1000.0, **HARD_TOL,
        "ours_s": round(ours, 4), "ours_nfev": sol.nfev, "ours_nsteps": sol.nsteps,
        "ours_ns_per_osc_eval": round(ours / sol.nfev / p.n * 1e9, 2),
        "baseline_s": round(base["wall_s"], 4), "baseline_nfev": base["nfev"],
        "ratio_warm": round(base["wall_s"] / ours, 2),
        "scipy_dop853_same_equations_nfev": int(ref.nfev),
        "nfev_vs_scipy_same_equations": round(sol.nfev / ref.nfev - 1, 4),
        "cli_wall_s": cli["wall_s"], "cli_nfev": cli["nfev"], "cli_process_s": round(cli_total, 2),
        "ratio_cli": round(base["wall_s"] / cli["wall_s"], 2),
        "max_abs_diff_vs_baseline": float(np.max(np.abs(runs[-1].u[-1] - base["u"][-1]))),
        "first_call": bench_first_call(),
    }


def bench_cold() -> dict:
    flags = ["simulate", "--n", "1000", "--q", "2", "--kappa", "0.4", "--b1", "0.55", "--b3",
             "0.5", "--t-end", "50"]
    with tempfile.TemporaryDirectory(prefix="twistkit-numba-cache-") as cache:
        env = {**_env(), "NUMBA_CACHE_DIR": cache}
        first, first_total = _cli(flags, env)
        second, second_total = _cli(flags, env)
    return {"first_wall_s": first["wall_s"], "first_process_s": round(first_total, 2),
            "second_wall_s": second["wall_s"], "second_process_s": round(second_total, 2),
            "difference_s": round(first_total - second_total, 2)}


def bench_scale(n: int, t_end: float) -> dict:
    from twistkit.bench.scale import bench_memory

    return bench_memory(n, t_end, timeout=3600)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip", default="", help="comma-separated sections to skip")
    ap.add_argument("--rhs-n", default="1000,10000,100000,1000000")
    ap.add_argument("--scale-n", type=int, default=0, help="n of the scale run (0: skip)")
    ap.add_argument("--scale-t", type=float, default=100.0)
    args = ap.parse_args(argv)
    skip = {s for s in args.skip.split(",") if s}
    from twistkit.bench.timing import machine_info
    from twistkit.solve.kernels import kernel_info

    out: dict = {"machine": machine_info()}
    if "sincos" not in skip:
        out["sincos"] = bench_sincos()
    if "rhs" not in skip:
        out["rhs"] = bench_rhs(tuple(int(x) for x in args.rhs_n.split(",")))
    if "hard" not in skip:
        out["hard"] = bench_hard()
    if "cold" not in skip:
        out["cold"] = bench_cold()
    if args.scale_n > 0:
        out["scale"] = bench_scale(args.scale_n, args.scale_t)
    out["kernel_info"] = kernel_info()  # after the threaded runs: the layer is known
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
