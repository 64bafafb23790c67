"""Running a sweep on Dask: tasks of points, durable as they finish, resumable.

Points are Dask tasks (``Execution.batch`` points each; ``"auto"``, the default, sizes the
batches from the timed first point and runs a sweep shorter than a cluster's start-up in
this process, :func:`auto_execution`).  By default an embedded
``LocalCluster`` (one single-threaded worker process per core, bound to 127.0.0.1) is
started and closed; ``Execution(scheduler=...)`` uses an existing cluster instead.  Tasks
are submitted with ``retries``; a worker that dies mid-task has its tasks rescheduled on
the others by the scheduler.  Every finished point is written to the store by the client
as soon as its result arrives, so a rerun of the same sweep computes only the missing
points.

Every array of the final dataset is a deterministic function of the configuration (the
point records hold exact float values) except ``wall_s``.
"""

from __future__ import annotations

import math
import os
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from twistkit.experiments.cluster import (
    ClusterError,
    Execution,
    cancelled_on_exit,
    dask_client,
    default_workers,
    limit_threads,
)
from twistkit.experiments.ensemble import steady_ensemble
from twistkit.experiments.steady import SteadyOptions
from twistkit.experiments.sweep.grid import normalise_grid
from twistkit.experiments.sweep.plan import plan_sweep
from twistkit.experiments.sweep.store import (
    assemble,
    discard_unused_store,
    empty_record,
    open_store,
    point_json,
    read_final,
    read_point,
    validate_sweep_record,
    write_dataset,
    write_point,
)
from twistkit.guards import MIN_S_PER_OSC_EVAL, RUNAWAY_S, require_time
from twistkit.models.spec import ModelSpec
from twistkit.params import Params, RunSettings
from twistkit.progress import report
from twistkit.solve.solution import Status

__all__ = ["SweepResult", "run_sweep", "run_batch", "auto_execution", "point_cost",
           "check_sweep_time", "in_process_threads", "AutoChoice", "AUTO_TASK_S", "STARTUP_S"]

#: Work per task of an automatic batch (seconds): enough to make the per-task costs of
#: Dask and of the client's writes small, little enough to keep the workers balanced.
AUTO_TASK_S = 0.25
#: Cost of starting, warming and closing the embedded cluster's worker processes (seconds):
#: spawning them, importing twistkit and numba, loading the compiled kernels (about a second
#: each).  With ``batch="auto"`` a sweep whose remaining work
#: is less than twice this runs in this process (two workers would not win it back).
STARTUP_S = 3.0
#: Points estimated (:func:`point_cost`) above this many seconds are not timed in this
#: process first: they go to the workers one per task.
PROBE_MAX_S = 1.0


@dataclass
class SweepResult:
    """A finished sweep: its dataset and what the run did.

    Attributes
    ----------
    dataset : xarray.Dataset
        The assembled dataset (dimensions: the swept names).
    stats : dict
        ``points, computed, batch, in_process, in_process_threads, point_s, reused, rejected,
        failed, failed_now, converged, path, dataset, config_hash, wall_s`` (``rejected``:
        stored records that failed their checks, :func:`_reusable_records`, and were
        recomputed; ``batch``: points per
        task; ``in_process``: points computed in this process, see :func:`auto_execution`;
        ``in_process_threads``: the threads that ran the points after the timed ones there
        (:func:`in_process_threads`; 0 if none did); ``point_s``: its timing of a point,
        ``None`` for an integer batch).

    Examples
    --------
    >>> import tempfile, pathlib, twistkit as tk
    >>> ex = tk.Execution(processes=False, workers=1, progress=False)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     res = tk.run_sweep(tk.Params(n=50, q=1, kappa=0.3, b3=0.5),
    ...                        tk.RunSettings(t_end=20), {"b1": [0.3, 0.6]},
    ...                        pathlib.Path(tmp) / "s.sweep", execution=ex)
    >>> res.stats["points"], res.stats["computed"], res.dataset.sizes["b1"]
    (2, 2, 2)
    """

    dataset: Any
    stats: dict[str, Any] = field(default_factory=dict)


