"""Running a basin experiment: each sample integrated in segments until its class settles.

Sample ``i`` starts from :func:`~twistkit.experiments.basin.initial_deviation` and is
integrated by the solver door's batched stepper (:class:`twistkit.solve.BatchStepper`, the
compiled DOP853) over segments of growing length (:class:`~twistkit.experiments.basin.Schedule`),
classified after each; it is *settled* when two consecutive segment ends give the same class
(and the kind is not ``other``).  A sample that never settles before ``t_max`` keeps the
class of its last state and is counted as unclassified; no sample is ever dropped.  The
samples settle at different times, so each is a batch of one of the stepper and
``workers`` threads share the samples (the compiled code releases the GIL).

The certificate of the classical ring (the package docstring) settles a locked sample of
the uncontrolled nearest-neighbour ring with ``sigma = 0`` as ``twisted`` at once
(``certified = True``).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed

import numpy as np

from twistkit.errors import ParameterError
from twistkit.experiments.basin.classify import (
    StateClass,
    classify_state,
    initial_deviation,
    wrap_pi,
)
from twistkit.experiments.basin.options import BasinOptions
from twistkit.experiments.basin.result import BasinResult
from twistkit.graphs import ring_radius
from twistkit.guards import MIN_S_PER_OSC_EVAL, RUNAWAY_S, require_memory, require_time
from twistkit.models.base import Problem
from twistkit.models.network import KuramotoProblem
from twistkit.params import Params
from twistkit.progress import ProgressArg, check_progress, report
from twistkit.solve.solution import Status
from twistkit.solve.stepper import BatchStepper

__all__ = ["SAMPLE_BYTES", "THREAD_ROWS", "check_ring", "check_basin", "run_basin"]

#: Bytes a sample's record takes in memory until the result is built (a tuple of nine
#: Python objects, about 0.4 kB) and a thread's rows (state, stages, work rows).
SAMPLE_BYTES = 500.0
THREAD_ROWS = 24

#: One sample's record: winding, kind, settled, certified, t_class, t_final, r, deviation,
#: status.
Record = tuple[int, str, bool, bool, float, float, float, float, str]


def check_ring(params: Params) -> None:
    """Refuse a ring without neighbours (``kappa < 1/n``; ``ParameterError`` naming kappa).

    Examples
    --------
    >>> import twistkit as tk
    >>> check_ring(tk.Params(n=20, kappa=0.1))
    """
    if ring_radius(params.n, params.kappa) < 1:
        raise ParameterError("kappa", params.kappa,
                             f"kappa >= 1/n (at least one neighbour per side; n = {params.n})")


def check_basin(params: Params, options: BasinOptions, workers: int = 1) -> None:
    """Refuse a basin run that cannot fit in memory or whose time is out of all proportion.

    Raises :class:`~twistkit.errors.ParameterError` (one line naming ``kappa`` or
    ``samples``): a ring without neighbours (``kappa < 1/n``), records of all samples
    beyond the memory (:data:`SAMPLE_BYTES` each), or a run that would take more than
    :data:`~twistkit.params.RUNAWAY_S` even if every sample settled after its first segment
    at :data:`~twistkit.params.MIN_S_PER_OSC_EVAL` per unit time (real runs take 10 to 100
    times that bound).

    Examples
    --------
    >>> import twistkit as tk
    >>> check_basin(tk.Params(n=100, kappa=0.4), BasinOptions())  # the default: fine
    >>> check_basin(tk.Params(n=10**7, kappa=0.4), BasinOptions(samples=10**6)
    ...             )  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: samples = 1000000 is too large: ...
    """
    check_ring(params)
    options.sampling.initial.check_size(int(params.n))
    w = max(1, int(workers))
    n, s = int(params.n), int(options.sampling.samples)
    t_segment = options.schedule.t_segment
    require_memory("samples", s, SAMPLE_BYTES * s + THREAD_ROWS * 8.0 * n * w,
                   f"the basin run ({s} samples of n = {n})")
    require_time("samples", s, s * n * t_segment * MIN_S_PER_OSC_EVAL / w,
                 f"{s} samples of n = {n} on {w} worker(s), even if each settled after its "
                 f"first segment (t = {t_segment:g}),",
                 f"samples * n * t_segment / workers <= {RUNAWAY_S / MIN_S_PER_OSC_EVAL:.3g}")


def _certifiable(params: Params, problem: Problem) -> bool:
    """The classical case of the certificate: uncontrolled 1-nearest-neighbour ring, sigma 0."""
    spec = problem.kernel_spec()
    return (spec is not None and spec.kind == "ring" and int(spec.ipar[1]) == 1
            and params.n >= 3 and params.b1 == 0 and params.b3 == 0 and params.sigma == 0)


def _run_sample(problem: Problem, stepper: BatchStepper, options: BasinOptions, index: int,
                certify: bool) -> Record:
    """Integrate sample ``index`` segment by segment until its class settles."""
    theta = problem.target(0.0)  # the target's phases (the frame at t = 0)
    n = problem.n
    omega_d = problem.Omega_D
    schedule = options.schedule
    state = stepper.init(initial_deviation(options, theta, index))
    seg = schedule.t_segment
    prev: tuple[int, str] | None = None
    first_t = 0.0
    cls: StateClass | None = None
    while True:
        t, y = float(state.t[0]), state.y[0]
        u = theta + y
        key: tuple[int, str] | None = None
        if certify:
            if np.max(np.abs(wrap_pi(np.diff(u, append=u[:1])))) < 0.5 * np.pi:
                cls = classify_state(u, np.full(n, omega_d), options)
                return (cls.winding, "twisted", True, True, t, t, cls.r, cls.deviation,
                        "success")
            # not locked yet: every attractor here is a locked twisted state, so the
            # general rule cannot settle the sample (its class is computed only at t_max)
        if not certify or t >= schedule.t_max:
            cls = classify_state(u, stepper.derivative(state)[0] + omega_d, options)
            key = (cls.winding, cls.kind)
        if prev is not None and key == prev and cls is not None and cls.kind != "other":
            return (cls.winding, cls.kind, True, False, first_t, t, cls.r, cls.deviation,
                    "success")
        if key != prev:
            first_t = t
        prev = key
        if t >= schedule.t_max:
            break
        state = stepper.advance(state, min(t + seg, schedule.t_max))
        if state.status[0] is not Status.SUCCESS:
            break
        seg = min(seg * schedule.growth, schedule.segment_max)
    status = state.status[0].name.lower()
    t = float(state.t[0])
    if cls is None or status != "success":  # the last finite state (at time t)
        cls = classify_state(theta + state.y[0], stepper.derivative(state)[0] + omega_d,
                             options)
    kind = cls.kind if status == "success" else "other"
    return (cls.winding, kind, False, False, t, t, cls.r, cls.deviation, status)


def run_basin(
    params: Params,
    options: BasinOptions | None = None,
    *,
    workers: int = 1,
    indices: Sequence[int] | None = None,
    progress: ProgressArg = None,
) -> BasinResult:
    """Run a basin experiment on the ``floor(n kappa)``-nearest-neighbour ring.

    Parameters
    ----------
    params : Params
        The model (``b1 = b3 = 0``: the uncontrolled KM, the target ``q`` only fixes the
        frame).  For exactly ``p`` neighbours per side use ``kappa = p / n``
        (:func:`twistkit.graphs.ring_radius` counts ``p / n * n`` as ``p``).
    options : BasinOptions, optional
    workers : int
        Threads sharing the samples (the compiled integrator releases the GIL).
    indices : sequence of int, optional
        Sample indices to run (default ``range(options.sampling.samples)``); for splitting a
        run.
    progress : callable or ProgressLike, optional
        Receives ``(done, total)`` finished samples (:func:`twistkit.progress.report`).

    Returns
    -------
    BasinResult

    Examples
    --------
    >>> import twistkit as tk
    >>> p = tk.Params(n=20, q=1, kappa=1 / 20, sigma=0.0, b1=0.0, b3=0.0)
    >>> res = run_basin(p, BasinOptions(samples=8, seed=1))
    >>> res.samples, res.unclassified
    (8, 0)
    """
    options = options or BasinOptions()
    if isinstance(workers, bool) or int(workers) < 1:
        raise ParameterError("workers", workers, "an integer workers >= 1")
    check_basin(params, options, int(workers))
    idx = (list(range(options.sampling.samples)) if indices is None
           else [int(i) for i in indices])
    t0 = time.perf_counter()
    problem = KuramotoProblem(params, "ring", backend="numpy")
    stepper = BatchStepper(problem, options.step)
    certify = _certifiable(params, problem)

    def one(i: int) -> Record:
        return _run_sample(problem, stepper, options, i, certify)

    outs = []
    progress = check_progress(progress)
    report(progress, 0, len(idx))
    if int(workers) == 1 or len(idx) <= 1:
        for j, i in enumerate(idx):
            outs.append(one(i))
            report(progress, j + 1, len(idx))
    else:
        with ThreadPoolExecutor(max_workers=min(int(workers), len(idx))) as pool:
            futures = [pool.submit(one, i) for i in idx]
            for j, f in enumerate(as_completed(futures), start=1):  # counted as they finish
                f.result()
                report(progress, j, len(idx))
            outs = [f.result() for f in futures]
    cols = list(zip(*outs, strict=True))
    res = BasinResult(
        params=params,
        options=options,
        winding=np.array(cols[0], dtype=np.int64),
        kind=np.array(cols[1], dtype=object),
        settled=np.array(cols[2], dtype=bool),
        certified=np.array(cols[3], dtype=bool),
        t_class=np.array(cols[4], dtype=float),
        t_final=np.array(cols[5], dtype=float),
        r=np.array(cols[6], dtype=float),
        deviation=np.array(cols[7], dtype=float),
        status=np.array(cols[8], dtype=object),
        wall_s=time.perf_counter() - t0,
    )
    if res.unclassified:
        res.messages.append(f"{res.unclassified} of {res.samples} samples did not settle "
                            f"before t_max = {options.schedule.t_max:g}")
    return res
