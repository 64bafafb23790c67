"""Item (i) of the benchmark: the ring rhs at the largest ``n`` against its traffic floor.

:func:`bench_rhs_floor` takes, in each of ``rounds`` rounds and in turn, on one core and then
on numba's threads: the memory bandwidth (:func:`twistkit.bench.bandwidth.bandwidth`, whence
the floor of each design's traffic, :func:`~twistkit.bench.bandwidth.ring_floor_ns`), the
ring rhs as the integrators run it (``cos``/``sin`` stored in two rows,
:data:`~twistkit.bench.bandwidth.RING_TRAFFIC`) and the design that recomputes them at the
window's edges (:mod:`twistkit.solve.kernels.ring_recompute`, its traffic
``RECOMPUTE_TRAFFIC``).  Each figure is the median of its rounds, each ratio the median of the
rounds' ratios (the rhs and its floor measured within a minute of each other), and
``faster`` names the design with the smaller median time.
"""

from __future__ import annotations

from functools import partial
from typing import Any

import numpy as np

from twistkit.bench.timing import ROUNDS, best_time, load_line, median
from twistkit.params import Params

__all__ = ["bench_rhs_floor", "DESIGNS"]

#: The designs compared: name -> what it stores.
DESIGNS = {"stored": "cos/sin of every node in two rows (the integrators' kernel)",
           "recompute": "nothing of size n but the output; cos/sin recomputed at the "
                        "window's edges"}


def bench_rhs_floor(n: int = 10_000_000, rounds: int = ROUNDS, repeats: int = 2,
                    min_time: float = 0.3) -> dict[str, Any]:
    """Both designs of the ring rhs at ``n`` against their floors, one core and threads.

    ``repeats``: timed passes of each bandwidth kernel per round (best kept); ``min_time``:
    each rhs timing is the best of calls lasting that long.  Returns ``{"n", "rounds",
    "one_core": {...}, "threads": {...}, "bandwidth": {...}, "floor_ns_per_osc": {...}}``,
    each part with the medians, the runs and the ratios to the floor.
    """
    import numba

    from twistkit.bench.bandwidth import RING_TRAFFIC, bandwidth, ring_floor_ns
    from twistkit.models.network import KuramotoProblem
    from twistkit.solve.kernels.numba_backend import NumbaRHS
    from twistkit.solve.kernels.ring_recompute import (
        RECOMPUTE_TRAFFIC,
        ring_rhs_recompute,
        ring_rhs_recompute_par,
    )

    prob = KuramotoProblem(Params(n=n, q=2, kappa=0.4, b1=0.55, b3=0.5), backend="numpy")
    spec = prob.kernel_spec()
    assert spec is not None  # the ring has a kernel
    ipar, fpar, theta, _ = spec.args()
    v = prob.initial_deviation(0)
    out = np.empty(n)
    bc, bs = np.empty(n // 256 + 2), np.empty(n // 256 + 2)
    threads = numba.get_num_threads()
    modes = {"one_core": (1, NumbaRHS(spec, parallel=False), ring_rhs_recompute),
             "threads": (threads, NumbaRHS(spec, parallel=True), ring_rhs_recompute_par)}
    runs: dict[str, dict[str, list[Any]]] = {
        m: {"floor": [], "recompute_floor": [], "stored": [], "recompute": [], "bw": []}
        for m in modes}
    saved = threads
    try:
        for _ in range(max(1, rounds)):
            for mode, (k, stored, recompute) in modes.items():
                numba.set_num_threads(k)
                bw = bandwidth(n, threads=k, repeats=repeats)
                got = runs[mode]
                got["bw"].append(bw)
                got["floor"].append(ring_floor_ns(bw, RING_TRAFFIC))
                got["recompute_floor"].append(ring_floor_ns(bw, RECOMPUTE_TRAFFIC))
                calls = {"stored": partial(stored.into, v, out),
                         "recompute": partial(recompute, ipar, fpar, theta, v, out, bc, bs)}
                for name, call in calls.items():
                    dt = best_time(call, min_time=min_time, min_reps=2)
                    got[name].append(round(dt / n * 1e9, 3))
    finally:
        numba.set_num_threads(saved)
    res: dict[str, Any] = {"n": n, "rounds": max(1, rounds), "designs": DESIGNS,
                           "traffic_bytes_per_node": {"stored": RING_TRAFFIC,
                                                      "recompute": RECOMPUTE_TRAFFIC}}
    for mode, got in runs.items():
        part: dict[str, Any] = {"threads": modes[mode][0]}
        for key in ("floor", "recompute_floor", "stored", "recompute"):
            part[f"{key}_ns"] = median(got[key], 6)
            part[f"{key}_runs"] = got[key]
        part["ratio_stored"] = median([a / b for a, b in zip(got["stored"], got["floor"],
                                                              strict=True)], 3)
        part["ratio_recompute"] = median(
            [a / b for a, b in zip(got["recompute"], got["recompute_floor"], strict=True)], 3)
        part["faster"] = ("stored" if part["stored_ns"] <= part["recompute_ns"]
                          else "recompute")
        bws = got["bw"]
        part["bandwidth"] = {"n": n, "threads": bws[0]["threads"],
                             **{k: median([b[k] for b in bws]) for k in ("read", "write",
                                                                          "update")}}
        res[mode] = part
    res["bandwidth"] = {"n": n, "one_core": res["one_core"]["bandwidth"],
                        "threads": res["threads"]["bandwidth"],
                        "traffic_bytes_per_node": RING_TRAFFIC}
    res["floor_ns_per_osc"] = {"n": n, "one_core": res["one_core"]["floor_ns"],
                               "threads": res["threads"]["floor_ns"], "thread_count": threads}
    res["bandwidth"]["floor_ns_per_osc"] = res["floor_ns_per_osc"]
    res["load"] = load_line()
    return res
