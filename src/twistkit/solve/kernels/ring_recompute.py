"""The ring rhs without the ``cos``/``sin`` rows: the phases' ``cos``/``sin`` recomputed at
the window's edges (the design :mod:`twistkit.bench.floor` weighs against the stored rows;
the integrators use the stored design, the faster of the two where measured).

The compiled ring rhs (:func:`twistkit.solve.kernels._numba.stage_rhs`) stores ``cos u`` and
``sin u`` of every node in pass 1 and reads them three times in pass 2 (88 bytes per node
above the caches, :data:`twistkit.bench.bandwidth.RING_TRAFFIC`).  Here nothing of size
``n`` is stored but the output:

pass 1
    reads ``y`` and keeps only the block sums of ``cos u``, ``sin u`` (their prefix sums give
    the window sum wherever the sliding sum restarts);
pass 2
    piece by piece (:data:`~twistkit.solve.kernels._layout.SEG` nodes, L1-resident), forms the
    phases at the window's leading edge ``i + p``, its trailing edge ``i - p - 1`` and the
    node ``i`` from ``y`` and the target, takes their ``cos``/``sin`` again, slides the
    window sum and writes ``out`` once (local terms and coupling together).

Traffic: ``y`` read four times and ``out`` written once, :data:`RECOMPUTE_TRAFFIC` (40 bytes
per node, against 88); arithmetic: four ``cos``/``sin`` per node instead of one, and the
partial blocks of each restart.  :func:`ring_rhs_recompute` (one core) and
:func:`ring_rhs_recompute_par` (numba's threads, the :data:`RESUM`-aligned chunks) give the
same result as the stored design up to rounding (the same sums in the same order, the
``cos``/``sin`` of the same routine).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from twistkit.solve.kernels._codegen import FASTMATH, wide_vectors
from twistkit.solve.kernels._layout import BLOCK, RESUM, SEG
from twistkit.solve.kernels._sincos import sincos_libm, sincos_range

__all__ = ["RECOMPUTE_TRAFFIC", "ring_rhs_recompute", "ring_rhs_recompute_par"]

#: Bytes per node and evaluation above the caches: ``y`` read by pass 1 and at three places
#: by pass 2 (32), ``out`` written once (8; a write also fetches its line).
RECOMPUTE_TRAFFIC = {"read": 32, "write": 8, "update": 0}


@njit(cache=True, nogil=True, error_model="numpy", fastmath=FASTMATH)
def _sc_run(theta, y, j0, m, c, s, k0):
    """``c[k0 + k], s[k0 + k] = cos, sin(theta_j + y_j)`` for ``j = j0 .. j0 + m - 1``
    (contiguous, no wrap; the generated q-twisted target when ``theta`` has one entry)."""
    wide_vectors()
    n = y.shape[0]
    cb = c[k0:k0 + m]
    yb = y[j0:j0 + m]
    if theta.shape[0] != n:
        tw = theta[0]
        nf = float(n)
        f0 = float(j0) + 1.0
        for k in range(m):
            cb[k] = (float(k) + f0) * tw / nf + yb[k]
    else:
        tb = theta[j0:j0 + m]
        for k in range(m):
            cb[k] = tb[k] + yb[k]
    if not sincos_range(c, s, k0, k0 + m):
        if theta.shape[0] != n:
            for k in range(m):
                cb[k] = (float(k) + float(j0) + 1.0) * theta[0] / float(n) + yb[k]
        else:
            for k in range(m):
                cb[k] = theta[j0 + k] + yb[k]
        sincos_libm(c, s, k0, k0 + m)


@njit(cache=True, nogil=True, error_model="numpy")
def _sc_cyclic(theta, y, j0, m, c, s):
    """:func:`_sc_run` for ``j = (j0 + k) mod n``, ``k < m`` (``0 <= j0 < n``, ``m <= n``)."""
    n = y.shape[0]
    first = min(m, n - j0)
    _sc_run(theta, y, j0, first, c, s, 0)
    if first < m:
        _sc_run(theta, y, 0, m - first, c, s, first)


@njit(cache=True, nogil=True, error_model="numpy")
def _block_sums(theta, y, bc, bs, b0, b1, c, s):
    """``bc[b + 1], bs[b + 1]`` = sums of ``cos u, sin u`` over block ``b`` (``b0 <= b < b1``),
    in the order of the stored design's pass 1 (four chains)."""
    wide_vectors()
    n = y.shape[0]
    for b in range(b0, b1):
        i0 = b * BLOCK
        m = min(n, i0 + BLOCK) - i0
        _sc_run(theta, y, i0, m, c, s, 0)
        s0 = s1 = s2 = s3 = 0.0
        t0 = t1 = t2 = t3 = 0.0
        m4 = m - m % 4
        for i in range(0, m4, 4):
            s0 += c[i]
            s1 += c[i + 1]
            s2 += c[i + 2]
            s3 += c[i + 3]
            t0 += s[i]
            t1 += s[i + 1]
            t2 += s[i + 2]
            t3 += s[i + 3]
        for i in range(m4, m):
            s0 += c[i]
            t0 += s[i]
        bc[b + 1] = (s0 + s1) + (s2 + s3)
        bs[b + 1] = (t0 + t1) + (t2 + t3)


