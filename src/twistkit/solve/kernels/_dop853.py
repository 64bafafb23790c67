"""A compiled DOP853 (Dormand-Prince 8(5,3)) with SciPy's step-size control.

The Butcher tableau, the error estimators ``E3, E5`` and the dense-output matrix ``D``
are Hairer's, read at import time from :mod:`scipy.integrate._ivp.dop853_coefficients`.
The control is a transcription of SciPy's ``RungeKutta._step_impl`` and
``DOP853._estimate_error_norm`` (safety 0.9, factors in [0.2, 10], exponent -1/8, the
same clamping to ``max_step`` and the minimum step ``10 ulp(t)``), the initial step of
``select_initial_step`` and the 7th-order dense output of ``Dop853DenseOutput`` (three
extra stages, evaluated only on steps that contain an output time strictly inside them).
Step sequences therefore agree with SciPy's up to rounding; ``tests/test_dop853_numba.py``
checks trajectories and step counts.

Every stage is one call of the fused :func:`~twistkit.solve.kernels._numba.stage_rhs`, so the
only arrays of size ``n`` are the state, the candidate state, the stage rows ``K`` and the
two cos/sin work rows.  ``y_new`` and both error estimates are formed in one pass over the
stages (:func:`_combine_py`).

One source, four compiled entry points (:func:`specialise` binds the right-hand side, the
vector operations and the row layout): :data:`advance` (16 stage rows: dense output),
:data:`advance_lean` (9 rows, :data:`LEAN_SLOT`: outputs only at step ends) and their
threaded twins :data:`advance_par`, :data:`advance_lean_par`.  Each is compiled and cached
only when a run needs it; the serial two also go into the ahead-of-time library of
:mod:`twistkit.solve.kernels._native`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit, prange
from scipy.integrate._ivp import dop853_coefficients as _dc

from twistkit.solve.kernels._cache import drop_stale_indexes
from twistkit.solve.kernels._codegen import specialise, wide_vectors
from twistkit.solve.kernels._numba import stage_rhs, stage_rhs_par

# the integrators are compiled with _numba's right-hand side inlined (with its sin/cos and
# _layout's constants): a cache older than any of these files is stale
drop_stale_indexes(__file__, ("_numba.py", "_sincos.py", "_codegen.py", "_layout.py"))

N_STAGES = _dc.N_STAGES  # 12
N_EXT = _dc.N_STAGES_EXTENDED  # 16
A = np.ascontiguousarray(_dc.A, dtype=float)
B = np.ascontiguousarray(_dc.B, dtype=float)
C = np.ascontiguousarray(_dc.C, dtype=float)
E3 = np.ascontiguousarray(_dc.E3, dtype=float)
E5 = np.ascontiguousarray(_dc.E5, dtype=float)
D = np.ascontiguousarray(_dc.D, dtype=float)

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
ERROR_EXPONENT = -1.0 / 8.0

# status codes of advance, and the row counts (shared with numba-free callers)
from twistkit.solve.kernels._layout import (  # noqa: E402, F401
    FINISHED,
    LEAN_ROWS,
    LEAN_YNEW_ROW,
    RESUM,
    RUNNING,
    STIFF,
    TOO_SMALL,
)

assert N_EXT == 16  # _layout.N_EXT

#: Hairer's stiffness test (DOP853, ``NSTIFF``): every this many accepted steps, and on every
#: step after a positive test.
NSTIFF = 1000
#: ``h |lambda|`` above which a step is stiff (the stability boundary of DOP853, Hairer's 6.1).
STIFF_HLAMB = 6.1
#: Positive tests in a row that declare the problem stiff (Hairer's 15), and negative ones
#: that reset the count (Hairer's 6).
STIFF_COUNT, NONSTIFF_COUNT = 15, 6

# The right-hand side and the per-step vector operations of _initial_step_py / _advance_py,
# bound per entry point by specialise (see the end of the module).
_stage: Any = None
_combine: Any = None
_combine_one: Any = None
_accept: Any = None
_finite: Any = None
_first_step: Any = None
_AK: Any = None  # stage coefficients by row of K (shape (stages, rows))
_SLOT: Any = None  # row of K that holds stage j
_EXTENDED = True  # the layout has the dense-output stages
_KEEP_Y12 = False  # stage 12 keeps its argument Y_12 in row LEAN_YNEW_ROW (lean layout)


def _initial_step_py(ipar, fpar, theta, w, y0, K, y1, t0, t_bound, max_step, rtol, atol, cw, sw,
                     bc, bs):
    """SciPy's ``select_initial_step`` for order 7; ``K[0]`` must hold ``f(y0)``.

    Uses ``y1`` and ``K[1]`` as scratch; one right-hand-side evaluation.
    """
    wide_vectors()
    n = y0.shape[0]
    interval = abs(t_bound - t0)
    if interval == 0.0:
        return 0.0
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sc = atol + abs(y0[i]) * rtol
        d0 += (y0[i] / sc) ** 2
        d1 += (K[0, i] / sc) ** 2
    d0 = math.sqrt(d0) / math.sqrt(n)
    d1 = math.sqrt(d1) / math.sqrt(n)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, interval)
    for i in range(n):
        y1[i] = y0[i] + h0 * K[0, i]
    f1 = K[1]
    _stage(ipar, fpar, theta, w, y1, K, A[0], np.int64(0), 0.0, f1, cw, sw, bc, bs, f1[:0])
    d2 = 0.0
    for i in range(n):
        sc = atol + abs(y0[i]) * rtol
        d2 += ((f1[i] - K[0, i]) / sc) ** 2
    d2 = math.sqrt(d2) / math.sqrt(n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100 * h0, h1, interval, max_step)


def _advance_py(ipar, fpar, theta, w, y, ynew, K, t_eval, yout, fstate, istate, t_bound, rtol,
                atol, max_step, max_steps, budget, cw, sw, bc, bs):
    """Take up to ``max_steps`` accepted steps; record outputs at ``t_eval`` on the way.

    The right-hand side ``_stage`` (:func:`~twistkit.solve.kernels._numba.stage_rhs` or its
    threaded twin) and the per-step vector operations ``_combine``, ``_accept``, ``_finite``
    (:func:`combine`, :func:`accept`, :func:`finite` or their threaded twins) are globals
    that :func:`specialise` binds: :func:`advance` runs on one core, :func:`advance_par`
    on numba's threads, and each is compiled (and cached) only when a run needs it.

    ``K[0]`` holds ``f(t, y)`` on exit (FSAL) and on entry, except on the first call
    (``istate[1] = 0`` evaluations so far), which computes it and the initial step (SciPy's
    ``select_initial_step``, :func:`_initial_step_py`) itself: one compiled function per run,
    so its right-hand side is compiled into one caller only.  ``fstate = [t, h_abs]``,
    ``istate = [i_eval, nfev, nsteps, nrejected, iasti, nonsti]`` are updated in place.
    Returns :data:`RUNNING`, :data:`FINISHED`, :data:`TOO_SMALL` or :data:`STIFF`.

    Stiffness detection is Hairer's (DOP853, E. Hairer, S. P. Norsett, G. Wanner, *Solving
    Ordinary Differential Equations I*, 2nd ed., section II.10 and the code ``dop853.f``):
    ``h lambda ~ h |f(y_new) - f(Y_12)| / |y_new - Y_12|`` with ``Y_12`` the argument of the
    12th stage (``c_12 = 1``); 15 values above 6.1 without 6 below in between declare the
    step stability-limited.  Unlike Hairer's code, the run stops (:data:`STIFF`) only if, at
    that step size, the rest of the interval would take more than ``budget`` steps (the
    steps left under the run's step limit): a run that relaxes onto an attracting state is
    stability-limited too, but cheaply, and goes on.
    """
    wide_vectors()
    n = y.shape[0]
    m = t_eval.shape[0]
    t = fstate[0]
    h_abs = fstate[1]
    nrows = K.shape[0]  # a run-time int64: the stage kernel keeps its one signature
    extended = _EXTENDED and nrows >= N_EXT
    s12 = _SLOT[N_STAGES]
    if istate[1] == 0:  # first call: K[0] = f(y0) and SciPy's initial step (two evaluations)
        _stage(ipar, fpar, theta, w, y, K, A[0], np.int64(0), 0.0, K[0], cw, sw, bc, bs,
               y[:0])
        h_abs = _first_step(ipar, fpar, theta, w, y, K, ynew, t, t_bound, max_step, rtol, atol,
                            cw, sw, bc, bs)
        istate[1] = 2
    for _ in range(max_steps):
        if t >= t_bound:
            fstate[0] = t
            fstate[1] = h_abs
            return FINISHED
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs > max_step:
            h_abs = max_step
        elif h_abs < min_step:
            h_abs = min_step
        # (a nan h_abs stays nan and stops below)
        accepted = False
        rejected = False
        stiff_due = (istate[2] + 1) % NSTIFF == 0 or istate[4] > 0
        stden = 0.0
        h = 0.0
        t_new = t
        while not accepted:
            if not h_abs >= min_step:  # also stops on a nan step (overflowing error norms)
                fstate[0] = t
                fstate[1] = h_abs
                return TOO_SMALL
            h = h_abs
            t_new = t + h
            if t_new - t_bound > 0:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            for s in range(1, N_STAGES):
                row = K[_SLOT[s]]
                keep = row[:0]
                if _KEEP_Y12 and stiff_due and s == N_STAGES - 1:
                    # the lean layout writes the 12th stage over the 5th one's row, which it
                    # reads: its argument Y_12 goes to the 4th one's row (read by the 12th
                    # alone; y_new's row below) for the stiffness test
                    keep = K[LEAN_YNEW_ROW]
                _stage(ipar, fpar, theta, w, y, K, _AK[s], nrows, h, row, cw, sw, bc, bs, keep)
            if stiff_due:
                # |y_new - Y_12|^2 before y_new is stored (the lean layout keeps y_new where
                # it keeps Y_12).  y_new[i] is formed as _combine_one forms it (the same
                # terms in the same order: the same bits), and Y_12 as stage 12 formed it.
                stden = 0.0
                a12 = A[N_STAGES - 1]
                for i in range(n):
                    acc = 0.0
                    for j in range(N_STAGES):
                        if _USED[j]:
                            acc += K[_SLOT[j], i] * B[j]
                    yn = y[i] + h * acc
                    if _KEEP_Y12:
                        y12 = K[LEAN_YNEW_ROW, i]
                    else:
                        acc = 0.0
                        for j in range(N_STAGES - 1):
                            acc += a12[j] * K[_SLOT[j], i]
                        y12 = y[i] + h * acc
                    stden += (yn - y12) ** 2
            e5, e3 = _combine(y, K, h, ynew, rtol, atol)
            _stage(ipar, fpar, theta, w, ynew, K, A[0], np.int64(0), 0.0, K[s12], cw, sw, bc, bs,
                   ynew[:0])
            istate[1] += N_STAGES
            if not _finite(K[s12]):  # E5[12] = E3[12] = 0: SciPy's 0 * inf = nan error
                e5 = np.nan
            if e5 == 0.0 and e3 == 0.0:
                err = 0.0
            else:
                err = abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * n)
            if err < 1.0:
                if err == 0.0:
                    factor = MAX_FACTOR
                else:
                    factor = min(MAX_FACTOR, SAFETY * err**ERROR_EXPONENT)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                accepted = True
            else:
                factor = SAFETY * err**ERROR_EXPONENT
                if not factor > MIN_FACTOR:  # also catches nan, as Python's max(0.2, nan)
                    factor = MIN_FACTOR
                h_abs *= factor
                rejected = True
                istate[3] += 1
        # ---- outputs in (t, t_new] (t_eval[0] = t0 is taken on the first step)
        have_extra = False
        while istate[0] < m and t_eval[istate[0]] <= t_new:
            te = t_eval[istate[0]]
            row = yout[istate[0]]
            x = (te - t) / h
            if x == 0.0:
                for i in range(n):  # explicit loops: no overlap test, no temporary
                    row[i] = y[i]
            elif te == t_new:
                for i in range(n):
                    row[i] = ynew[i]
            else:
                if not extended:  # caller allocated no extra stages: cannot interpolate
                    fstate[0] = t
                    fstate[1] = h_abs
                    return TOO_SMALL
                if not have_extra:
                    for s in range(N_STAGES + 1, N_EXT):
                        _stage(ipar, fpar, theta, w, y, K, A[s], nrows, h, K[s], cw, sw, bc,
                               bs, y[:0])
                    istate[1] += N_EXT - N_STAGES - 1
                    have_extra = True
                for i in range(n):
                    dy = ynew[i] - y[i]
                    f0 = K[0, i]
                    f1 = K[N_STAGES, i]
                    r0 = 0.0
                    r1 = 0.0
                    r2 = 0.0
                    r3 = 0.0
                    for j in range(N_EXT):
                        kj = K[j, i]
                        r0 += D[0, j] * kj
                        r1 += D[1, j] * kj
                        r2 += D[2, j] * kj
                        r3 += D[3, j] * kj
                    # F = [dy, h f0 - dy, 2 dy - h (f1 + f0), h D K]; SciPy's Horner order
                    acc = h * r3
                    acc *= x
                    acc += h * r2
                    acc *= 1 - x
                    acc += h * r1
                    acc *= x
                    acc += h * r0
                    acc *= 1 - x
                    acc += 2 * dy - h * (f1 + f0)
                    acc *= x
                    acc += h * f0 - dy
                    acc *= 1 - x
                    acc += dy
                    acc *= x
                    row[i] = acc + y[i]
            istate[0] += 1
        # ---- stiffness test (Hairer), before y and K[0] are overwritten
        if stiff_due:
            stnum = 0.0
            s11 = _SLOT[N_STAGES - 1]
            for i in range(n):
                stnum += (K[s12, i] - K[s11, i]) ** 2
            if stden > 0.0:
                hlamb = abs(h) * math.sqrt(stnum / stden)
                if hlamb > STIFF_HLAMB:
                    istate[5] = 0
                    istate[4] += 1
                    if istate[4] >= STIFF_COUNT:
                        if (t_bound - t) > (budget - istate[2]) * abs(h):
                            fstate[0] = t
                            fstate[1] = h_abs
                            return STIFF
                        istate[4] = 0  # stiff but affordable: test again later
                else:
                    istate[5] += 1
                    if istate[5] >= NONSTIFF_COUNT:
                        istate[4] = 0
        # ---- accept
        _accept(y, ynew, K, s12)
        t = t_new
        istate[2] += 1
    fstate[0] = t
    fstate[1] = h_abs
    if t >= t_bound:
        return FINISHED
    return RUNNING


# ------------------------------------------------------------ per-step vector operations
#: Which stages enter ``y_new`` and the error estimates (compile-time constants: the loops
#: below skip the zero coefficients without a test at run time).
_USED = (B != 0.0) | (E5[:N_STAGES] != 0.0) | (E3[:N_STAGES] != 0.0)
assert E5[N_STAGES] == 0.0 and E3[N_STAGES] == 0.0  # f(y_new) does not enter the error


def _combine_one_py(y, K, h, ynew, rtol, atol, i):
    """``y_new[i] = y[i] + h sum_j b_j K_j,i``; returns the scaled error terms at ``i``.

    The sums run over the stages in order (stage ``j`` in row ``_SLOT[j]`` of ``K``), so they
    equal SciPy's ``K.T @ B`` and ``K.T @ E5 / scale`` (``DOP853._estimate_error_norm``) up
    to the order of BLAS's sum.
    """
    wide_vectors()
    acc = 0.0
    a5 = 0.0
    a3 = 0.0
    for j in range(N_STAGES):
        if _USED[j]:
            kj = K[_SLOT[j], i]
            acc += kj * B[j]
            a5 += kj * E5[j]
            a3 += kj * E3[j]
    yn = y[i] + h * acc
    ynew[i] = yn
    sc = atol + max(abs(y[i]), abs(yn)) * rtol
    a5 /= sc
    a3 /= sc
    return a5 * a5, a3 * a3


def _combine_py(y, K, h, ynew, rtol, atol):
    """``y_new`` and the squared error sums ``(sum err5^2, sum err3^2)`` in one pass.

    Summed per chunk of :data:`RESUM` nodes, then over the chunks in order: the threaded
    twin sums the same chunks on its threads, so both give bitwise the same error norm and
    hence the same steps, whatever the number of threads.
    """
    wide_vectors()
    n = y.shape[0]
    e5 = 0.0
    e3 = 0.0
    for c in range((n + RESUM - 1) // RESUM):
        p5 = 0.0
        p3 = 0.0
        for i in range(c * RESUM, min(n, (c + 1) * RESUM)):
            a5, a3 = _combine_one(y, K, h, ynew, rtol, atol, i)
            p5 += a5
            p3 += a3
        e5 += p5
        e3 += p3
    return e5, e3


def _combine_par_py(y, K, h, ynew, rtol, atol):
    """:func:`_combine_py` on numba's threads (the same chunks, the same sums)."""
    wide_vectors()
    n = y.shape[0]
    nch = (n + RESUM - 1) // RESUM
    part = np.empty((nch, 2))
    for c in prange(nch):
        wide_vectors()  # the body is compiled as a function of its own
        p5 = 0.0
        p3 = 0.0
        for i in range(c * RESUM, min(n, (c + 1) * RESUM)):
            a5, a3 = _combine_one(y, K, h, ynew, rtol, atol, i)
            p5 += a5
            p3 += a3
        part[c, 0] = p5
        part[c, 1] = p3
    e5 = 0.0
    e3 = 0.0
    for c in range(nch):
        e5 += part[c, 0]
        e3 += part[c, 1]
    return e5, e3


@njit(cache=True, nogil=True, error_model="numpy")
def accept(y, ynew, K, s12):
    """``y = y_new``, ``K_0 = f(y_new)`` (FSAL; ``f(y_new)`` is in row ``s12``)."""
    wide_vectors()
    for i in range(y.shape[0]):
        y[i] = ynew[i]
        K[0, i] = K[s12, i]


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def accept_par(y, ynew, K, s12):
    """:func:`accept` on numba's threads."""
    wide_vectors()
    for i in prange(y.shape[0]):
        wide_vectors()  # the body is compiled as a function of its own
        y[i] = ynew[i]
        K[0, i] = K[s12, i]


@njit(cache=True, nogil=True, error_model="numpy")
def finite(x):
    """Whether every entry of ``x`` is finite."""
    wide_vectors()
    acc = 0.0
    for i in range(x.shape[0]):
        acc += x[i] * 0.0
    return acc == 0.0


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def finite_par(x):
    """:func:`finite` on numba's threads."""
    wide_vectors()
    acc = 0.0
    for i in prange(x.shape[0]):
        wide_vectors()  # the body is compiled as a function of its own
        acc += x[i] * 0.0
    return acc == 0.0


# ------------------------------------------------ entry points: one core or numba's threads
_JIT = dict(cache=True, nogil=True, error_model="numpy")

#: Row layouts of the stages ``K``.  ``full``: stage j in row j, 16 rows with the three
#: dense-output stages.  ``lean`` (no output inside a step): 9 rows, a stage's row reused
#: once the stage is no longer needed (zero-based: stage 1 only feeds stage 2, stage 2
#: stages 3-4, and stages 1-4 enter neither y_new nor the error estimates).  Stage 11 (the
#: 12th, the last reader of stages 3 and 4) is written over stage 4's row, which it reads
#: itself (the right-hand side reads a block's stage rows before it writes the block:
#: ``_numba._pass1_block``); on the steps of the stiffness test it keeps its argument
#: ``Y_12`` in stage 3's row.  Then stage 3's row holds y_new (the integrator passes
#: ``K[3]``, :data:`~twistkit.solve.kernels._layout.LEAN_YNEW_ROW`, as ``ynew``) and stage
#: 5's row, free once y_new and the error are formed, f(y_new).
FULL_SLOT = np.arange(N_EXT)
LEAN_SLOT = np.array([0, 1, 2, 3, 4, 1, 2, 5, 6, 7, 8, 4, 1])


def _row_table(slot, rows):
    """``A`` re-indexed by rows: ``T[s, slot[j]] = A[s, j]`` for the stages ``j < s``."""
    table = np.zeros((N_STAGES, rows))
    for st in range(N_STAGES):
        for j in range(st):
            if A[st, j] != 0.0:
                assert table[st, slot[j]] == 0.0  # two live stages never share a row
                table[st, slot[j]] = A[st, j]
    return table


def _check_rows(slot, ynew_row):
    """Assert that the row layout ``slot`` never overwrites a stage that is still needed.

    Stages are zero-based here.  Stage ``st`` (``N_STAGES``: f(y_new)) writes row
    ``slot[st]``; the stage held there before must be read by no later stage (it may be
    read by ``st`` itself), and, unless ``st`` comes after y_new and the error estimates,
    must not enter them.  Row ``ynew_row``, which receives ``Y_12`` while stage 11 is
    formed and y_new after it, must then hold a stage read by no later stage and entering
    neither y_new nor the errors; f(y_new) must spare y_new, stage 11 (the stiffness test)
    and ``K[0]`` (a rejected step starts again from it).
    """
    held = {int(slot[0]): 0}
    for st in range(1, N_STAGES + 1):
        r = int(slot[st])
        if r in held:
            j = held[r]
            assert all(A[s2, j] == 0.0 for s2 in range(st + 1, N_STAGES)), (st, j)
            assert st == N_STAGES or not _USED[j], (st, j)
        held[r] = st
        if st == N_STAGES - 1:  # Y_12, then y_new, go to ynew_row while stage 12 is formed
            assert ynew_row != r
            j = held[ynew_row]
            assert all(A[s2, j] == 0.0 for s2 in range(st + 1, N_STAGES)) and not _USED[j]
    assert int(slot[N_STAGES]) not in (0, ynew_row, int(slot[N_STAGES - 1]))


_LAYOUTS = {"full": dict(_AK=np.ascontiguousarray(A), _SLOT=FULL_SLOT, _EXTENDED=True,
                         _KEEP_Y12=False),
            "lean": dict(_AK=_row_table(LEAN_SLOT, LEAN_ROWS), _SLOT=LEAN_SLOT, _EXTENDED=False,
                         _KEEP_Y12=True)}
# a stage's row is free when it is overwritten: checked for the lean layout at import time
_check_rows(LEAN_SLOT, LEAN_YNEW_ROW)
assert LEAN_ROWS == int(LEAN_SLOT.max()) + 1

#: SciPy's initial step (:func:`_initial_step_py`), inlined into the advance functions.
_INLINE = dict(inline="always", nogil=True, error_model="numpy")
_first_serial = njit(**_INLINE)(specialise(_initial_step_py, "initial_step", _stage=stage_rhs))
_first_threaded = njit(**_INLINE)(specialise(_initial_step_py, "initial_step_par",
                                              _stage=stage_rhs_par))

_ENTRY: dict[str, Any] = {}
#: The serial step kernels (``_combine``, ``_accept``, ``_finite``) bound into each layout's
#: ``advance`` (:mod:`twistkit.solve.kernels.parts` compiles them on their own).
STEP_KERNELS: dict[str, dict[str, Any]] = {}
for _name, _lay in _LAYOUTS.items():
    _one = njit(**_JIT)(specialise(_combine_one_py, f"combine_one_{_name}", _SLOT=_lay["_SLOT"]))
    _ser = dict(_stage=stage_rhs, _accept=accept, _finite=finite, _first_step=_first_serial,
                _combine=njit(**_JIT)(specialise(_combine_py, f"combine_{_name}",
                                                  _combine_one=_one)))
    _thr = dict(_stage=stage_rhs_par, _accept=accept_par, _finite=finite_par,
                _first_step=_first_threaded,
                _combine=njit(parallel=True, **_JIT)(specialise(
                    _combine_par_py, f"combine_{_name}_par", _combine_one=_one)))
    STEP_KERNELS[_name] = {k: _ser[k] for k in ("_combine", "_accept", "_finite")}
    _sfx = "" if _name == "full" else "_lean"
    _ENTRY["advance" + _sfx] = njit(**_JIT)(specialise(_advance_py, "advance" + _sfx,
                                                         **_ser, **_lay))
    _ENTRY["advance" + _sfx + "_par"] = njit(**_JIT)(specialise(
        _advance_py, "advance" + _sfx + "_par", **_thr, **_lay))

#: Up to ``max_steps`` accepted steps (:func:`_advance_py`): full layout (dense output
#: possible) or lean layout (outputs only at step ends), on one core or numba's threads.
advance = _ENTRY["advance"]
advance_par = _ENTRY["advance_par"]
advance_lean = _ENTRY["advance_lean"]
advance_lean_par = _ENTRY["advance_lean_par"]
