"""How work is executed on Dask: :class:`Execution` and the one cluster helper.

Sweeps, bifurcation diagrams and the paper reproduction get their ``distributed.Client``
from :func:`dask_client`: on an existing cluster (``scheduler``) or on an embedded
``LocalCluster`` bound to 127.0.0.1.
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from twistkit.errors import InputError, ParameterError
from twistkit.guards import MAX_WORKERS
from twistkit.progress import ProgressArg, check_progress

__all__ = ["Execution", "ClusterError", "dask_client", "default_workers", "THREAD_ENV",
           "MALLOC_ENV", "thread_env", "limit_threads", "thread_report", "dask_setup",
           "CLUSTER_LOGGERS", "cancelled_on_exit"]

#: Environment variables that size the thread pools of numba, OpenMP and the BLAS
#: libraries; a worker process of the embedded cluster gets each set to ``Execution.threads``
#: (one by default), so that two workers on two cores never run four threads.
THREAD_ENV = ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
              "MKL_NUM_THREADS")

#: glibc's allocator settings for a worker process of the embedded cluster (read when the
#: process starts; other C libraries ignore them), unless this process has them set already.
#: By default glibc returns every freed block above a few MiB to the system and maps it
#: again at the next allocation, so each large run record (a reproduction's arrays of
#: 1001 x 1000 doubles, 8 MB each) pays its page faults again, which can cost more than the
#: run's own computation.  With these, blocks under 32 MiB come from the heap and up to
#: 256 MiB of freed memory is kept for reuse (32 MiB is glibc's largest dynamic threshold).
MALLOC_ENV = {"MALLOC_MMAP_THRESHOLD_": str(32 * 2**20),
              "MALLOC_TRIM_THRESHOLD_": str(256 * 2**20)}

_ADDRESS_SCHEMES = ("tcp://", "tls://", "inproc://", "ws://", "wss://", "ucx://")


class ClusterError(InputError, RuntimeError):
    """The Dask scheduler cannot be reached."""


def default_workers() -> int:
    """Cores available to this process."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _positive_int(name: str, value: Any, minimum: int = 1, maximum: int | None = None) -> int:
    allowed = (f"an integer {name} >= {minimum}" if maximum is None
               else f"an integer {minimum} <= {name} <= {maximum}")
    if (isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum
            or (maximum is not None and value > maximum)):
        raise ParameterError(name, value, allowed)
    return int(value)


@dataclass(frozen=True)
class Execution:
    """Where and how the points of a sweep run.

    Parameters
    ----------
    scheduler : str, optional
        Address (``tcp://HOST:PORT``) or scheduler file of an existing Dask cluster;
        default an embedded ``LocalCluster``.  A scheduler file must exist.
    workers : int, optional
        Workers of the embedded cluster (default: one per core, at most one per task).
    processes : bool
        Embedded workers as processes (default) or as threads of this process.
    batch : int or "auto"
        Points per Dask task.  ``"auto"`` (the default) times the first point and derives the
        batch from it (about 0.25 s of work per task), and runs a sweep that is shorter than
        starting worker processes would cost in this process instead
        (:func:`twistkit.experiments.sweep.run.auto_execution`); an integer is used as given
        (``1``: each point durable on its own).
    threads : int
        Threads running a task's batch (for workers that own several cores); also the size
        of the numba, OpenMP and BLAS thread pools of each embedded worker process
        (:data:`THREAD_ENV`, default one).
    retries : int
        Dask retries of a task that raised (worker deaths are rescheduled regardless).
    retry_failed : bool
        Recompute points a store records as failed instead of reusing them.
    progress : callable or ProgressLike, optional
        ``None`` or ``False``: none; a callable ``progress(done, total)`` or a
        :class:`~twistkit.progress.ProgressLike` object (such as
        :class:`~twistkit.progress.Progress`) after every finished point
        (:func:`twistkit.progress.report`; the object's text counts the failed ones).

    Examples
    --------
    >>> Execution(workers=2, batch=4).batch, Execution().batch
    (4, 'auto')
    >>> Execution(batch=0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    twistkit.errors.ParameterError: batch = 0 is out of range;
    allowed: an integer batch >= 1 ...
    """

    scheduler: str | None = None
    workers: int | None = None
    processes: bool = True
    batch: int | str = "auto"
    threads: int = 1
    retries: int = 2
    retry_failed: bool = False
    progress: ProgressArg = None

    def __post_init__(self) -> None:
        if self.workers is not None:
            object.__setattr__(self, "workers",
                               _positive_int("workers", self.workers, 1, MAX_WORKERS))
        if self.batch != "auto":
            if isinstance(self.batch, str):
                raise ParameterError("batch", self.batch, "an integer batch >= 1 or 'auto'")
            try:
                object.__setattr__(self, "batch", _positive_int("batch", self.batch))
            except ParameterError:
                raise ParameterError("batch", self.batch,
                                     "an integer batch >= 1 or 'auto'") from None
        object.__setattr__(self, "threads",
                           _positive_int("threads", self.threads, 1, MAX_WORKERS))
        object.__setattr__(self, "retries", _positive_int("retries", self.retries, 0))
        if self.scheduler is not None:
            s = str(self.scheduler)
            if not s.startswith(_ADDRESS_SCHEMES) and not Path(s).is_file():
                raise ParameterError(
                    "scheduler", s, "tcp://HOST:PORT (or tls://, ws://, inproc://) or the path "
                    "of an existing scheduler file", "neither an address nor a file")
            if self.workers is not None or not self.processes:
                raise ParameterError(
                    "workers", self.workers, "workers and threaded workers only for the "
                    "embedded cluster, not with a scheduler", "not applicable")
        object.__setattr__(self, "progress", check_progress(self.progress))

    def worker_count(self, tasks: int) -> int:
        """Workers of the embedded cluster for ``tasks`` tasks."""
        return max(1, min(self.workers or default_workers(), tasks))