@njit(cache=True, nogil=True, error_model="numpy")
def _prefix(theta, y, bc, bs, m, c, s):
    """``sum_{j < m} (cos u_j, sin u_j)``: the block prefix sum and the partial block."""
    b = m // BLOCK
    o = b * BLOCK
    x = bc[b]
    yy = bs[b]
    if m > o:
        _sc_run(theta, y, o, m - o, c, s, 0)
        for k in range(m - o):
            x += c[k]
            yy += s[k]
    return x, yy


@njit(cache=True, nogil=True, error_model="numpy")
def _window_at(theta, y, bc, bs, i, p, c, s):
    """Cyclic window sum ``sum_{|d| <= p} z_{(i + d) mod n}`` from the prefix sums."""
    n = y.shape[0]
    lo = i - p
    hi = i + p + 1
    xh, yh = _prefix(theta, y, bc, bs, min(hi, n), c, s)
    if lo < 0:
        xn, yn = _prefix(theta, y, bc, bs, n, c, s)
        xl, yl = _prefix(theta, y, bc, bs, lo + n, c, s)
        return xh + xn - xl, yh + yn - yl
    xl, yl = _prefix(theta, y, bc, bs, lo, c, s)
    if hi > n:
        xw, yw = _prefix(theta, y, bc, bs, hi - n, c, s)
        return xh - xl + xw, yh - yl + yw
    return xh - xl, yh - yl


@njit(cache=True, nogil=True, error_model="numpy", fastmath=FASTMATH)
def _couple_range(ipar, fpar, theta, y, bc, bs, out, i0, i1, buf):
    """Pass 2 for ``i0 <= i < i1`` (``i0`` a multiple of :data:`RESUM`); ``buf`` is a
    ``(6, SEG)`` scratch."""
    wide_vectors()
    n = y.shape[0]
    p = ipar[1]
    scale, drift, b1, b3, cs, ss = fpar[0], fpar[1], fpar[2], fpar[3], fpar[4], fpar[5]
    cl, sl, ct, st, co, so = buf[0], buf[1], buf[2], buf[3], buf[4], buf[5]
    x = 0.0
    yy = 0.0
    for s0 in range(i0, i1, SEG):
        L = min(i1, s0 + SEG) - s0
        _sc_cyclic(theta, y, (s0 + p) % n, L, cl, sl)
        _sc_cyclic(theta, y, (s0 - p - 1) % n, L, ct, st)
        for k in range(L):
            cl[k] -= ct[k]
            sl[k] -= st[k]
        if s0 % RESUM == 0:
            cl[0], sl[0] = _window_at(theta, y, bc, bs, s0, p, ct, st)
        else:
            cl[0] += x
            sl[0] += yy
        ax = 0.0
        ay = 0.0
        for k in range(L):
            ax += cl[k]
            cl[k] = ax
            ay += sl[k]
            sl[k] = ay
        x = cl[L - 1]
        yy = sl[L - 1]
        _sc_run(theta, y, s0, L, co, so, 0)
        ob = out[s0:s0 + L]
        yb = y[s0:s0 + L]
        for k in range(L):
            v = yb[k]
            c = co[k]
            s = so[k]
            X = cl[k]
            Y = sl[k]
            ob[k] = (drift - b1 * v - b3 * v * v * v
                     + scale * ((c * Y - s * X) * cs + (c * X + s * Y) * ss))


@njit(cache=True, nogil=True, error_model="numpy")
def _prefix_blocks(bc, bs, nb):
    bc[0] = 0.0
    bs[0] = 0.0
    for b in range(nb):
        bc[b + 1] += bc[b]
        bs[b + 1] += bs[b]


@njit(cache=True, nogil=True, error_model="numpy")
def ring_rhs_recompute(ipar, fpar, theta, y, out, bc, bs):
    """``out = f(y)`` for the ring (``ipar[0] = 0``) on one core; ``bc, bs`` of length at
    least ``n // BLOCK + 2``.

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> prob = tk.KuramotoProblem(tk.Params(n=5000, q=2, kappa=0.4, b1=0.5))
    >>> ipar, fpar, theta, w = prob.kernel_spec().args()
    >>> v = 0.1 * np.random.default_rng(0).standard_normal(5000)
    >>> out, bc = np.empty(5000), np.empty(5000 // 256 + 2)
    >>> ring_rhs_recompute(ipar, fpar, theta, v, out, bc, bc.copy())
    >>> bool(np.allclose(out, prob.rhs(0.0, v), rtol=0, atol=1e-12))
    True
    """
    n = y.shape[0]
    nb = (n + BLOCK - 1) // BLOCK
    buf = np.empty((6, SEG))
    _block_sums(theta, y, bc, bs, 0, nb, buf[0], buf[1])
    _prefix_blocks(bc, bs, nb)
    _couple_range(ipar, fpar, theta, y, bc, bs, out, 0, n, buf)


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def ring_rhs_recompute_par(ipar, fpar, theta, y, out, bc, bs):
    """:func:`ring_rhs_recompute` on numba's threads (blocks, then :data:`RESUM` chunks)."""
    n = y.shape[0]
    nb = (n + BLOCK - 1) // BLOCK
    per = 64
    for t in prange((nb + per - 1) // per):
        buf = np.empty((2, BLOCK))
        _block_sums(theta, y, bc, bs, t * per, min(nb, (t + 1) * per), buf[0], buf[1])
    _prefix_blocks(bc, bs, nb)
    for c in prange((n + RESUM - 1) // RESUM):
        buf = np.empty((6, SEG))
        _couple_range(ipar, fpar, theta, y, bc, bs, out, c * RESUM, min(n, (c + 1) * RESUM),
                      buf)