def run_batch(
    indices: Sequence[int],
    params: Sequence[Params],
    settings: Sequence[RunSettings],
    options: Sequence[SteadyOptions],
    models: Sequence[ModelSpec],
    save_final: bool,
    threads: int = 1,
) -> list[tuple[dict[str, Any], np.ndarray | None]]:
    """Sweep points of one Dask task, through
    :func:`twistkit.experiments.ensemble.steady_ensemble`.

    Never raises for a failed run: each point gets a record with its status and message.
    The numba and BLAS thread pools are limited to ``threads`` while the points run
    (:func:`~twistkit.experiments.cluster.limit_threads`), wherever the task runs.
    """
    t0 = time.perf_counter()
    members = list(zip(params, settings, options, models, strict=True))
    with limit_threads(threads):
        results = steady_ensemble(members, workers=threads)
    out: list[tuple[dict[str, Any], np.ndarray | None]] = []
    for index, ss in zip(indices, results, strict=True):
        if isinstance(ss, Exception):
            rec = empty_record(Status.ERROR, f"{type(ss).__name__}: {ss}")
            rec["wall_s"] = time.perf_counter() - t0
            rec["index"] = index
            out.append((rec, None))
            continue
        rec = ss.summary()
        rec["index"] = index
        out.append((rec, ss.v if save_final else None))
    return out


def check_sweep_time(base_params: Params, settings: RunSettings | None, grid,
                     model: ModelSpec | None, execution: Execution) -> None:
    """Refuse a new sweep whose points would take more than
    :data:`~twistkit.guards.RUNAWAY_S` even at one evaluation per unit time and
    :data:`~twistkit.guards.MIN_S_PER_OSC_EVAL`: one :class:`~twistkit.errors.ParameterError`
    line naming ``grid``, before the points are planned (planning a million points takes
    minutes itself).

    The work is the sum of ``n * t_end`` over the product grid, from the grid's axes alone.
    The workers are ``execution.workers`` or, for the embedded cluster, the cores; with an
    external scheduler and no worker count the capacity is unknown and nothing is refused.

    Examples
    --------
    >>> import twistkit as tk
    >>> check_sweep_time(tk.Params(n=50), tk.RunSettings(t_end=20), {"b1": [0.1, 0.2]},
    ...                  None, Execution(workers=1))
    """
    if execution.scheduler is not None and not execution.workers:
        return
    settings = settings or RunSettings()
    model = model or ModelSpec()
    values = normalise_grid(grid)
    n_axis, t_axis = values.get("n"), values.get("t_end")
    if n_axis is not None and model.is_network:
        sum_n = float(np.sum(np.asarray(n_axis, dtype=float)))
    else:  # the CL's size is its modes, whatever n is
        sum_n = float(model.size(base_params)) * (1 if n_axis is None else len(n_axis))
    sum_t = float(settings.t_end) if t_axis is None else float(np.sum(np.asarray(t_axis, float)))
    points = math.prod(len(v) for v in values.values())
    work = sum_n * sum_t * math.prod(len(v) for k, v in values.items() if k not in ("n", "t_end"))
    workers = max(1, int(execution.workers or default_workers()))
    require_time("grid", f"{points} points", work * MIN_S_PER_OSC_EVAL / workers,
                 f"{points} points (sum of n * t_end = {work:.3g}) on {workers} worker(s)",
                 f"a grid with sum of n * t_end <= {RUNAWAY_S / MIN_S_PER_OSC_EVAL:.3g} per "
                 "worker")


def point_cost(params: Params, settings: RunSettings, model: ModelSpec) -> float:
    """A priori seconds of one sweep point: 5 ms plus 1 us per unknown and unit of time.

    The compiled DOP853 on the ring costs 0.06 to 0.9 us per unknown and unit of time (from
    converging to oscillating states), so this is the upper end; :func:`auto_execution`
    uses it only to skip timing points that are long anyway.
    """
    return 5e-3 + 1e-6 * model.size(params) * float(settings.t_end)


