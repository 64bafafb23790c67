"""The compiled DOP853 over a :class:`~twistkit.models.base.KernelSpec`: ``dop853-numba``'s core.

:func:`integrate_spec` drives :func:`twistkit.solve.kernels._dop853.advance` in chunks of
steps (so progress is reported and Ctrl-C is honoured between chunks); the compiled code
releases the GIL, so several runs proceed in parallel on threads
(:mod:`twistkit.experiments.ensemble`).  The solver object of the registry is
:class:`twistkit.solve.ode.Dop853Solver`; the batched stepper of
:mod:`twistkit.solve.stepper` calls :func:`integrate_spec` per segment.

Memory: the state, 9 stage rows holding the candidate state too (16 and a candidate row when
an output time falls strictly inside a step and the dense output is needed:
:data:`~twistkit.solve.kernels._dop853.LEAN_SLOT` says which rows the lean layout reuses), two
cos/sin rows and the requested outputs, the one at the final time written once the work rows
are freed (``OutputOptions(save_initial=False)`` asks for none at the initial time); nothing
of size ``n`` is allocated per step.

Compilation happens in two named places only.  The first run that needs an entry point
has numba compile it (or load it from numba's disk cache).  After a serial run that used
numba, and when the run's :class:`~twistkit.solve.options.BuildPolicy` says
``build_native``, the ahead-of-time library is built once per process
(:func:`~twistkit.solve.kernels._native.ensure_built`), so that later processes skip
numba's start-up; :func:`twistkit.solve.kernels.warm_up` does both ahead of time.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from twistkit.models.base import KernelSpec
from twistkit.solve.kernels._layout import (
    FINISHED,
    LEAN_ROWS,
    LEAN_YNEW_ROW,
    N_EXT,
    RUNNING,
    STIFF,
    TOO_SMALL,
    work_len,
)
from twistkit.solve.kernels._native import ensure_built
from twistkit.solve.kernels._native import load as load_native
from twistkit.solve.kernels.policy import prepare_threads, use_parallel
from twistkit.solve.options import BuildPolicy, ComputeOptions, OutputOptions, StepControl
from twistkit.solve.solution import Solution, Status

__all__ = ["METHOD", "integrate_spec"]

#: The name of the compiled DOP853 in :data:`twistkit.solve.integrate.METHODS`.
METHOD = "dop853-numba"

_STEP = StepControl()
_OUTPUT = OutputOptions()
_COMPUTE = ComputeOptions()
_BUILD = BuildPolicy()


def integrate_spec(
    spec: KernelSpec,
    y0: np.ndarray,
    t_eval: np.ndarray,
    step: StepControl = _STEP,
    *,
    output: OutputOptions = _OUTPUT,
    compute: ComputeOptions = _COMPUTE,
    build: BuildPolicy = _BUILD,
    progress: Callable[[float], None] | None = None,
) -> Solution:
    """Integrate the problem described by ``spec`` from ``y0`` with the compiled DOP853.

    Parameters
    ----------
    spec : KernelSpec
    y0 : ndarray, shape (n,)
    t_eval : ndarray
        Increasing output times, ``t_eval[0]`` is the initial time.
    step : StepControl
        Tolerances, largest step and step limit (``Status.MAX_STEPS`` when reached; a problem
        that Hairer's stiffness test finds stiff stops with ``Status.STIFF``).
    output : OutputOptions
        Whether ``t_eval[0]`` is an output, and whether ``y0`` may be used as the state.
    compute : ComputeOptions
        Threaded or serial kernels, steps per chunk.
    build : BuildPolicy
        Whether the ahead-of-time library may be used, and built after a serial numba run.
    progress : callable, optional
        Called with the time reached after each chunk of steps.

    Returns
    -------
    Solution
        ``method = "dop853-numba"``; ``extra`` holds ``nrejected``, ``kernel``, ``parallel``
        and ``native``.  Never raises for a failed integration.

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> prob = tk.KuramotoProblem(tk.Params(n=50, q=1, kappa=0.2, b1=0.5), backend="numpy")
    >>> sol = integrate_spec(prob.kernel_spec(), np.full(50, 0.1), np.array([0.0, 20.0]),
    ...                      StepControl(rtol=1e-9, atol=1e-11))
    >>> sol.status, bool(np.abs(sol.y[-1]).max() < 1e-3)
    (<Status.SUCCESS: 'success'>, True)
    """
    start = time.perf_counter()
    rows = _Rows.allocate(spec, y0, t_eval, output)
    par = use_parallel(spec.n) if compute.parallel is None else bool(compute.parallel)
    adv, native = _entry_point(par, rows.interior, build)
    code = _drive(rows, spec, adv, step, compute, progress)
    t_out, y_out, status, msg = _outcome(rows, spec, code, step.limit)
    sol = Solution(
        t=t_out,
        y=y_out,
        status=status,
        message=msg,
        nfev=int(rows.istate[1]),
        nsteps=int(rows.istate[2]),
        wall_s=time.perf_counter() - start,
        method=METHOD,
        extra={"nrejected": int(rows.istate[3]), "kernel": spec.kind, "parallel": par,
               "native": native},
    )
    if build.native and build.build_native and not par and not native:
        ensure_built()  # once (seconds): later processes skip numba's start-up
    return sol


@dataclass
class _Rows:
    """The arrays of one run: state, stage rows, candidate, outputs, work rows, counters."""

    y: np.ndarray
    ynew: np.ndarray | None
    K: np.ndarray | None
    yout: np.ndarray
    work: tuple[np.ndarray, ...]  # cw, sw, bc, bs
    t_eval: np.ndarray  # the output times
    t0: float
    t_bound: float
    interior: bool  # an output falls strictly inside the run: dense output needed
    fstate: np.ndarray  # [t, h]
    istate: np.ndarray  # [outputs written, nfev, nsteps, nrejected, ...]

    @classmethod
    def allocate(cls, spec: KernelSpec, y0: np.ndarray, t_eval: np.ndarray,
                 output: OutputOptions) -> _Rows:
        n = spec.n
        t_eval = np.ascontiguousarray(t_eval, dtype=float)
        y = (np.ascontiguousarray(y0, dtype=float) if output.overwrite_y0
             else np.array(y0, dtype=float))
        if y.shape != (n,):
            raise ValueError(f"y0 has shape {y.shape}, the problem has {n} unknowns")
        t0, t_bound = float(t_eval[0]), float(t_eval[-1])
        if not output.save_initial:
            if len(t_eval) < 2:
                raise ValueError("save_initial=False needs an output time after t_eval[0]")
            t_eval = t_eval[1:]
        interior = bool(np.any((t_eval > t0) & (t_eval < t_bound)))
        # stage rows: all 16 when an output falls inside a step (dense output), else the
        # lean layout's 9 (rows of stages no longer needed are reused)
        K = np.empty((N_EXT if interior else LEAN_ROWS, n))
        # the candidate state: its own row, or in the lean layout a stage row that is free
        # when it is formed (LEAN_YNEW_ROW)
        ynew = np.empty(n) if interior else K[LEAN_YNEW_ROW]
        yout = np.empty((len(t_eval), n))  # (pages are touched only when a row is written)
        nw = work_len(n)
        work = (np.empty(n), np.empty(n), np.empty(nw), np.empty(nw))
        # the first call of the kernel evaluates f(y0) and chooses the initial step
        fstate = np.array([t0, 0.0])
        istate = np.array([0, 0, 0, 0, 0, 0], dtype=np.int64)
        return cls(y, ynew, K, yout, work, t_eval, t0, t_bound, interior, fstate, istate)

    @property
    def split(self) -> bool:
        """The last output is the state after the last step, copied once the run is done."""
        return len(self.t_eval) > 1 or self.t_bound > self.t0

    def release_work(self) -> None:
        """Drop the stage and work rows (before the final output is written: lower peak)."""
        self.K = self.ynew = None
        self.work = ()


def _entry_point(par: bool, interior: bool, build: BuildPolicy) -> tuple[Callable[..., int], bool]:
    """The ``advance`` function of the layout (dense or lean) on one core or numba's threads,
    from the ahead-of-time library when ``build`` allows it and it exists; whether it is."""
    native_fn = load_native() if build.native and not par else None
    if native_fn is not None:  # the ahead-of-time library: numba is not even imported
        return _native_advance(native_fn, not interior), True
    if par:
        prepare_threads()
    from twistkit.solve.kernels._dop853 import (
        advance,
        advance_lean,
        advance_lean_par,
        advance_par,
    )

    if interior:
        return (advance_par if par else advance), False
    return (advance_lean_par if par else advance_lean), False


def _drive(rows: _Rows, spec: KernelSpec, adv: Callable[..., int], step: StepControl,
           compute: ComputeOptions, progress: Callable[[float], None] | None) -> int:
    """Call ``adv`` chunk by chunk until the run finishes, fails or reaches the step limit;
    the last status code."""
    args = spec.args()
    chunk = max(1, int(compute.chunk_work / spec.n))
    limit = step.limit
    istate, fstate = rows.istate, rows.fstate
    code = FINISHED if rows.t_bound <= rows.t0 else 0
    if rows.t_bound <= rows.t0:
        rows.yout[0] = rows.y
        istate[0] = 1
    # The output at t_bound is the state after the last step, bit for bit (the kernel copies
    # y_new there): the kernel is not given it, and it is copied once the work rows are
    # freed, so that its pages are not part of the peak memory.
    te_k, yout_k = (rows.t_eval[:-1], rows.yout[:-1]) if rows.split else (rows.t_eval, rows.yout)
    while code not in (FINISHED, TOO_SMALL, STIFF):
        left = limit - int(istate[2])
        if left <= 0:
            break
        code = adv(*args, rows.y, rows.ynew, rows.K, te_k, yout_k, fstate, istate, rows.t_bound,
                   step.rtol, step.atol, float(step.max_step), min(chunk, left), limit,
                   *rows.work)
        if progress is not None:
            progress(float(fstate[0]))
    if code == FINISHED and rows.split:
        rows.release_work()  # (used below only for a run that did not finish)
        rows.yout[-1] = rows.y
        istate[0] += 1
    return code


def _outcome(rows: _Rows, spec: KernelSpec, code: int,
             limit: int) -> tuple[np.ndarray, np.ndarray, Status, str]:
    """The outputs reached, the status and its message."""
    got = int(rows.istate[0])
    t_out, y_out = rows.t_eval[:got], rows.yout[:got]
    t_reached, t_bound = float(rows.fstate[0]), rows.t_bound
    if code == FINISHED and np.all(np.isfinite(y_out)):
        return t_out, y_out, Status.SUCCESS, Status.SUCCESS.message
    if code in (STIFF, RUNNING) and np.all(np.isfinite(y_out)):
        what = ("the problem appears stiff (Hairer's test; at its stable step the run needs "
                f"more than max_steps = {limit} steps); try method Radau" if code == STIFF
                else f"the step limit max_steps = {limit} was reached")
        return (t_out, y_out, Status.STIFF if code == STIFF else Status.MAX_STEPS,
                f"{METHOD} stopped at t = {t_reached:g} of {t_bound:g}: {what}")
    good = np.all(np.isfinite(y_out), axis=1)
    if not good.all():
        first_bad = int(np.argmin(good))
        return (t_out[:first_bad], y_out[:first_bad], Status.NONFINITE,
                f"{Status.NONFINITE.message} at t = {float(t_out[first_bad]):g}")
    finite = _rhs_finite(rows, spec)
    why = "no step size met the tolerances" if finite else "nan or inf in the right-hand side"
    return (t_out, y_out, Status.SOLVER_FAILED if finite else Status.NONFINITE,
            f"{METHOD} stopped at t = {t_reached:g} of {t_bound:g}: "
            f"required step size is less than spacing between numbers ({why})")


def _rhs_finite(rows: _Rows, spec: KernelSpec) -> bool:
    """Whether the state and the right-hand side at it are finite (a run that failed)."""
    from twistkit.solve.kernels._numba import NO_STAGES, stage_rhs

    n = spec.n
    with np.errstate(all="ignore"):
        f = np.empty(n)
        stage_rhs(*spec.args(), rows.y, f.reshape(1, n), NO_STAGES, 0, 0.0, f, *rows.work,
                  f[:0])
    return bool(np.all(np.isfinite(f)) and np.all(np.isfinite(rows.y)))


def _native_advance(fn: Callable[..., int], lean: bool) -> Callable[..., int]:
    """:func:`~twistkit.solve.kernels._dop853.advance` (or ``advance_lean``) by the
    ahead-of-time library :mod:`twistkit.solve.kernels._native` (same arguments)."""

    def ptr(a: np.ndarray) -> int:
        return int(a.ctypes.data)

    def adv(ipar, fpar, theta, w, y, ynew, K, t_eval, yout, fstate, istate, t_bound, rtol, atol,
            max_step, max_steps, budget, cw, sw, bc, bs):
        arrays = (ipar, fpar, theta, w, y, ynew, K, t_eval, yout, fstate, istate, cw, sw, bc, bs)
        for a in arrays:  # the C entry point trusts these: check once per call
            if not a.flags.c_contiguous or a.dtype != (np.int64 if a is ipar or a is istate
                                                        else np.float64):
                raise ValueError("native kernels need C-contiguous int64/float64 arrays")
        n = y.shape[0]
        if theta.shape[0] not in (1, n):
            raise ValueError(f"theta has {theta.shape[0]} values, expected 1 or n = {n}")
        return int(fn(int(lean), ptr(ipar), ptr(fpar), ptr(theta), theta.shape[0], ptr(w),
                      w.shape[0], ptr(y),
                      ptr(ynew), ptr(K), K.shape[0], ptr(t_eval), t_eval.shape[0], ptr(yout),
                      ptr(fstate), ptr(istate), t_bound, rtol, atol, max_step, max_steps, budget,
                      ptr(cw), ptr(sw), ptr(bc), ptr(bs), bc.shape[0], n))

    return adv
