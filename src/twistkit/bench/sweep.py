"""Sweep throughput with 2 workers against 1 (the ratio is measured in one run).

The same sweep (a ``b1`` axis of the KM, each point run to its steady state) is run on an
embedded LocalCluster with 1 and with 2 single-threaded worker processes, each in a fresh
store; the wall time includes starting the cluster.  The ideal ratio on a machine with two
free cores is 2.  Besides the configurable sweep, two fixed cases show both ends:

* ``long``: points of more than a second (``sigma = 1``, ``n = 2000``, ``t_end = 6000``; oscillating
  states), where two workers should approach twice the throughput of one;
* ``short``: points of 0.05 s or less (``n = 200``, ``t_end = 100``), where the default
  ``batch="auto"`` batches the points, or runs them all in this process when the workers
  would cost more to start than they save, on as many threads as there would have been
  workers (:func:`twistkit.experiments.sweep.run.in_process_threads`).
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

__all__ = ["bench_sweep", "sweep_case", "CASES"]

#: The fixed cases: sweep parameters and the number of points (normal, quick).
CASES: dict[str, dict[str, Any]] = {
    "long": {"n": 2000, "t_end": 6000.0, "sigma": 1.0, "b1": (0.01, 0.05),
             "points": (16, 4), "repeats": 3},
    "short": {"n": 200, "t_end": 100.0, "sigma": 0.0, "b1": (0.02, 0.3),
              "points": (600, 150), "repeats": 5},
}
#: ``repeats``: timed runs per worker count, alternating, the order reversed every other
#: round (1, 2, 2, 1, 1, ...), the median of each kept.  The short case takes a
#: few seconds, and both worker counts may run the same code (all points in this process),
#: so one timing each would compare noise.


def _warm_up() -> None:
    """A tiny sweep in this process before anything is timed: the first sweep of a process
    loads the compiled kernels and imports the store's libraries (about 1 s), which the
    1-worker run, timed first, would otherwise pay alone."""
    from twistkit.experiments.cluster import Execution
    from twistkit.experiments.sweep import run_sweep
    from twistkit.params import Params, RunSettings

    with tempfile.TemporaryDirectory(prefix="twistkit-bench-warm-") as tmp:
        run_sweep(Params(n=50, q=1, kappa=0.4, b3=1.0), RunSettings(t_end=10),
                  {"b1": [0.2, 0.3]}, Path(tmp) / "warm",
                  execution=Execution(workers=1, progress=False))


def _time_sweep(base, settings, grid, out: Path, workers: int):
    from twistkit.experiments.cluster import Execution
    from twistkit.experiments.sweep import run_sweep

    t0 = time.perf_counter()
    res = run_sweep(base, settings, grid, out, execution=Execution(workers=workers,
                                                                   progress=False))
    return time.perf_counter() - t0, res


def sweep_case(name: str, quick: bool = False, workers: tuple[int, int] = (1, 2)) -> dict:
    """Time the fixed case ``name`` (:data:`CASES`) with ``workers[0]`` and ``workers[1]``.

    Returns
    -------
    dict
        ``{"points", "point_s", "t1_s", "t2_s", "ratio", "identical", "batch",
        "in_process"}``: ``point_s`` the mean seconds of one point (the points' own
        ``wall_s``, from the 1-worker run), ``t1_s`` / ``t2_s`` the wall times of the whole
        sweep (cluster start included; the median of the case's ``repeats``, alternating),
        ``ratio = t1_s / t2_s`` (the throughput of
        ``workers[1]`` over that of ``workers[0]``), ``identical`` whether the results
        (every array but ``wall_s``) agree, ``batch`` / ``in_process`` what
        ``batch="auto"`` chose in each run (:func:`twistkit.experiments.sweep.run_sweep`).
    """
    import numpy as np

    from twistkit.params import Params, RunSettings

    case = CASES[name]
    points = case["points"][1 if quick else 0]
    base = Params(n=case["n"], q=1, kappa=0.4, sigma=case["sigma"], b3=1.0)
    settings = RunSettings(t_end=case["t_end"])
    lo_b1, hi_b1 = case["b1"]
    grid = {"b1": np.linspace(lo_b1, hi_b1, points)}
    repeats = max(1, int(case.get("repeats", 3)))
    walls_by: dict[int, list[float]] = {w: [] for w in workers}
    first: dict[int, Any] = {}
    _warm_up()
    with tempfile.TemporaryDirectory(prefix=f"twistkit-bench-{name}-") as tmp:
        for rep in range(repeats):
            for w in (workers if rep % 2 == 0 else workers[::-1]):
                wall, res = _time_sweep(base, settings, grid, Path(tmp) / f"w{w}-{rep}", w)
                walls_by[w].append(round(wall, 3))
                first.setdefault(w, res)
    walls = [statistics.median(walls_by[w]) for w in workers]
    results = [first[w] for w in workers]
    ds = [r.dataset.drop_vars("wall_s") for r in results]
    return {
        "points": points,
        "point_s": round(float(results[0].dataset["wall_s"].mean()), 4),
        "t1_s": round(walls[0], 3),
        "t2_s": round(walls[1], 3),
        "ratio": round(walls[0] / walls[1], 3),
        "repeats": repeats, "statistic": "median",
        "runs_s": {str(w): walls_by[w] for w in workers},
        "identical": bool(ds[0].equals(ds[1])),
        "batch": [r.stats["batch"] for r in results],
        "in_process": [r.stats["in_process"] for r in results],
    }


def bench_sweep(
    points: int = 8,
    n: int = 400,
    t_end: float = 200.0,
    workers: tuple[int, ...] = (1, 2),
    repeats: int = 1,
    quick: bool = False,
    cases: tuple[str, ...] = ("long", "short"),
) -> dict:
    """Time one sweep per worker count; return the throughputs and their ratio.

    ``quick`` uses fewer points everywhere (about 30 s in all on two cores) and, unless
    ``points`` / ``n`` / ``t_end`` are given otherwise, the configurable sweep of
    ``(4, 200, 100)``.  ``cases`` are the fixed cases to add (:func:`sweep_case`).

    Returns
    -------
    dict
        ``{"points", "n", "t_end", "runs": [{"workers", "wall_s", "points_per_s"}],
        "ratio": throughput(max workers) / throughput(min workers), "identical": bool}``
        (``identical``: every result array but ``wall_s`` agrees between the runs), plus,
        for each of ``cases``, ``{name: sweep_case(name, quick)}`` (``long``, ``short``).

    Examples
    --------
    >>> out = bench_sweep(points=2, n=50, t_end=10.0, cases=())  # doctest: +SKIP
    >>> sorted(out)  # doctest: +SKIP
    ['identical', 'n', 'points', 'ratio', 'runs', 't_end']
    """
    import numpy as np

    from twistkit.params import Params, RunSettings

    if quick and (points, n, t_end) == (8, 400, 200.0):
        points, n, t_end = 4, 200, 100.0
    base = Params(n=n, q=1, kappa=0.4, b3=1.0)
    settings = RunSettings(t_end=t_end)
    grid = {"b1": np.linspace(0.02, 0.3, points)}
    runs = []
    results = []
    _warm_up()
    with tempfile.TemporaryDirectory(prefix="twistkit-bench-") as tmp:
        for rep in range(repeats):
            for w in workers:
                wall, res = _time_sweep(base, settings, grid, Path(tmp) / f"w{w}-r{rep}", w)
                runs.append({"workers": w, "wall_s": round(wall, 3),
                             "points_per_s": round(points / wall, 4)})
                results.append(res.dataset.drop_vars("wall_s"))
    best = {w: min(r["wall_s"] for r in runs if r["workers"] == w) for w in workers}
    lo, hi = min(workers), max(workers)
    identical = all(results[0].equals(r) for r in results[1:])
    out: dict[str, Any] = {
        "points": points,
        "n": n,
        "t_end": t_end,
        "runs": runs,
        "ratio": round(best[lo] / best[hi], 3),
        "identical": bool(identical),
    }
    for name in cases:
        out[name] = sweep_case(name, quick=quick, workers=(lo, hi))
    return out