@dataclass(frozen=True)
class AutoChoice:
    """What :func:`auto_execution` chose.

    Attributes
    ----------
    batch : int
        Points per Dask task for the points left.
    point_s : float
        Seconds per point: timed in this process (``timed > 0``) or :func:`point_cost`.
    timed : int
        Points computed in this process to time them.
    in_process : bool
        The remaining points run in this process too (no cluster is started), on
        :func:`in_process_threads` threads.
    """

    batch: int
    point_s: float
    timed: int
    in_process: bool


def auto_execution(
    todo: Sequence[int],
    run_here: Callable[[int], None],
    cost: Callable[[int], float],
    execution: Execution,
) -> tuple[AutoChoice, list[int]]:
    """Choose, for ``batch="auto"``, where the points ``todo`` run and how many per task.

    For an embedded cluster, the first point is computed here (``run_here(index)``, which
    records it) and timed, and a second one if the first took three times its estimate
    (``cost(index)``: the first call of a process loads the compiled kernels).  If the
    remaining work ``point_s * len(rest)`` is below ``2 * STARTUP_S`` -- what the worker
    processes would cost to start -- the rest also runs here (``in_process``; the caller
    runs it, :func:`run_sweep` on :func:`in_process_threads` threads).  Otherwise the batch is
    ``AUTO_TASK_S / point_s`` points (at least 1), at most a quarter of each worker's share
    (so the workers stay balanced).  Points estimated above ``PROBE_MAX_S`` and sweeps on an
    existing cluster (``execution.scheduler``) are not timed here.

    Returns the choice and the points left (for the cluster, or for this process).

    Examples
    --------
    >>> done = []
    >>> choice, rest = auto_execution(range(10), done.append, lambda i: 0.01,
    ...                               Execution(workers=2))
    >>> choice.in_process, len(done), len(rest)
    (True, 1, 9)
    >>> choice, rest = auto_execution(range(40), done.append, lambda i: 5.0, Execution())
    >>> choice.batch, choice.timed, len(rest)
    (1, 0, 40)
    """
    rest = list(todo)
    if not rest:
        return AutoChoice(1, 0.0, 0, True), rest
    estimate = cost(rest[0])
    point_s, timed = estimate, 0
    if execution.scheduler is None and estimate <= PROBE_MAX_S:
        t0 = time.perf_counter()
        run_here(rest.pop(0))
        point_s, timed = time.perf_counter() - t0, 1
        if rest and 3 * estimate < point_s < PROBE_MAX_S:
            t0 = time.perf_counter()
            run_here(rest.pop(0))
            point_s, timed = min(point_s, time.perf_counter() - t0), 2
        if point_s * len(rest) < 2 * STARTUP_S:
            return AutoChoice(1, point_s, timed, True), rest
    workers = execution.workers or default_workers()
    share = math.ceil(len(rest) / (4 * workers))
    batch = max(1, min(int(AUTO_TASK_S / max(point_s, 1e-6)), share))
    return AutoChoice(batch, point_s, timed, False), rest


def in_process_threads(execution: Execution, sizes: Sequence[int]) -> int:
    """Threads for the points that a sweep runs in this process (``batch="auto"``).

    The embedded cluster would have had ``execution.workers`` single-threaded workers
    (default: one per core); the points share as many threads here, as the members of
    :func:`~twistkit.experiments.ensemble.steady_ensemble` (the compiled integrator releases
    the GIL).  Points large enough for the threaded kernels
    (:func:`twistkit.solve.kernels.use_parallel`, ``sizes`` their numbers of unknowns) keep
    one thread: their kernels already use the cores.

    Examples
    --------
    >>> in_process_threads(Execution(workers=2), [200, 200])
    2
    """
    from twistkit.solve.kernels import use_parallel

    if any(use_parallel(int(n)) for n in sizes):
        return 1
    return max(1, int(execution.workers or default_workers()))


