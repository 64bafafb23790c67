"""Compiled (numba) kernels: the fused right-hand side of eq. (1) and its CL analogue.

Everything a stage of an explicit Runge-Kutta method needs is done in two passes over the
nodes, without temporaries of size ``n`` beyond two work rows ``cw, sw``:

pass 1 (block by block, :data:`BLOCK` nodes, L1-resident)
    ``v_i = y_i + h sum_j a_j K_j,i`` (the stage state, never stored), ``u_i = theta_i + v_i``,
    ``cw_i = cos u_i``, ``sw_i = sin u_i`` (SIMD-vectorised, in ``_sincos``),
    ``out_i = drift - b1 v_i - b3 v_i^3``, and the block sums of ``cw, sw``;
pass 2
    the coupling ``scale * Im(exp(-i (u_i - sigma)) S_i)`` with ``S_i = sum_j w_ij z_j``
    (real arithmetic on ``cos`` and ``sin`` separately) is added to ``out``.

For the ring (``kind = RING``) ``S_i`` is the window sum over the cyclic distance ``<= p``:
the window is summed from the block prefix sums at every multiple of :data:`RESUM` and
slid forward in between, ``S_{i+1} = S_i + z_{i+p+1} - z_{i-p}`` (:func:`_ring_couple`: the
differences in a vectorised loop, their running sum in four interleaved chains, the
coupling in a vectorised loop), so the rounding drift of the sliding sum is bounded by
``RESUM`` updates whatever ``n`` is.  ``COMPLETE`` uses the total sum, ``CIRCULANT`` a general
circulant row (O(n^2), used for the CL on small grids and for circulant
:class:`~twistkit.graphs.DenseCoupling`), ``DENSE`` a full matrix (O(n^2)).

Two entry points per operation: :func:`stage_rhs` / :func:`rhs_into` run on one core;
:func:`stage_rhs_par` / :func:`rhs_into_par` (``parallel=True``) spread the blocks of pass 1
and the :data:`RESUM`-aligned chunks of pass 2 over numba's threads.  Both do the same
arithmetic in the same order, so their results are bitwise equal;
:func:`twistkit.solve.kernels.use_parallel` says which one a run of ``n`` unknowns takes.

Parameters travel in three arrays so every kernel has one signature (one compilation,
cached on disk by ``cache=True``): ``ipar = [kind, p, n]``, ``fpar = [scale, drift, b1,
b3, cos sigma, sin sigma]``, ``theta`` (the target's phase offsets) and ``w`` (circulant
row, flattened dense matrix, or empty).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from twistkit.solve.kernels._cache import drop_stale_indexes
from twistkit.solve.kernels._codegen import FASTMATH, wide_vectors
from twistkit.solve.kernels._layout import (  # noqa: F401
    BLOCK,
    DIFF_RUN,
    RESUM,
    SEG,
    par_run,
    work_len,
)
from twistkit.solve.kernels._sincos import SINCOS_FAST_MAX, sincos_inrange, sincos_libm

# the kernels freeze the constants of these files: a cache older than any of them is stale
drop_stale_indexes(__file__, ("_layout.py", "_codegen.py", "_sincos.py"))

#: :func:`~twistkit.solve.kernels._layout.par_run` compiled (one formula, used in the kernels)
_par_run = njit(cache=True, nogil=True)(par_run)


RING = 0
COMPLETE = 1
CIRCULANT = 2
DENSE = 3


@njit(cache=True, nogil=True, error_model="numpy")
def _window(x, y, bx, by, i, p, n):
    """Cyclic window sums ``sum_{|d| <= p} x_{(i + d) mod n}`` (and of ``y``) from the block
    prefix sums ``bx, by``: ``P(hi) - P(lo)`` with ``P(m) = bx[m // BLOCK] + (the partial
    block below m)``, wrapped around the ring as ``P(n) - P(lo) + P(hi)``.

    Each partial block is summed in order (one chain per row and prefix, the bits of three
    separate sums); the six chains run in one loop, so their additions overlap instead of
    each waiting for the latency of the one before.
    """
    wide_vectors()
    lo = i - p
    hi = i + p + 1
    wrap = lo < 0 or hi > n
    if lo < 0:
        m1, m2, m3 = n, lo + n, hi
    elif hi > n:
        m1, m2, m3 = n, lo, hi - n
    else:
        m1, m2, m3 = hi, lo, 0
    b1 = m1 // BLOCK
    b2 = m2 // BLOCK
    b3 = m3 // BLOCK
    o1 = b1 * BLOCK
    o2 = b2 * BLOCK
    o3 = b3 * BLOCK
    l1 = m1 - o1
    l2 = m2 - o2
    l3 = m3 - o3 if wrap else 0
    x1 = bx[b1]
    y1 = by[b1]
    x2 = bx[b2]
    y2 = by[b2]
    x3 = bx[b3]
    y3 = by[b3]
    for k in range(max(l1, l2, l3)):
        if k < l1:
            x1 += x[o1 + k]
            y1 += y[o1 + k]
        if k < l2:
            x2 += x[o2 + k]
            y2 += y[o2 + k]
        if k < l3:
            x3 += x[o3 + k]
            y3 += y[o3 + k]
    if wrap:
        return x1 - x2 + x3, y1 - y2 + y3
    return x1 - x2, y1 - y2



#: ``1, 2, ..., BLOCK`` (a compile-time constant): node numbers within a block, from which
#: pass 1 generates the q-twisted target's offsets.
_BASE = np.arange(1.0, BLOCK + 1.0)


@njit(cache=True, nogil=True, error_model="numpy", fastmath=FASTMATH)
def _pass1_block(b, fpar, theta, y, K, a, ns, h, out, cw, sw, bc, bs, keep):
    """Pass 1 on block ``b``: stage state, phases, local terms, cos/sin; block sums into
    ``bc[b + 1], bs[b + 1]`` (not yet accumulated).

    Every read of the stage rows ``K`` (and of ``y``) in the block comes before the block's
    first write to ``out`` or ``keep``: the stage sum is accumulated in ``cw``'s block, and
    the range of the phases is tested as they are formed, so the libm fallback needs no
    second read.  Hence ``out`` (and ``keep``) may be rows of ``K`` that this stage reads,
    which the lean layout uses for stage 12 (``_dop853.LEAN_SLOT``).  ``keep``: a row of
    length ``n`` that receives the stage's argument ``y + h sum_j a_j K_j``, or any shorter
    row for none.
    """
    wide_vectors()
    n = y.shape[0]
    drift = fpar[1]
    b1 = fpar[2]
    b3 = fpar[3]
    i0 = b * BLOCK
    i1 = min(n, i0 + BLOCK)
    m = i1 - i0
    # slices: indices from 0 need no wrap-around test, so the loops vectorise
    ob = out[i0:i1]
    yb = y[i0:i1]
    cb = cw[i0:i1]
    # the q-twisted target ([2 pi q]): theta_i = ((i + 1) 2 pi q) / n generated as the
    # models compute it (the same two roundings), in the loop that uses it
    gen = theta.shape[0] != n
    tw = theta[0]
    nf = float(n)
    f0 = float(i0)
    tb = theta[i0:i1] if not gen else theta[0:1]
    ok = True
    if ns > 0:
        first = True
        for j in range(ns):
            aj = a[j]
            if aj == 0.0:  # DOP853's tableau has many zeros: skip the row entirely
                continue
            kb = K[j, i0:i1]
            if first:
                for i in range(m):
                    cb[i] = kb[i] * aj
                first = False
            else:
                for i in range(m):
                    cb[i] += kb[i] * aj
        if first:
            for i in range(m):
                cb[i] = 0.0
        if keep.shape[0] == n:
            kp = keep[i0:i1]
            for i in range(m):
                kp[i] = yb[i] + cb[i] * h
        if gen:
            for i in range(m):
                v = yb[i] + cb[i] * h
                ph = (_BASE[i] + f0) * tw / nf + v
                ok &= abs(ph) <= SINCOS_FAST_MAX
                cb[i] = ph
                ob[i] = drift - b1 * v - b3 * v * v * v
        else:
            for i in range(m):
                v = yb[i] + cb[i] * h
                ph = tb[i] + v
                ok &= abs(ph) <= SINCOS_FAST_MAX
                cb[i] = ph
                ob[i] = drift - b1 * v - b3 * v * v * v
    elif gen:
        for i in range(m):
            v = yb[i]
            ph = (_BASE[i] + f0) * tw / nf + v
            ok &= abs(ph) <= SINCOS_FAST_MAX
            cb[i] = ph
            ob[i] = drift - b1 * v - b3 * v * v * v
    else:
        for i in range(m):
            v = yb[i]
            ph = tb[i] + v
            ok &= abs(ph) <= SINCOS_FAST_MAX
            cb[i] = ph
            ob[i] = drift - b1 * v - b3 * v * v * v
    if ok:
        sincos_inrange(cw, sw, i0, i1)
    else:  # huge or non-finite phases: libm (cw's block holds the phases)
        sincos_libm(cw, sw, i0, i1)
    sb = sw[i0:i1]
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    t0 = 0.0
    t1 = 0.0
    t2 = 0.0
    t3 = 0.0
    m4 = m - m % 4
    for i in range(0, m4, 4):
        s0 += cb[i]
        s1 += cb[i + 1]
        s2 += cb[i + 2]
        s3 += cb[i + 3]
        t0 += sb[i]
        t1 += sb[i + 1]
        t2 += sb[i + 2]
        t3 += sb[i + 3]
    for i in range(m4, m):
        s0 += cb[i]
        t0 += sb[i]
    bc[b + 1] = (s0 + s1) + (s2 + s3)
    bs[b + 1] = (t0 + t1) + (t2 + t3)


@njit(cache=True, nogil=True, error_model="numpy")
def _accumulate_blocks(bc, bs, nb):
    """Turn the block sums ``bc[1:nb+1]`` into prefix sums (``bc[0] = 0``)."""
    wide_vectors()
    bc[0] = 0.0
    bs[0] = 0.0
    accc = 0.0
    accs = 0.0
    for b in range(nb):
        accc += bc[b + 1]
        accs += bs[b + 1]
        bc[b + 1] = accc
        bs[b + 1] = accs


@njit(cache=True, nogil=True, error_model="numpy")
def _diff(x, buf, a, b, s0, on, oo):
    """``buf[i - s0] = x[i + on] - x[i + oo]`` for ``a <= i < b`` (contiguous, vectorised)."""
    wide_vectors()
    d = buf[a - s0:b - s0]
    xn = x[a + on:b + on]
    xo = x[a + oo:b + oo]
    for i in range(b - a):
        d[i] = xn[i] - xo[i]


@njit(cache=True, nogil=True, error_model="numpy")
def _window_diffs(x, buf, a, b, s0, p, n):
    """``buf[i - s0] = x_{(i+p) mod n} - x_{(i-p-1) mod n}`` for ``a <= i < b`` (``2p < n``)."""
    wide_vectors()
    lo = min(b, p + 1)
    if a < lo:
        _diff(x, buf, a, lo, s0, p, n - p - 1)
    mid0 = max(a, p + 1)
    mid1 = min(b, n - p)
    if mid0 < mid1:
        _diff(x, buf, mid0, mid1, s0, p, -p - 1)
    hi = max(a, n - p)
    if hi < b:
        _diff(x, buf, hi, b, s0, p - n, -p - 1)


@njit(cache=True, nogil=True, error_model="numpy")
def _scan(bx, by, L):
    """In-place running sums ``bx[j] = bx[0] + ... + bx[j]`` (and of ``by``) for ``j < L``.

    Eight interleaved chains (the quarters of both rows; each quarter starts from the total
    of those before it), so the loop is limited by throughput, not by the latency of one
    chain of additions.
    """
    wide_vectors()
    q = L // 4
    if q < 16:
        ax = 0.0
        ay = 0.0
        for j in range(L):
            ax += bx[j]
            bx[j] = ax
            ay += by[j]
            by[j] = ay
        return
    x0 = bx[0:q]
    x1 = bx[q:2 * q]
    x2 = bx[2 * q:3 * q]
    x3 = bx[3 * q:L]
    y0 = by[0:q]
    y1 = by[q:2 * q]
    y2 = by[2 * q:3 * q]
    y3 = by[3 * q:L]
    tx0 = 0.0
    tx1 = 0.0
    tx2 = 0.0
    ty0 = 0.0
    ty1 = 0.0
    ty2 = 0.0
    for j in range(q):
        tx0 += x0[j]
        tx1 += x1[j]
        tx2 += x2[j]
        ty0 += y0[j]
        ty1 += y1[j]
        ty2 += y2[j]
    ax0 = 0.0
    ax1 = tx0
    ax2 = ax1 + tx1
    ax3 = ax2 + tx2
    ay0 = 0.0
    ay1 = ty0
    ay2 = ay1 + ty1
    ay3 = ay2 + ty2
    for j in range(q):
        ax0 += x0[j]
        x0[j] = ax0
        ax1 += x1[j]
        x1[j] = ax1
        ax2 += x2[j]
        x2[j] = ax2
        ax3 += x3[j]
        x3[j] = ax3
        ay0 += y0[j]
        y0[j] = ay0
        ay1 += y1[j]
        y1[j] = ay1
        ay2 += y2[j]
        y2[j] = ay2
        ay3 += y3[j]
        y3[j] = ay3
    for j in range(q, L - 3 * q):
        ax3 += x3[j]
        x3[j] = ax3
        ay3 += y3[j]
        y3[j] = ay3


@njit(cache=True, nogil=True, error_model="numpy", fastmath=FASTMATH)
def _ring_couple(fpar, p, n, cw, sw, bc, bs, out, i0, i1, bufc, bufs):
    """Pass 2 of the ring for nodes ``i0 <= i < i1``; ``i0`` is a multiple of :data:`RESUM`.

    ``bufc, bufs`` are scratch rows of length ``L >= SEG``.  The window differences are
    formed over runs of ``L`` nodes (rounded down to a multiple of :data:`SEG`): long runs
    of the four far-apart streams (``z_{i+p+1}``, ``z_{i-p}``) let the hardware prefetchers
    keep up.  The running sums and the coupling then go piece by piece, :data:`SEG` nodes at a time,
    exactly as with runs of ``SEG``: the result does not depend on ``L``.
    """
    wide_vectors()
    scale = fpar[0]
    cs = fpar[4]
    ss = fpar[5]
    run = max(SEG, min(bufc.shape[0], bufs.shape[0]) // SEG * SEG)
    x = 0.0
    yy = 0.0
    for d0 in range(i0, i1, run):
        d1 = min(i1, d0 + run)
        _window_diffs(cw, bufc, d0, d1, d0, p, n)
        _window_diffs(sw, bufs, d0, d1, d0, p, n)
        for s0 in range(d0, d1, SEG):
            s1 = min(d1, s0 + SEG)
            L = s1 - s0
            bx = bufc[s0 - d0:s1 - d0]
            by = bufs[s0 - d0:s1 - d0]
            if s0 % RESUM == 0:
                bx[0], by[0] = _window(cw, sw, bc, bs, s0, p, n)
            else:
                bx[0] += x
                by[0] += yy
            _scan(bx, by, L)
            cb = cw[s0:s1]
            sb = sw[s0:s1]
            ob = out[s0:s1]
            for j in range(L):
                c = cb[j]
                s = sb[j]
                X = bx[j]
                Y = by[j]
                ob[j] += scale * ((c * Y - s * X) * cs + (c * X + s * Y) * ss)
            x = bx[L - 1]
            yy = by[L - 1]


@njit(cache=True, nogil=True, error_model="numpy", fastmath=FASTMATH)
def _total_couple(fpar, x, yy, cw, sw, out, i0, i1):
    """Pass 2 of the complete graph: ``S_i = sum_j z_j = x + i yy``."""
    wide_vectors()
    scale = fpar[0]
    cs = fpar[4]
    ss = fpar[5]
    cb = cw[i0:i1]
    sb = sw[i0:i1]
    ob = out[i0:i1]
    for i in range(i1 - i0):
        c = cb[i]
        s = sb[i]
        ob[i] += scale * ((c * yy - s * x) * cs + (c * x + s * yy) * ss)


@njit(cache=True, nogil=True, error_model="numpy")
def _quadratic_couple(kind, fpar, w, cw, sw, out):
    """Pass 2 of a circulant row (``kind = CIRCULANT``) or a dense matrix (O(n^2))."""
    wide_vectors()
    n = cw.shape[0]
    scale = fpar[0]
    cs = fpar[4]
    ss = fpar[5]
    if kind == CIRCULANT:
        # S_i = sum_d w_d z_{(i + d) mod n}
        for i in range(n):
            x = 0.0
            yy = 0.0
            for d in range(n - i):
                x += w[d] * cw[i + d]
                yy += w[d] * sw[i + d]
            for d in range(n - i, n):
                x += w[d] * cw[i + d - n]
                yy += w[d] * sw[i + d - n]
            c = cw[i]
            s = sw[i]
            out[i] += scale * ((c * yy - s * x) * cs + (c * x + s * yy) * ss)
    else:  # DENSE, row-major n x n
        for i in range(n):
            x = 0.0
            yy = 0.0
            for j in range(n):
                wij = w[i * n + j]
                x += wij * cw[j]
                yy += wij * sw[j]
            c = cw[i]
            s = sw[i]
            out[i] += scale * ((c * yy - s * x) * cs + (c * x + s * yy) * ss)


@njit(cache=True, nogil=True, error_model="numpy")
def _pass2(ipar, fpar, w, n, nb, cw, sw, bc, bs, out):
    """Pass 2 of :func:`stage_rhs` on one core: the block sums of pass 1 made prefix sums,
    then the coupling of ``ipar[0]``'s kind added to ``out``.

    A function of its own, with arguments a call from Python types as :func:`stage_rhs`'s
    call does, so that another process can compile it (into numba's cache) while this one
    compiles pass 1 (:mod:`twistkit.solve.kernels.parts`).
    """
    wide_vectors()
    kind = ipar[0]
    p = ipar[1]
    _accumulate_blocks(bc, bs, nb)
    if kind == RING:
        off = nb + 1
        if bc.shape[0] >= off + SEG and bs.shape[0] >= off + SEG:
            _ring_couple(fpar, p, n, cw, sw, bc, bs, out, 0, n, bc[off:off + DIFF_RUN],
                         bs[off:off + DIFF_RUN])
        else:  # work rows without the scratch (not from work_len): a scratch of our own
            buf = np.empty((2, SEG))
            _ring_couple(fpar, p, n, cw, sw, bc, bs, out, 0, n, buf[0], buf[1])
    elif kind == COMPLETE:
        _total_couple(fpar, bc[nb], bs[nb], cw, sw, out, 0, n)
    else:
        _quadratic_couple(kind, fpar, w, cw, sw, out)


@njit(cache=True, nogil=True, error_model="numpy")
def stage_rhs(ipar, fpar, theta, w, y, K, a, ns, h, out, cw, sw, bc, bs, keep):
    """``out = f(y + h sum_{j < ns} a_j K_j)`` for the deviation equation (fused, one core).

    ``ns = 0`` evaluates ``f(y)``.  ``bc, bs`` are work rows of length
    :func:`work_len` ``(n)``.  ``out`` may be a row of ``K`` that the stage reads (see
    :func:`_pass1_block`); a ``keep`` of length ``n`` receives the stage's argument
    ``y + h sum_j a_j K_j`` (pass an empty row otherwise).
    """
    wide_vectors()
    n = y.shape[0]
    nb = (n + BLOCK - 1) // BLOCK
    for b in range(nb):
        _pass1_block(b, fpar, theta, y, K, a, ns, h, out, cw, sw, bc, bs, keep)
    _pass2(ipar, fpar, w, n, nb, cw, sw, bc, bs, out)


#: The serial stage's parts by name, for :mod:`twistkit.solve.kernels.parts` (which compiles
#: them on their own): pass 1 of one block, pass 2, and pass 2's circulant/dense coupling.
PASS_KERNELS = {"pass1": _pass1_block, "pass2": _pass2, "quadratic": _quadratic_couple}


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def stage_rhs_par(ipar, fpar, theta, w, y, K, a, ns, h, out, cw, sw, bc, bs, keep):
    """:func:`stage_rhs` on numba's threads (same arithmetic, bitwise the same result)."""
    wide_vectors()
    kind = ipar[0]
    p = ipar[1]
    n = y.shape[0]
    nb = (n + BLOCK - 1) // BLOCK
    for b in prange(nb):
        wide_vectors()  # the body is compiled as a function of its own
        _pass1_block(b, fpar, theta, y, K, a, ns, h, out, cw, sw, bc, bs, keep)
    _accumulate_blocks(bc, bs, nb)
    nch = (n + RESUM - 1) // RESUM
    if kind == RING:
        # chunks of par_run(n) nodes (multiples of RESUM: the same sums as one core)
        run = _par_run(n)
        for c in prange((n + run - 1) // run):
            wide_vectors()  # the body is compiled as a function of its own
            buf = np.empty((2, run))
            _ring_couple(fpar, p, n, cw, sw, bc, bs, out, c * run, min(n, (c + 1) * run),
                         buf[0], buf[1])
    elif kind == COMPLETE:
        x = bc[nb]
        yy = bs[nb]
        for c in prange(nch):
            wide_vectors()  # the body is compiled as a function of its own
            _total_couple(fpar, x, yy, cw, sw, out, c * RESUM, min(n, (c + 1) * RESUM))
    else:
        _quadratic_couple(kind, fpar, w, cw, sw, out)


#: Stage coefficients of an evaluation at the state itself, read-only as the rows of
#: DOP853's tableau are (one compiled signature of :func:`stage_rhs` serves both; pass it
#: with ``ns = 0`` and any 2-d row as ``K`` when calling :func:`stage_rhs` from Python).
NO_STAGES = np.zeros(1)
NO_STAGES.setflags(write=False)
_NO_A = NO_STAGES


@njit(cache=True, nogil=True, error_model="numpy")
def rhs_into(ipar, fpar, theta, w, v, out, cw, sw, bc, bs):
    """``out = f(v)``: the right-hand side at one state (one core)."""
    wide_vectors()
    # K: any writable 2-d row; ns: an int64 that is not a compile-time literal
    stage_rhs(ipar, fpar, theta, w, v, out.reshape((1, out.shape[0])), _NO_A, np.int64(0),
              0.0, out, cw, sw, bc, bs, out[:0])


@njit(cache=True, nogil=True, error_model="numpy")
def rhs_into_par(ipar, fpar, theta, w, v, out, cw, sw, bc, bs):
    """``out = f(v)`` on numba's threads (:func:`stage_rhs_par`)."""
    wide_vectors()
    stage_rhs_par(ipar, fpar, theta, w, v, out.reshape((1, out.shape[0])), _NO_A,
                  np.int64(0), 0.0, out, cw, sw, bc, bs, out[:0])


# ---------------------------------------------------------------- continuum (FFT path)
@njit(cache=True, nogil=True, error_model="numpy")
def cl_exp(theta, v, z):
    """``z = exp(i (theta + v))``."""
    wide_vectors()
    for i in range(v.shape[0]):
        u = theta[i] + v[i]
        z[i] = complex(math.cos(u), math.sin(u))


@njit(cache=True, nogil=True, error_model="numpy")
def cl_finish(fpar, v, z, conv, out):
    """``out = drift - b1 v - b3 v^3 + scale Im(conj(z) conv exp(i sigma))``."""
    wide_vectors()
    scale = fpar[0]
    drift = fpar[1]
    b1 = fpar[2]
    b3 = fpar[3]
    cs = fpar[4]
    ss = fpar[5]
    for i in range(v.shape[0]):
        c = z[i].real
        s = z[i].imag
        x = conv[i].real
        yy = conv[i].imag
        vi = v[i]
        out[i] = scale * ((c * yy - s * x) * cs + (c * x + s * yy) * ss) + drift - b1 * vi - (
            b3 * vi * vi * vi
        )
