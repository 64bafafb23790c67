"""Memory bandwidth of this machine, and the floor it puts under the ring's right-hand side.

Above the caches (n = 1e7: every row of 8 B per node is 80 MB) the compiled ring rhs
(:mod:`twistkit.solve.kernels._numba`) does little arithmetic per byte it moves, so its
time per node is bounded below by its traffic over the machine's bandwidth.  The traffic
per node and evaluation (:data:`RING_TRAFFIC`, bytes, one row of ``float64`` being 8 B):

pass 1
    reads the state ``y``; writes the local terms to ``out`` and ``cos u``, ``sin u`` to
    the two work rows ``cw, sw``;
pass 2
    reads ``cw, sw`` three times: at the window's leading edge ``i + p``, at its trailing
    edge ``i - p - 1`` (far apart: separate streams from memory) and at the node itself;
    adds the coupling to ``out`` (read, modify, write).

Three kernels measure the bandwidth each kind of access gets (:func:`bandwidth`): ``read``
(the sum of four rows read side by side, as pass 2 reads its streams), ``write`` (fill one
row; a write to memory also fetches its line first, which this figure includes) and
``update`` (``a += 1`` on one row).  The floor is

    ``t >= read / B_read + write / B_write + update / B_update``

per node (:func:`ring_floor_ns`), for one core and for all of numba's threads.  It is a
model, not a bound proved for every machine: the hardware may overlap the three kinds of
traffic better (or worse) than their separate kernels show.  It tells whether a target
in ns per node is within reach of this data movement on this machine.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numba import njit, prange

__all__ = ["RING_TRAFFIC", "bandwidth", "ring_floor_ns"]

#: Bytes per node and evaluation of the ring rhs above the caches, by kind of access
#: (module docstring): pass 1 reads ``y`` (8) and writes ``out, cw, sw`` (24); pass 2 reads
#: ``cw, sw`` at three places (48) and updates ``out`` (8).
RING_TRAFFIC = {"read": 56, "write": 24, "update": 8}


@njit(cache=True, nogil=True)
def _read4(a, b, c, d):
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    for i in range(a.shape[0]):
        s0 += a[i]
        s1 += b[i]
        s2 += c[i]
        s3 += d[i]
    return (s0 + s1) + (s2 + s3)


@njit(cache=True, nogil=True)
def _write(a, x):
    for i in range(a.shape[0]):
        a[i] = x


@njit(cache=True, nogil=True)
def _update(a):
    for i in range(a.shape[0]):
        a[i] += 1.0


@njit(cache=True, nogil=True, parallel=True)
def _read4_par(a, b, c, d, parts):
    n = a.shape[0]
    out = np.zeros(parts)
    for t in prange(parts):
        i0 = t * n // parts
        i1 = (t + 1) * n // parts
        out[t] = _read4(a[i0:i1], b[i0:i1], c[i0:i1], d[i0:i1])
    return out.sum()


@njit(cache=True, nogil=True, parallel=True)
def _write_par(a, x, parts):
    n = a.shape[0]
    for t in prange(parts):
        _write(a[t * n // parts:(t + 1) * n // parts], x)


@njit(cache=True, nogil=True, parallel=True)
def _update_par(a, parts):
    n = a.shape[0]
    for t in prange(parts):
        _update(a[t * n // parts:(t + 1) * n // parts])


def _best(fn, repeats: int) -> float:
    fn()  # compile / load, and touch the pages
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bandwidth(n: int = 10_000_000, threads: int = 1, repeats: int = 3) -> dict[str, Any]:
    """GB/s (1e9 bytes of the rows per second) of the three access kinds, best of ``repeats``.

    ``n`` nodes per row (rows of ``8 n`` bytes; 1e7 is far above this machine's caches);
    ``threads``: 1 (one core) or more (numba's threads, each on its share of the rows).

    Examples
    --------
    >>> bw = bandwidth(100_000, repeats=1)
    >>> sorted(bw), all(bw[k] > 0 for k in ("read", "write", "update"))
    (['n', 'read', 'threads', 'update', 'write'], True)
    """
    import numba

    rows = [np.ones(n) for _ in range(4)]
    saved = numba.get_num_threads()
    used = max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS))
    try:
        numba.set_num_threads(used)
        if used == 1:
            t_read = _best(lambda: _read4(*rows), repeats)
            t_write = _best(lambda: _write(rows[0], 2.0), repeats)
            t_update = _best(lambda: _update(rows[1]), repeats)
        else:
            t_read = _best(lambda: _read4_par(*rows, used), repeats)
            t_write = _best(lambda: _write_par(rows[0], 2.0, used), repeats)
            t_update = _best(lambda: _update_par(rows[1], used), repeats)
    finally:
        numba.set_num_threads(saved)
    gb = 8.0 * n / 1e9
    return {"n": n, "threads": used, "read": _gbps(4 * gb, t_read),
            "write": _gbps(gb, t_write), "update": _gbps(gb, t_update)}


def _gbps(gb: float, seconds: float) -> float:
    """``gb / seconds`` to four significant digits (never rounded to zero: a small row on a
    busy machine can take long enough that two decimals would give 0 GB/s).

    Examples
    --------
    >>> _gbps(8e-5, 0.02), _gbps(0.08, 0.004)
    (0.004, 20.0)
    """
    return float(f"{gb / seconds:.4g}")


def ring_floor_ns(bw: dict[str, Any], traffic: dict[str, int] | None = None) -> float:
    """ns per node of :data:`RING_TRAFFIC` (or ``traffic``) at the bandwidths ``bw``
    (:func:`bandwidth`; GB/s is bytes per ns).

    Examples
    --------
    >>> ring_floor_ns({"read": 14.0, "write": 8.0, "update": 8.0})
    8.0
    """
    tr = RING_TRAFFIC if traffic is None else traffic
    return round(sum(tr[k] / float(bw[k]) for k in ("read", "write", "update")), 3)