def run_sweep(
    base_params: Params,
    settings: RunSettings | None,
    grid: Mapping[str, Any] | Sequence[str],
    out: str | os.PathLike,
    *,
    model: ModelSpec | None = None,
    steady: SteadyOptions | None = None,
    execution: Execution | None = None,
    save_final: bool = False,
) -> SweepResult:
    """Run (or resume) a sweep of steady states.

    Parameters
    ----------
    base_params, settings
        The point the grid varies (``settings.t_end`` is the minimum run length of
        :func:`~twistkit.experiments.steady.run_to_steady_state`).
    grid : mapping or list of str
        ``{name: values}`` (values a sequence or a ``"START:STOP:COUNT"`` / ``"V1,V2"``
        string) or ``["NAME=...", ...]``; the dataset's dimensions, in this order.
    out : path
        The sweep store (a directory, see :mod:`twistkit.experiments.sweep.store`).
    model : ModelSpec, optional
        The model (default: the KM on the ring); its graph must be rebuildable (a kind or a
        :class:`~twistkit.graphs.GraphSpec`).
    steady : SteadyOptions, optional
        Stationarity options of every point.
    execution : Execution, optional
        Cluster, workers, batching, retries, and ``progress``: the points computed now,
        reported as ``(done, total)`` as they finish (Dask tasks counted as they
        complete; :func:`twistkit.progress.report`).
    save_final : bool
        Also store each point's final state (``v_final``).

    Returns
    -------
    SweepResult

    Examples
    --------
    >>> import tempfile, twistkit as tk
    >>> from twistkit.experiments.cluster import Execution
    >>> res = tk.run_sweep(tk.Params(n=50, q=1, kappa=0.3, b3=0.5), tk.RunSettings(t_end=20),
    ...                    {"b1": [0.3, 0.6]}, tempfile.mkdtemp() + "/s",
    ...                    execution=Execution(processes=False, workers=1, progress=False))
    >>> res.stats["computed"], [bool(c) for c in res.dataset["converged"].values]
    (2, [True, True])
    """
    execution = execution or Execution()
    t_start = time.perf_counter()
    store = Path(out)
    if not (store / "sweep.json").exists():  # a new sweep (a resumed one was accepted)
        check_sweep_time(base_params, settings, grid, model, execution)
    plan = plan_sweep(base_params, settings, grid, model, steady, save_final)
    created = not store.exists()
    open_store(store, plan)
    records, rejected = _reusable_records(store, plan, save_final, execution.retry_failed)
    if rejected:
        warnings.warn(f"{rejected} stored point record(s) of {store} failed their checks "
                      "and are recomputed", stacklevel=2)
    reused = len(records)
    todo = [i for i in range(plan.size) if i not in records]
    failed = 0
    done = 0
    choice = None
    threads_here = 0
    if todo:
        progress = execution.progress
        report(progress, 0, len(todo))

        def record(results) -> None:
            nonlocal done, failed
            for rec, v in results:
                i = int(rec["index"])
                rec = write_point(store, {**rec, **plan.identity(i)}, v)
                records[i] = rec
                done += 1
                failed += rec["status"] != Status.SUCCESS
                report(progress, done, len(todo), f"{failed} failed" if failed else "")

        def run_here(i: int) -> None:
            record(run_batch([i], [plan.params[i]], [plan.settings[i]], [plan.options[i]],
                             [plan.models[i]], save_final, execution.threads))

        try:
            if execution.batch == "auto":
                choice, rest = auto_execution(
                    todo, run_here,
                    lambda i: point_cost(plan.params[i], plan.settings[i], plan.models[i]),
                    execution)
                batch = choice.batch
            else:
                rest, batch = list(todo), int(execution.batch)
            if rest and choice is not None and choice.in_process:
                threads_here = in_process_threads(
                    execution, [plan.models[i].size(plan.params[i]) for i in rest])
                step = 8 * threads_here  # records (and the progress bar) every few points
                for j in range(0, len(rest), step):
                    b = rest[j:j + step]
                    record(run_batch(b, [plan.params[i] for i in b],
                                     [plan.settings[i] for i in b],
                                     [plan.options[i] for i in b],
                                     [plan.models[i] for i in b], save_final, threads_here))
            elif rest:
                _run_on_dask(plan, rest, batch, execution, save_final, record)
        except ClusterError:
            discard_unused_store(store, created, done)
            raise
    ds = assemble(store, plan, records)
    write_dataset(ds, store)
    stats = dict(
        points=plan.size,
        computed=len(todo),
        batch=(choice.batch if choice is not None else execution.batch) if todo else None,
        in_process=(0 if choice is None else
                    len(todo) if choice.in_process else choice.timed),
        in_process_threads=threads_here,
        point_s=None if choice is None else round(choice.point_s, 4),
        reused=reused,
        rejected=rejected,
        failed=sum(1 for r in records.values() if r["status"] != Status.SUCCESS),
        failed_now=failed,
        converged=int(ds["converged"].sum()),
        path=str(store),
        dataset=str(store / "dataset.zarr"),
        config_hash=plan.config_hash,
        wall_s=round(time.perf_counter() - t_start, 3),
    )
    return SweepResult(ds, stats)


