"""``dop853-numba``: the compiled DOP853 behind the :func:`~twistkit.solve.integrate.integrate`
contract.

:func:`integrate_spec` drives :func:`twistkit.solve.kernels._dop853.advance` in chunks of steps
(so progress is reported and Ctrl-C is honoured between chunks); the compiled code releases
the GIL, so several runs proceed in parallel on threads (:mod:`twistkit.experiments.ensemble`).

Memory: the state, 9 stage rows holding the candidate state too (16 and a candidate row when
an output time falls strictly inside a step and the dense output is needed:
:data:`~twistkit.solve.kernels._dop853.LEAN_SLOT` says which rows the lean layout reuses), two
cos/sin rows and the requested outputs, the one at the final time written once the work rows
are freed (``save_initial=False`` asks for none at the initial time); nothing of size ``n``
is allocated per step.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from twistkit.guards import DEFAULT_MAX_STEPS
from twistkit.models.base import KernelSpec
from twistkit.solve.kernels import O_N2_LIMIT, make_rhs, use_parallel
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
from twistkit.solve.scipy_methods import scipy_method
from twistkit.solve.solution import Solution, Status

__all__ = ["dop853_numba", "integrate_spec", "native_build_deferred"]


METHOD = "dop853-numba"

_SCIPY_DOP853 = scipy_method("DOP853")

#: Depth of :func:`native_build_deferred` blocks in this process.
_DEFER_BUILD = [0]


@contextlib.contextmanager
def native_build_deferred() -> Iterator[None]:
    """Within the block, a serial run that used numba does not build the native library.

    :func:`integrate_spec` otherwise builds it (:func:`~twistkit.solve.kernels._native.
    ensure_built`, several seconds, once) after its first serial numba run, so that later
    processes skip numba's start-up.  A caller on a critical path (the first run of a
    reproduction with an empty cache, which the other workers wait for) defers that to a
    later run or to ``twistkit warmup``.  A library that exists is used either way, and the
    results are the same (the library is the same compiled code).

    Examples
    --------
    >>> from twistkit.solve.kernels import integrator
    >>> with integrator.native_build_deferred():
    ...     integrator._DEFER_BUILD[0]
    1
    >>> integrator._DEFER_BUILD[0]
    0
    """
    _DEFER_BUILD[0] += 1
    try:
        yield
    finally:
        _DEFER_BUILD[0] -= 1


def integrate_spec(
    spec: KernelSpec,
    y0: np.ndarray,
    t_eval: np.ndarray,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    max_step: float = np.inf,
    progress: Callable[[float], None] | None = None,
    *,
    chunk_work: float = 4e5,
    overwrite_y0: bool = False,
    max_steps: int | None = None,
    parallel: bool | None = None,
    native: bool = True,
    save_initial: bool = True,
) -> Solution:
    """Integrate the problem described by ``spec`` from ``y0`` with the compiled DOP853.

    Parameters
    ----------
    spec : KernelSpec
    y0 : ndarray, shape (n,)
    t_eval : ndarray
        Increasing output times, ``t_eval[0]`` is the initial time.
    rtol, atol, max_step : float
        As for SciPy's ``solve_ivp``.
    progress : callable, optional
        Called with the time reached after each chunk of steps.
    chunk_work : float
        Steps per chunk are ``max(1, chunk_work / n)``.
    overwrite_y0 : bool
        Use ``y0`` (float64, contiguous) as the state array instead of a copy (saves ``8 n``
        bytes in large runs; ``y0`` then holds the final state).
    max_steps : int, optional
        Step limit (default :data:`twistkit.guards.DEFAULT_MAX_STEPS`): the run stops with
        ``Status.MAX_STEPS`` when it is reached.  A problem that Hairer's stiffness test
        finds stiff stops with ``Status.STIFF``.
    parallel : bool, optional
        Use the threaded kernels (default: :func:`twistkit.solve.kernels.use_parallel`
        ``(n)``).  Serial and threaded runs do the same arithmetic in the same order:
        bitwise the same results, whatever the number of threads.
    native : bool
        A serial run uses the ahead-of-time library of :mod:`twistkit.solve.kernels._native`
        when it has been built (same compiled code, bitwise the same results, no numba
        start-up); False keeps numba.
    save_initial : bool
        False: ``t_eval[0]`` is only the initial time, not an output time, and the solution
        holds the states at ``t_eval[1:]`` (a large run that asks for its final state alone
        then keeps no copy of the initial one: ``8 n`` bytes less).

    Returns
    -------
    Solution
        ``method = "dop853-numba"``; ``extra`` holds ``nrejected``.  Never raises for a failed
        integration.
    """
    start = time.perf_counter()
    n = spec.n
    t_eval = np.ascontiguousarray(t_eval, dtype=float)
    y = np.ascontiguousarray(y0, dtype=float) if overwrite_y0 else np.array(y0, dtype=float)
    if y.shape != (n,):
        raise ValueError(f"y0 has shape {y.shape}, the problem has {n} unknowns")
    t0, t_bound = float(t_eval[0]), float(t_eval[-1])
    if not save_initial:
        if len(t_eval) < 2:
            raise ValueError("save_initial=False needs an output time after t_eval[0]")
        t_eval = t_eval[1:]
    interior = bool(np.any((t_eval > t0) & (t_eval < t_bound)))
    # stage rows: all 16 when an output falls inside a step (dense output), else the lean
    # layout's 9 (rows of stages no longer needed are reused)
    K = np.empty((N_EXT if interior else LEAN_ROWS, n))
    # the candidate state: its own row, or in the lean layout a stage row that is free when
    # it is formed (LEAN_YNEW_ROW; n = 1e7: 80 MB less)
    ynew = np.empty(n) if interior else K[LEAN_YNEW_ROW]
    yout = np.empty((len(t_eval), n))  # (pages are touched only when a row is written)
    nw = work_len(n)
    wargs = (np.empty(n), np.empty(n), np.empty(nw), np.empty(nw))  # cw, sw, bc, bs
    args = spec.args()
    par = use_parallel(n) if parallel is None else bool(parallel)
    native_fn = load_native() if native and not par else None
    adv: Callable[..., int]
    if native_fn is not None:  # the ahead-of-time library: numba is not even imported
        adv = _native_advance(native_fn, not interior)
    else:
        from twistkit.solve.kernels._dop853 import (
            advance,
            advance_lean,
            advance_lean_par,
            advance_par,
        )

        if interior:
            adv = advance_par if par else advance
        else:
            adv = advance_lean_par if par else advance_lean
    # the first call of adv evaluates f(y0) and chooses the initial step (istate[1] = 0)
    fstate = np.array([t0, 0.0])
    istate = np.array([0, 0, 0, 0, 0, 0], dtype=np.int64)
    chunk = max(1, int(chunk_work / n))
    limit = DEFAULT_MAX_STEPS if max_steps is None else int(max_steps)
    code = FINISHED if t_bound <= t0 else 0
    if t_bound <= t0:
        yout[0] = y
        istate[0] = 1
    # The output at t_bound is the state after the last step, bit for bit (the kernel copies
    # y_new there): the kernel is not given it, and it is copied once the work rows are
    # freed, so that its pages are not part of the peak memory (n = 1e7: 80 MB).
    split = len(t_eval) > 1 or t_bound > t0  # the last output is copied after the run
    te_k, yout_k = (t_eval[:-1], yout[:-1]) if split else (t_eval, yout)
    while code not in (FINISHED, TOO_SMALL, STIFF):
        left = limit - int(istate[2])
        if left <= 0:
            break
        code = adv(*args, y, ynew, K, te_k, yout_k, fstate, istate, t_bound, rtol, atol,
                   float(max_step), min(chunk, left), limit, *wargs)
        if progress is not None:
            progress(float(fstate[0]))
    if code == FINISHED and split:
        del K, ynew, wargs  # (used below only for a run that did not finish)
        yout[-1] = y
        istate[0] += 1
    got = int(istate[0])
    t_out, y_out = t_eval[:got], yout[:got]
    if code == FINISHED and np.all(np.isfinite(y_out)):
        status, msg = Status.SUCCESS, Status.SUCCESS.message
    elif code in (STIFF, RUNNING) and np.all(np.isfinite(y_out)):
        status = Status.STIFF if code == STIFF else Status.MAX_STEPS
        what = ("the problem appears stiff (Hairer's test; at its stable step the run needs "
                 f"more than max_steps = {limit} steps); try method Radau" if code == STIFF
                else f"the step limit max_steps = {limit} was reached")
        msg = f"{METHOD} stopped at t = {float(fstate[0]):g} of {t_bound:g}: {what}"
    else:
        good = np.all(np.isfinite(y_out), axis=1)
        if not good.all():
            first_bad = int(np.argmin(good))
            status = Status.NONFINITE
            msg = f"{Status.NONFINITE.message} at t = {float(t_out[first_bad]):g}"
            t_out, y_out = t_out[:first_bad], y_out[:first_bad]
        else:
            with np.errstate(all="ignore"):
                from twistkit.solve.kernels._numba import NO_STAGES, stage_rhs

                f = np.empty(n)
                stage_rhs(*args, y, f.reshape(1, n), NO_STAGES, 0, 0.0, f, *wargs, f[:0])
            finite = bool(np.all(np.isfinite(f)) and np.all(np.isfinite(y)))
            status = Status.SOLVER_FAILED if finite else Status.NONFINITE
            why = "no step size met the tolerances" if finite else (
                "nan or inf in the right-hand side"
            )
            msg = (f"{METHOD} stopped at t = {float(fstate[0]):g} of {t_bound:g}: "
                   f"required step size is less than spacing between numbers ({why})")
    sol = Solution(
        t=t_out,
        y=y_out,
        status=status,
        message=msg,
        nfev=int(istate[1]),
        nsteps=int(istate[2]),
        wall_s=time.perf_counter() - start,
        method=METHOD,
        extra={"nrejected": int(istate[3]), "kernel": spec.kind, "parallel": par,
               "native": native_fn is not None},
    )
    if native and not par and native_fn is None and not _DEFER_BUILD[0]:
        ensure_built()  # once (seconds): later processes skip numba's start-up
    return sol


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


def dop853_numba(
    problem: Any,
    y0: np.ndarray,
    t_eval: np.ndarray,
    settings: Any,
    progress: Callable[[float], None] | None = None,
) -> Solution:
    """The ``dop853-numba`` entry of :data:`twistkit.solve.integrate.METHODS`.

    The problem's :class:`KernelSpec` is integrated by the compiled loop.  A problem
    without one (``kernel_spec()`` is ``None``), or an O(n^2) coupling above
    :data:`O_N2_LIMIT` unknowns, is integrated by SciPy's DOP853 (the same method and
    step-size control, with Python overhead) over the backend's ``rhs``;
    ``Solution.extra["fallback"]`` then says so.
    """
    spec = problem.kernel_spec()
    reason = None
    if spec is None:
        reason = "scipy DOP853: the problem has no compiled kernel"
    elif spec.quadratic and spec.n > O_N2_LIMIT:
        # The compiled loop applies circulant/dense couplings (the CL's box kernel, a
        # DenseCoupling) in O(n^2) per evaluation; the backend's rhs does it in
        # O(n log n) by FFT (CL) or with BLAS, which wins beyond a few hundred unknowns
        # (measured: CL, 4096 modes, t = 50: 17.8 s compiled against 0.18 s).
        reason = "scipy DOP853: O(n^2) coupling in the compiled loop; the rhs's FFT/BLAS path"
    if reason is not None:
        sol = _SCIPY_DOP853(make_rhs(problem), y0, t_eval, settings, progress)
        sol.extra["fallback"] = reason
        return sol
    return integrate_spec(spec, y0, t_eval, settings.rtol, settings.atol, settings.max_step,
                          progress, max_steps=getattr(settings, "max_steps", None))
