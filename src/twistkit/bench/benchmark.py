"""``twistkit benchmark``: twistkit against its baselines, measured side by side in one run.

Items (each a function returning a JSON-serialisable ``dict``):

(a) :func:`bench_rhs` -- ns per oscillator per right-hand-side evaluation, ring and complete
    graph, NumPy reference and numba backend, ``n = 1e3 .. 1e7``;
(b) :func:`bench_paper_run` -- the paper's run (``n = 1000, t = 1000, q = 2, kappa = 0.4,
    sigma = 0, b1 = 0.55, b3 = 0.5``) against the straightforward NumPy + SciPy code of
    :mod:`twistkit.bench.baselines`;
(c) :func:`bench_kuramoto` -- the uncontrolled problem against the PyPI ``kuramoto`` package;
(d) :func:`bench_reproduce` -- ``twistkit reproduce`` wall times (when available and asked for);
(e) :func:`bench_sweep` -- sweep throughput against workers;
(f) :func:`bench_memory` -- peak memory per oscillator of a large ring run (in a subprocess,
    so the peak RSS is that run's alone);
(g) :func:`bench_hard_case` -- the hard case (sigma = pi/3), warm and as one CLI call;
(h) :func:`bench_cold_start` -- the first ``twistkit simulate`` with an empty numba cache;
(i) :func:`~twistkit.bench.floor.bench_rhs_floor` -- this machine's memory bandwidth, the
    floor it puts under the ring rhs above the caches (:mod:`twistkit.bench.bandwidth`), and
    the rhs against it in both designs (cos/sin stored, or recomputed at the window's edges:
    :mod:`twistkit.solve.kernels.ring_recompute`);
(j) :func:`~twistkit.bench.startup.bench_cli_cost` -- the CLI's per-call cost: a tiny
    ``twistkit simulate`` against ``import numpy, numba``, medians of calls taken in turn;
(k) :func:`~twistkit.bench.peers.bench_peers` (``peers=True``) -- the ODE, delayed and noisy
    cases against JiTCODE, JiTCDDE, JiTCSDE and diffrax (the optional extra ``peers``).

Items (a)-(e) and (g) are in :mod:`twistkit.bench.items`, (i) in :mod:`twistkit.bench.floor`,
(f) in
:mod:`twistkit.bench.scale`, (h) in :mod:`twistkit.bench.coldstart`, (j) in
:mod:`twistkit.bench.startup`, (k) in :mod:`twistkit.bench.peers`; this module runs them
all (:func:`run_benchmarks`) and checks the goals (:data:`GOALS`, :func:`goals`).

Every figure behind a goal is the median of at least :data:`~twistkit.bench.timing.ROUNDS`
runs taken in turn with what it is compared against (the machine may be shared; a single
timing within a run is the best of repeats lasting a fraction of a second), ratios are
measured in the same run, and every section carries the load averages at its end
(``load``) besides the machine line at the start.
:func:`twistkit.bench.report.write_report` writes the Markdown tables and the log-log plot.
"""

from __future__ import annotations

import importlib.util
import os
import time
from typing import Any

from twistkit.bench.coldstart import bench_cold_start
from twistkit.bench.floor import bench_rhs_floor
from twistkit.bench.items import (
    bench_hard_case,
    bench_kuramoto,
    bench_paper_run,
    bench_reproduce,
    bench_rhs,
    bench_sweep,
)
from twistkit.bench.peers import bench_peers
from twistkit.bench.scale import bench_memory, best_scale_run, check_scale_run
from twistkit.bench.startup import bench_cli_cost
from twistkit.bench.timing import ROUNDS, kernel_info, load_line, machine_info
from twistkit.errors import ParameterError
from twistkit.progress import ProgressArg, check_progress, report

__all__ = ["run_benchmarks", "GOALS", "goals", "EXTRA_ITEMS"]

#: The items :func:`run_benchmarks` runs only when asked (its ``extra``).
EXTRA_ITEMS = ("reproduce", "peers")


