"""Item (h) of the benchmark: the first ``twistkit simulate`` with an empty numba cache."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from typing import Any

from twistkit.bench.timing import ROUNDS, cli_json, median

__all__ = ["bench_cold_start"]


def bench_cold_start(t_end: float = 50.0, rounds: int = ROUNDS) -> dict[str, Any]:
    """First ``twistkit simulate`` with an empty numba cache against a warm one, and ``--help``.

    Each call is a fresh interpreter with ``NUMBA_CACHE_DIR`` pointing at a new empty folder
    (what a fresh clone sees; the native library lives there too).  ``rounds`` rounds, each
    taking every call below once in turn; every figure is the median of its rounds (all
    listed under ``runs``), each difference the median of the rounds' differences.

    * ``cold_s``: the first simulate there, as a user gets it (``TWISTKIT_COLD_START``
      unset: the reference path while a background warm-up compiles,
      :mod:`twistkit.solve.kernels.coldstart`); ``cold_fallback`` says whether it took it,
      ``background_warmup_s`` how long after that call the warm-up was done.
    * ``warm_s``: the same call once the cache is filled.
    * ``cold_compile_s``: the first simulate in another empty folder with
      ``TWISTKIT_COLD_START=compile`` (it compiles before it runs).
    * ``warmup_s``, ``first_after_warmup_s``: ``twistkit warmup`` in a third empty folder,
      then the first simulate.

    All are whole-process wall times.
    """
    runs: dict[str, list[float]] = {k: [] for k in (
        "cold", "background", "warm", "cold_compile", "warmup", "after", "help")}
    fallback = []
    for _ in range(max(1, rounds)):
        got, fell_back = _cold_round(t_end)
        fallback.append(fell_back)
        for k, v in got.items():
            runs[k].append(round(v, 3))
    m = {k: median(v) for k, v in runs.items()}

    def diff(a: str, b: str) -> float:
        return round(median([x - y for x, y in zip(runs[a], runs[b], strict=True)]), 2)

    return {"t_end": t_end, "rounds": max(1, rounds), "statistic": "median",
            "cold_s": round(m["cold"], 2), "warm_s": round(m["warm"], 2),
            "cold_minus_warm_s": diff("cold", "warm"),
            "cold_fallback": all(fallback),
            "background_warmup_s": round(m["background"], 2),
            "cold_compile_s": round(m["cold_compile"], 2),
            "cold_compile_minus_warm_s": diff("cold_compile", "warm"),
            "warmup_s": round(m["warmup"], 2),
            "first_after_warmup_s": round(m["after"], 2),
            "after_warmup_minus_warm_s": diff("after", "warm"), "help_s": round(m["help"], 3),
            "runs": runs}


def _cold_round(t_end: float) -> tuple[dict[str, float], bool]:
    """One round of :func:`bench_cold_start`: its process wall times, and whether the first
    call took the reference path."""
    from twistkit.solve.kernels import coldstart

    args = ["simulate", "--n", "1000", "--q", "2", "--kappa", "0.4", "--b1", "0.55",
            "--b3", "0.5", "--t-end", f"{t_end:g}"]
    base = {k: v for k, v in os.environ.items() if k != coldstart.ENV}
    with tempfile.TemporaryDirectory(prefix="twistkit-bench-cache-") as cache:
        env = {**base, "NUMBA_CACHE_DIR": cache}
        first, cold = cli_json(args, env)
        t0 = time.perf_counter()
        time.sleep(0.5)  # the warm-up takes its lock within milliseconds of its start
        while coldstart.warmup_running(cache) and time.perf_counter() - t0 < 600:
            time.sleep(0.1)
        background = time.perf_counter() - t0
        _, warm = cli_json(args, env)
    with tempfile.TemporaryDirectory(prefix="twistkit-bench-cache-") as cache:
        _, cold_compile = cli_json(args, {**base, "NUMBA_CACHE_DIR": cache,
                                           coldstart.ENV: "compile"})
    with tempfile.TemporaryDirectory(prefix="twistkit-bench-cache-") as cache:
        env = {**base, "NUMBA_CACHE_DIR": cache}
        _, warmup = cli_json(["warmup"], env)
        _, after = cli_json(args, env)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "twistkit", "--help"], capture_output=True,
                   check=True)
    helps = time.perf_counter() - t0
    return {"cold": cold, "background": background, "warm": warm,
            "cold_compile": cold_compile, "warmup": warmup, "after": after,
            "help": helps}, "cold_start" in first