def thread_env(threads: int = 1) -> dict[str, str]:
    """The :data:`THREAD_ENV` variables for a worker process that owns ``threads`` cores."""
    return {name: str(int(threads)) for name in THREAD_ENV}


@contextlib.contextmanager
def limit_threads(threads: int = 1) -> Iterator[None]:
    """Run the block with at most ``threads`` numba and BLAS/OpenMP threads in this thread.

    numba's count is per thread and restored afterwards (``numba.set_num_threads``, capped
    at the process's ``NUMBA_NUM_THREADS``); the BLAS and OpenMP pools through
    ``threadpoolctl``.  The sweep tasks run under it, so a point gives the same result in a
    worker process, in a threaded worker or in this process.

    Examples
    --------
    >>> import numba
    >>> with limit_threads(1):
    ...     numba.get_num_threads()
    1
    """
    import numba

    k = max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS))
    before = numba.get_num_threads()
    numba.set_num_threads(k)
    try:
        with _pools().limit(limits=k):
            yield
    finally:
        numba.set_num_threads(before)


_POOLS: list[Any] = []


def _pools() -> Any:
    """This process's ``threadpoolctl.ThreadpoolController`` (finding the libraries once
    costs about 3 ms)."""
    if not _POOLS:
        from threadpoolctl import ThreadpoolController

        _POOLS.append(ThreadpoolController())
    return _POOLS[0]


def thread_report() -> dict[str, Any]:
    """Thread counts as seen by the calling thread: numba's, the :data:`THREAD_ENV`
    variables and the BLAS/OpenMP pools (``threadpoolctl``); for checking workers
    (``client.run(thread_report)``) and tasks (``client.submit(thread_report)``)."""
    import numba
    from threadpoolctl import threadpool_info

    return {"numba": numba.get_num_threads(),
            "env": {name: os.environ.get(name) for name in THREAD_ENV},
            "pools": [p["num_threads"] for p in threadpool_info()]}


@contextlib.contextmanager
def dask_client(execution: Execution | None = None, tasks: int | None = None) -> Iterator[Any]:
    """A ``distributed.Client``: on ``execution.scheduler`` if given, else on an embedded cluster.

    The embedded ``LocalCluster`` has :meth:`Execution.worker_count` single-threaded workers
    (processes or threads), listens on 127.0.0.1 only and has no dashboard on a public
    interface.  Worker processes start with the :data:`THREAD_ENV` variables set to
    ``execution.threads`` (no oversubscription of the cores by numba, OpenMP or BLAS thread
    pools), and with glibc's allocator told to keep freed memory for reuse
    (:data:`MALLOC_ENV`, unless this process sets those variables itself).  Raises
    :class:`ClusterError` when the scheduler cannot be reached.
    """
    from distributed import Client, LocalCluster

    execution = execution or Execution()
    scheduler = execution.scheduler
    if scheduler is not None:
        kw = ({"address": scheduler} if str(scheduler).startswith(_ADDRESS_SCHEMES)
              else {"scheduler_file": scheduler})
        try:
            client = Client(timeout=30, **kw)
        except (OSError, TimeoutError, ValueError) as err:
            raise ClusterError(f"scheduler {scheduler!r}: cannot connect ({err})") from None
        try:
            yield client
        finally:
            client.close()
        return
    # With processes the scheduler and workers listen on 127.0.0.1 only; with threads
    # everything runs in this process over the in-process transport (no sockets at all).
    net = {"host": "127.0.0.1"} if execution.processes else {}
    # Worker processes import twistkit from the folder this process imported it from, so an
    # uninstalled checkout works too (PYTHONPATH is restored afterwards).
    import twistkit

    env = {"PYTHONPATH": os.pathsep.join(
        [str(Path(twistkit.__file__).resolve().parents[1])]
        + ([os.environ["PYTHONPATH"]] if os.environ.get("PYTHONPATH") else []))}
    spawn_env = thread_env(execution.threads) if execution.processes else {}
    if execution.processes:  # the user's own allocator settings win
        spawn_env.update({k: v for k, v in MALLOC_ENV.items() if k not in os.environ})
    old_env = {name: os.environ.get(name) for name in (*env, *spawn_env)}
    os.environ.update(env)
    try:
        # the thread and allocator variables are set while the processes are spawned
        # (OpenBLAS and OpenMP read them when they are loaded, glibc at the start, before the
        # Nanny could set them) and handed to the Nanny for restarted workers; this process
        # has its own back at once
        os.environ.update(spawn_env)
        try:
            # the worker processes ignore SIGINT (_interrupts_ignored, dask_setup): a
            # Ctrl-C, which the terminal sends to every process of the group, interrupts
            # this process only, and it shuts the cluster down in order
            with _interrupts_ignored():
                cluster = LocalCluster(
                    n_workers=execution.worker_count(tasks or default_workers()),
                    threads_per_worker=1,
                    processes=execution.processes,
                    # The scheduler's HTTP server (health/metrics; a dashboard only if bokeh
                    # is installed) listens on a free port of 127.0.0.1, never on every
                    # interface.
                    dashboard_address="127.0.0.1:0",
                    worker_dashboard_address="127.0.0.1:0",
                    silence_logs=logging.ERROR,
                    **net,
                    **({"env": {**env, **spawn_env}, "preload": [__name__]}
                       if execution.processes else {}),
                )
        finally:
            _restore(old_env, spawn_env)
        try:
            with Client(cluster) as client, _quiet_on_signals():
                try:
                    yield client
                except BaseException:
                    _quiet_shutdown()
                    raise
        finally:
            cluster.close()
    finally:
        _restore(old_env, env)