def run_benchmarks(quick: bool = False, *, rhs_max_n: int | None = None,
                   scale_n: int | None = None, scale_t: float | None = None,
                   extra: tuple[str, ...] = (), kuramoto: bool = True,
                   cold_start: bool = True,
                   progress: ProgressArg = None) -> dict[str, Any]:
    """Run items (a)-(j) and the ``extra`` ones, and summarise the goals (:func:`goals`).

    ``extra``: items not run by default, any of :data:`EXTRA_ITEMS`: ``"reproduce"`` (item
    (d), minutes) and ``"peers"`` (item (k), the optional extra ``peers``).

    ``progress`` receives ``(done, total)`` items finished, and a
    :class:`~twistkit.progress.ProgressLike` object also the item now running
    (:func:`twistkit.progress.report`).

    ``quick`` keeps the whole run to a few minutes (smaller n, fewer repeats, a smaller
    memory run).  The full run measures the scale goal itself (``n = 1e7, t = 100``).
    ``rhs_max_n`` (largest n of item (a)) and ``scale_n`` (n of item (f)) are integers
    ``>= 1000``, ``scale_t`` (t_end of item (f)) is ``> 0``; a bad one, or a scale run that
    cannot fit or finish (:func:`~twistkit.bench.scale.check_scale_run`), raises
    :class:`~twistkit.errors.ParameterError` before anything runs.
    """
    for name, value in (("rhs_max_n", rhs_max_n), ("scale_n", scale_n)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int)
                                  or value < 1000):
            raise ParameterError(name, value, f"an integer {name} >= 1000")
    unknown = [x for x in extra if x not in EXTRA_ITEMS]
    if unknown:
        raise ParameterError("extra", unknown[0], "one of " + ", ".join(EXTRA_ITEMS))
    with_reproduce, peers = "reproduce" in extra, "peers" in extra
    if scale_t is not None and not scale_t > 0:
        raise ParameterError("scale_t", scale_t, "scale_t > 0")
    progress = check_progress(progress)
    items = 8 + int(kuramoto) + int(with_reproduce) + int(cold_start) + int(peers)
    started = 0

    def log(label: str) -> None:  # the item about to run
        nonlocal started
        report(progress, started, items, label)
        started += 1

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
    out["rhs_load"] = load_line()
    out["rhs_ns_per_osc"] = {str(r["n"]): r["ns_per_osc"] for r in rows
                             if r["graph"] == "ring" and r["backend"] == "numba"}
    out["rhs_ns_per_osc_numpy"] = {str(r["n"]): r["ns_per_osc"] for r in rows
                                   if r["graph"] == "ring" and r["backend"] == "numpy"}
    out["rhs_ns_per_osc_complete"] = {str(r["n"]): r["ns_per_osc"] for r in rows
                                      if r["graph"] == "complete" and r["backend"] == "numba"}
    log("(a') rhs cost on one core")
    single = bench_rhs(ns, backends=("numba",), min_time=0.15 if quick else 0.5, threads=1)
    out["rhs_single_core"] = single
    out["rhs_single_core_load"] = load_line()
    out["rhs_ns_per_osc_single_core"] = {str(r["n"]): r["ns_per_osc"] for r in single
                                         if r["graph"] == "ring"}
    out["rhs_ns_per_osc_complete_single_core"] = {
        str(r["n"]): r["ns_per_osc"] for r in single if r["graph"] == "complete"}
    log(f"(i) memory bandwidth at n = {ns[-1]:.0e}, and the ring rhs against its floor")
    out["rhs_floor"] = bench_rhs_floor(ns[-1], rounds=ROUNDS, repeats=2)
    out["bandwidth"] = out["rhs_floor"]["bandwidth"]
    out["rhs_floor_ns_per_osc"] = out["rhs_floor"]["floor_ns_per_osc"]
    log("(b) the paper's run against NumPy + SciPy")
    paper = bench_paper_run(repeats=ROUNDS)
    out["paper_run"] = _loaded(paper)
    for k in ("paper_run_s", "baseline_run_s", "ratio_vs_baseline"):
        out[k] = paper[k]
    log("(g) the hard case (sigma = pi/3) against NumPy + SciPy, warm and one CLI call")
    hard = bench_hard_case(repeats=ROUNDS)
    out["hard_case"] = _loaded(hard)
    for k in ("ratio_warm", "ratio_cli", "ns_per_osc_eval", "first_call_overhead_s"):
        out[f"hard_case_{k}"] = hard[k]
    if kuramoto:
        log("(c) the uncontrolled problem against the kuramoto package")
        out["kuramoto"] = _loaded(bench_kuramoto((1000,) if quick else (1000, 2000),
                                                 t_end=5.0 if quick else 20.0))
    else:
        out["kuramoto"] = {"available": False, "message": "skipped (--no-kuramoto)"}
    if with_reproduce:
        log("(d) twistkit reproduce (warm, then a fresh numba cache)")
        out["reproduce"] = _loaded(bench_reproduce(
            ("default",) if quick else ("default", "full"), repeats=ROUNDS))
    else:
        avail = importlib.util.find_spec("twistkit.reproduce") is not None
        out["reproduce"] = {"available": avail, "message": (
            "not run (pass --with-reproduce; it takes minutes)" if avail
            else "twistkit.reproduce is not available")}
    log("(e) sweep throughput")
    try:
        out["sweep"] = _loaded(bench_sweep(quick=quick))
    except Exception as err:  # the sweep engine is someone else's; report, don't die
        out["sweep"] = {"available": False, "message": f"bench_sweep failed: {err}"}
    if cold_start:
        log("(h) cold start: first twistkit simulate with an empty numba cache")
        out["cold_start"] = _loaded(bench_cold_start(rounds=ROUNDS))
    else:
        out["cold_start"] = {"available": False, "message": "skipped (--no-cold-start)"}
    log("(j) the CLI's per-call cost: a tiny simulate against import numpy, numba")
    out["cli_cost"] = bench_cli_cost(repeats=ROUNDS if quick else 5)
    if peers:
        log("(k) the ODE, delayed and noisy cases against JiTCODE, JiTCDDE, JiTCSDE, diffrax")
        out["peers"] = _loaded(bench_peers(quick=quick, repeats=ROUNDS))
    else:
        out["peers"] = {"available": False, "message": "not run (pass --peers)"}
    log(f"(f) memory and scale: ring n = {sn:.0e}, t = {st:g}")
    out["memory"] = _loaded(best_scale_run([bench_memory(sn, st) for _ in range(ROUNDS)]))
    out["memory_bytes_per_osc"] = out["memory"].get("bytes_per_osc")
    report(progress, items, items, "goals")
    out["goals"] = goals(out)
    try:
        out["machine"]["loadavg_end"] = [round(x, 2) for x in os.getloadavg()]
    except OSError:  # pragma: no cover
        pass
    out["total_s"] = round(time.perf_counter() - t_start, 1)
    return out