def _reusable_records(store: Path, plan, save_final: bool,
                      retry_failed: bool) -> tuple[dict[int, dict[str, Any]], int]:
    """The stored records a run reuses, and how many stored records were rejected.

    A record is reused only if it proves itself (:func:`~twistkit.experiments.sweep.store.
    read_point`): its checksum, its identity (index, the point's grid values, the
    configuration hash), its schema and values (:func:`~twistkit.experiments.sweep.store.
    validate_sweep_record`) and, with ``save_final``, its final state's checksum and shape.
    Every rejected record was reported by a warning naming its file and fault; records of
    failed points are left out (not counted) with ``retry_failed``.
    """
    records: dict[int, dict[str, Any]] = {}
    rejected = 0
    npts = plan.model.size(plan.params[0]) if save_final else 0
    for i in range(plan.size):
        rec = read_point(store, i, validate_sweep_record, expect=plan.identity(i))
        if rec is None:
            rejected += os.path.lexists(point_json(store, i))
            continue
        if retry_failed and rec.get("status") != Status.SUCCESS:
            continue
        if (save_final and rec.get("status") == Status.SUCCESS
                and read_final(store, i, npts, rec.get("final_sha256")) is None):
            rejected += 1
            continue
        records[i] = rec
    return records, int(rejected)


def _run_on_dask(plan, todo: list[int], batch: int, execution: Execution, save_final: bool,
                 record: Callable[[list], None]) -> None:
    """Run the points ``todo`` as Dask tasks of ``batch`` points; ``record`` each task's
    results as they arrive (a failed task gives error records for its points)."""
    from distributed import as_completed

    batches = [todo[j:j + batch] for j in range(0, len(todo), batch)]
    with dask_client(execution, len(batches)) as client:
        futures = [
            client.submit(
                run_batch, b, [plan.params[i] for i in b], [plan.settings[i] for i in b],
                [plan.options[i] for i in b], [plan.models[i] for i in b], save_final,
                execution.threads,
                key=f"twistkit-sweep-{plan.config_hash[:16]}-{b[0]}-{len(b)}",
                retries=execution.retries, pure=False,
            )
            for b in batches
        ]
        batch_of = {f.key: b for f, b in zip(futures, batches, strict=True)}
        with cancelled_on_exit(futures):
            for fut in as_completed(futures):
                b = batch_of[fut.key]
                try:
                    # result() also waits for a result that was lost with a dead worker
                    # and is being recomputed (the future is then briefly not finished)
                    results = fut.result()
                except Exception as err:  # noqa: BLE001 - recorded, the sweep goes on
                    results = []
                    for i in b:
                        rec = empty_record(Status.ERROR, f"task failed: "
                                           f"{type(err).__name__}: {err}")
                        rec["index"] = i
                        results.append((rec, None))
                record(results)
                fut.release()
