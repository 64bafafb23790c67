"""Shared pieces of the benchmark: timing (best of repeats within one run, medians of runs
taken in turn), the machine and kernel description, the load line each section carries,
and a CLI call in a fresh interpreter."""

from __future__ import annotations

import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

__all__ = ["best_time", "in_turn", "median", "load_line", "machine_info", "kernel_info",
           "cli_json", "ROUNDS"]

#: Runs taken in turn behind every goal's figure (its median).
ROUNDS = 3


def in_turn(fns: dict[str, Callable[[], float]], rounds: int = ROUNDS) -> dict[str, list[float]]:
    """Each of ``fns`` (returning a figure, e.g. seconds) called once per round, in turn, for
    ``rounds`` rounds, the order reversed every other round (so that a change of the
    machine's load falls on all of them): the figures by name.

    Examples
    --------
    >>> calls = []
    >>> out = in_turn({"a": lambda: calls.append("a") or 1.0,
    ...                "b": lambda: calls.append("b") or 2.0}, rounds=3)
    >>> calls, out
    (['a', 'b', 'b', 'a', 'a', 'b'], {'a': [1.0, 1.0, 1.0], 'b': [2.0, 2.0, 2.0]})
    """
    out: dict[str, list[float]] = {k: [] for k in fns}
    names = list(fns)
    for r in range(max(1, int(rounds))):
        for k in (names if r % 2 == 0 else names[::-1]):
            out[k].append(float(fns[k]()))
    return out


def median(xs: list[float], digits: int = 4) -> float:
    """The median of ``xs`` to ``digits`` significant digits.

    Examples
    --------
    >>> median([3.0, 1.0, 2.0]), median([0.123456, 0.2])
    (2.0, 0.1617)
    """
    return float(f"{statistics.median(xs):.{digits}g}")


def load_line() -> list[float]:
    """The load averages now (1, 5, 15 minutes), for a section's machine line."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:  # pragma: no cover
        return []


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


def cli_json(args: list[str], env: dict[str, str] | None = None,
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