def _loaded(section: dict[str, Any]) -> dict[str, Any]:
    """``section`` with the load averages at its end (``load``), unless it has them."""
    section.setdefault("load", load_line())
    return section


#: The goals: (key, description, target, 'min' (figure >= target) or 'max').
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
    ("cli_call", "tiny twistkit simulate minus import numpy, numba (s, median)", 0.2, "max"),
    ("rhs_floor_single", "ring rhs at the largest n over its traffic floor, one core", 1.25,
     "max"),
    ("rhs_floor_threads", "the same with the default threads", 1.25, "max"),
    ("peers_ode", "hard case (n = 1000): best peer's run / twistkit's (medians)", 5.0, "min"),
    ("peers_ode_1e4", "hard case (n = 1e4): best peer's run / twistkit's (medians)", 5.0,
     "min"),
    ("peers_dde", "delayed feedback: best peer's run / twistkit's (medians)", 5.0, "min"),
    ("peers_sde", "noise: best peer's run / twistkit's (medians)", 5.0, "min"),
)


def goals(res: dict[str, Any]) -> list[dict[str, Any]]:
    """Each goal of :data:`GOALS` with the figure this run measured and whether it holds.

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
    figure["cli_call"] = res.get("cli_cost", {}).get("beyond_imports_s")
    rf = res.get("rhs_floor") or {}
    for key, mode in (("rhs_floor_single", "one_core"), ("rhs_floor_threads", "threads")):
        part = rf.get(mode) or {}
        if part.get("faster"):  # the kept design's time over its own traffic's floor
            figure[key] = part["ratio_stored" if part["faster"] == "stored"
                               else "ratio_recompute"]
    for row in (res.get("peers") or {}).get("cases", []):
        figure[f"peers_{row['case']}"] = row.get("ratio_best")
    runs = _goal_runs(res)
    out = []
    for key, text, target, sense in GOALS:
        x = figure.get(key)
        met = None if x is None else (x >= target if sense == "min" else x <= target)
        k = runs.get(key, runs.get(key.split("_")[0]))
        statistic = None if x is None else "median" if k and k >= ROUNDS else "best"
        out.append({"goal": key, "what": text, "target": target,
                    "sense": ">=" if sense == "min" else "<=", "measured": x, "met": met,
                    "runs": k or None if x is not None else None, "statistic": statistic})
    return out


def _goal_runs(res: dict[str, Any]) -> dict[str, int | None]:
    """The number of runs (taken in turn) behind each goal's figure, by goal key (``peers``
    and ``reproduce`` for all of theirs)."""
    def count(xs: Any) -> int | None:
        return len(xs) if isinstance(xs, list) and xs else None

    hard = (res.get("hard_case") or {}).get("runs", {})
    rhs = [len(r.get("runs", [])) for r in res.get("rhs", []) if r.get("backend") == "numba"]
    one = [len(r.get("runs", [])) for r in res.get("rhs_single_core", [])]
    sw = res.get("sweep") or {}
    cold = res.get("cold_start") or {}
    mem = res.get("memory") or {}
    out: dict[str, int | None] = {k: count(hard.get("warm_s")) for k in
                                  ("hard_warm", "hard_cli", "first_call", "hard_ns")}
    out["rhs_threads"] = min(rhs) if rhs else None
    out["rhs_single"] = min(one) if one else None
    for key in ("long", "short"):
        out[f"sweep_{key}"] = (sw.get(key) or {}).get("repeats")
    out["cold"] = out["cold_warmup"] = out["help"] = cold.get("rounds")
    out["reproduce"] = (res.get("reproduce") or {}).get("repeats")
    out["scale_time"] = out["scale_memory"] = count(mem.get("wall_all"))
    out["cli_call"] = (res.get("cli_cost") or {}).get("repeats")
    out["rhs_floor_single"] = out["rhs_floor_threads"] = (res.get("rhs_floor") or {}).get(
        "rounds")
    peers = res.get("peers") or {}
    out["peers"] = peers.get("repeats")
    for row in peers.get("cases", []):  # a case measured again carries its own count
        out[f"peers_{row['case']}"] = row.get("repeats", peers.get("repeats"))
    return out

