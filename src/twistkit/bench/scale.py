"""Item (f) of the benchmark: memory and wall time of a large ring run, in a fresh
interpreter so that the peak RSS is that run's alone, refused beforehand if it cannot fit or
finish (:func:`check_scale_run`)."""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from twistkit.guards import MIN_S_PER_OSC_EVAL
from twistkit.params import Params

__all__ = [
    "SCALE_TIMEOUT_S",
    "SCALE_BYTES_PER_OSC",
    "SCALE_BASE_BYTES",
    "scale_run",
    "best_scale_run",
    "check_scale_run",
    "bench_memory",
    "peak_rss_kb",
]


def peak_rss_kb() -> int:
    """Peak RSS of this process image: ``VmHWM`` (reset by ``exec``), else ``getrusage``.

    ``ru_maxrss`` survives ``fork + exec`` on Linux, so a child of a large process would
    report its parent's peak; ``VmHWM`` belongs to the child's own address space.

    Examples
    --------
    >>> peak_rss_kb() > 0
    True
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
    (:func:`peak_rss_kb`) above the RSS before the run, per oscillator.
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
    peak = peak_rss_kb()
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
    """The median run of repeated :func:`bench_memory` runs (by wall time; of an even
    number the faster of the middle two), with every run's wall time (``wall_all``) and peak
    memory per oscillator (``bytes_per_osc_all``); a failed run is reported only if every
    run failed.

    Examples
    --------
    >>> best_scale_run([{"wall_s": 2.0, "bytes_per_osc": 9.0}, {"wall_s": 1.0,
    ...                 "bytes_per_osc": 9.5}, {"wall_s": 3.0, "bytes_per_osc": 9.1}])["wall_s"]
    2.0
    >>> best_scale_run([{"error": ["x"]}])
    {'error': ['x']}
    """
    good = [r for r in runs if "error" not in r and "wall_s" in r]
    if not good:
        return runs[-1]
    ranked = sorted(good, key=lambda r: r["wall_s"])
    best = dict(ranked[(len(ranked) - 1) // 2])
    best["wall_all"] = [r["wall_s"] for r in good]
    best["bytes_per_osc_all"] = [r.get("bytes_per_osc") for r in good]
    return best


#: Seconds the scale run's interpreter may take (:func:`bench_memory`).
SCALE_TIMEOUT_S = 900.0
#: Peak bytes per oscillator of the scale run (96 B, with a margin) and of its interpreter
#: (numba, NumPy, SciPy loaded: about 150 MB).
SCALE_BYTES_PER_OSC = 120.0
SCALE_BASE_BYTES = 3e8


def check_scale_run(n: int, t_end: float, timeout: float = SCALE_TIMEOUT_S) -> None:
    """Refuse a scale run (item (f)) that cannot fit in memory or finish in ``timeout``.

    Raises :class:`~twistkit.errors.ParameterError` (one line: the parameter, its range and
    why) before anything runs: the memory from :data:`SCALE_BYTES_PER_OSC`, the time from
    one evaluation per unit time at :data:`~twistkit.guards.MIN_S_PER_OSC_EVAL` (the scale
    run takes 8.5 evaluations per unit time), so only runs that would certainly be killed
    are refused.

    Examples
    --------
    >>> check_scale_run(10_000_000, 100.0)  # the benchmark's own: fits, about a minute
    >>> check_scale_run(10_000_000, 1e5)  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: scale_t = 100000.0 is too large: ...
    """
    from twistkit.errors import ParameterError
    from twistkit.guards import require_memory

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
    code = ("import json,sys; from twistkit.bench.scale import scale_run; "
            f"print(json.dumps(scale_run({int(n)}, {float(t_end)!r})))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=timeout)
    if proc.returncode != 0:
        return {"n": n, "t_end": t_end, "error": proc.stderr.strip().splitlines()[-1:]}
    return json.loads(proc.stdout.strip().splitlines()[-1])