#: The loggers of the embedded cluster: silenced while it is shut down after an
#: interruption or an error (the workers' and the nanny's complaints about the closing
#: connections say nothing to the user).
CLUSTER_LOGGERS = ("distributed", "tornado", "asyncio")


def _quiet_shutdown() -> None:
    """Silence :data:`CLUSTER_LOGGERS` for the rest of this process's cluster shutdown."""
    # the child loggers too: Dask's logging configuration gives some of them a level of
    # their own (``tornado.application``, ``distributed.scheduler``), which a parent's
    # level does not override
    names = [n for n in logging.root.manager.loggerDict
             if any(n == p or n.startswith(p + ".") for p in CLUSTER_LOGGERS)]
    for name in {*CLUSTER_LOGGERS, *names}:
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)


@contextlib.contextmanager
def _quiet_on_signals() -> Iterator[None]:
    """While the block runs (in the main thread), SIGINT and SIGTERM first silence
    :data:`CLUSTER_LOGGERS`, then act as before (``KeyboardInterrupt``, or the handler that
    was installed): the Dask client's own reaction to the interruption, in its event loop's
    thread, can log errors before any handler of this process runs."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous: dict[int, Any] = {sig: signal.getsignal(sig)
                                for sig in (signal.SIGINT, signal.SIGTERM)}

    def quiet_then_previous(signum: int, frame: Any) -> None:
        _quiet_shutdown()
        before = previous[signum]
        if callable(before):
            before(signum, frame)
        elif signum == signal.SIGINT or before == signal.SIG_DFL:
            raise KeyboardInterrupt

    installed = []
    for sig, before in previous.items():
        if before != signal.SIG_IGN and (sig == signal.SIGINT or callable(before)):
            signal.signal(sig, quiet_then_previous)
            installed.append(sig)
    try:
        yield
    finally:
        for sig in installed:
            signal.signal(sig, previous[sig])


@contextlib.contextmanager
def cancelled_on_exit(futures: list) -> Iterator[list]:
    """Cancel the Dask ``futures`` still pending when the block ends.

    When the block ends by an exception (an interruption, an error), the cluster's loggers
    are silenced first: the scheduler's complaints about the cancelled tasks ("Couldn't
    gather keys") say nothing to the user, whose one line comes from the exception.

    Examples
    --------
    >>> with cancelled_on_exit([]) as futures:
    ...     len(futures)
    0
    """
    try:
        yield futures
    except BaseException:
        _quiet_shutdown()
        raise
    finally:
        for f in futures:
            f.cancel()


@contextlib.contextmanager
def _interrupts_ignored() -> Iterator[None]:
    """Ignore SIGINT in this process while the block runs (in the main thread only).

    Processes started in the block inherit the ignored signal: the embedded cluster's
    worker processes, which then never see the SIGINT that a terminal's Ctrl-C sends to
    every process of its group; this process gets it (``KeyboardInterrupt``) and shuts the
    cluster down in order.  A Ctrl-C during the block (the seconds the workers take to
    start) is dropped.
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def dask_setup(worker: Any) -> None:
    """Preload of the embedded cluster's worker processes: they ignore SIGINT.

    A worker the nanny starts again (after it died) does not inherit the ignored signal
    of :func:`_interrupts_ignored`; this sets it when the worker starts.
    """
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def _restore(old: dict[str, str | None], names) -> None:
    for name in names:
        value = old[name]
        if value is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = value
