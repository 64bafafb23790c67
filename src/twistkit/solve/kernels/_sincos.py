"""The kernels' sin/cos: fdlibm's reduction and polynomials in a loop LLVM vectorises.

Pass 1 of the right-hand side (:mod:`twistkit.solve.kernels._numba`) computes ``cos`` and
``sin`` of every phase with :data:`sincos_inrange` (range already checked) or
:data:`sincos_range` (checks the range and reports it), falling back to libm
(:func:`sincos_libm`) for huge or non-finite phases.  :func:`sincos` is the whole routine
from Python (for tests).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from twistkit.solve.kernels._cache import drop_stale_indexes
from twistkit.solve.kernels._codegen import FASTMATH, specialise, wide_vectors
from twistkit.solve.kernels._layout import BLOCK

# the kernels freeze _layout's constants: a cache older than these files is stale
drop_stale_indexes(__file__, ("_layout.py", "_codegen.py"))

__all__ = ["SINCOS_FAST_MAX", "SINCOS_ULP", "sincos_range", "sincos_inrange", "sincos_libm",
           "sincos"]

# fdlibm's Cody-Waite split of pi/2 (pio2_1, pio2_2, pio2_3 and the tail pio2_3t of
# e_rem_pio2.c) and its minimax polynomials (k_sin.c, k_cos.c)
_TWO_OVER_PI = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
_PIO2_3T = 8.47842766036889956997e-32
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
#: Above this |u| the kernel falls back to libm's sin/cos (``k pi/2`` with ``|k| < 2**20``
#: keeps the products ``k * pio2_1``, ``k * pio2_2`` exact).
SINCOS_FAST_MAX = 1.0e5
#: Largest difference from NumPy's (correctly rounded in practice) ``np.cos``/``np.sin``, in
#: units of the last place of NumPy's value, that ``tests/test_kernels_fast.py`` allows.
SINCOS_ULP = 2


#: Whether the sin/cos loop tests the range (a compile-time constant, bound per compiled
#: copy by :func:`_bind_check`).
_CHECK = True


def _sincos_py(cw, sw, i0, i1):
    """``cw[i], sw[i] = cos(cw[i]), sin(cw[i])`` for ``i0 <= i < i1``; False if out of range.

    fdlibm's ``__ieee754_rem_pio2`` medium-size reduction ``r = u - k pi/2`` with ``pi/2`` in
    four parts (``r`` is then accurate to about ``2**-100 |k|`` absolutely, which keeps the
    relative error small even next to the zeros of sin/cos) and the ``__kernel_sin`` /
    ``__kernel_cos`` polynomials on ``|r| <= pi/4`` (absolute error below ``2**-58``), the
    quadrant ``k mod 4`` applied by selects, no branches: LLVM vectorises the loop (AVX-512
    or AVX2 with FMA on x86-64).  The result differs from NumPy by at most
    :data:`SINCOS_ULP` units in the last place (tested).  Valid for
    ``|u| <= SINCOS_FAST_MAX``: :func:`sincos_range` returns False (and leaves garbage) if
    an entry is larger or not finite, and the caller recomputes the range with libm;
    :func:`sincos_inrange` is for a range already checked (pass 1 checks the phases as it
    forms them), and does not test.
    """
    wide_vectors()
    ok = True
    cb = cw[i0:i1]  # slices: indices from 0 need no wrap-around test, the loop vectorises
    sb = sw[i0:i1]
    for i in range(cb.shape[0]):
        x = cb[i]
        if _CHECK:
            inr = abs(x) <= SINCOS_FAST_MAX
            ok &= inr
        k = np.floor(x * _TWO_OVER_PI + 0.5)
        r = (((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3) - k * _PIO2_3T
        z = r * r
        sr = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
        hz = 0.5 * z
        w = 1.0 - hz
        cr = w + (((1.0 - w) - hz)
                  + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6))))))
        if _CHECK:
            ki = np.int64(k) if inr else np.int64(0)
        else:
            ki = np.int64(k)
        odd = (ki & 1) != 0
        a = cr if odd else sr
        b = sr if odd else cr
        sb[i] = -a if (ki & 2) != 0 else a
        cb[i] = -b if ((ki + 1) & 2) != 0 else b
    return ok



def _bind_check(check):
    """A compiled copy of :func:`_sincos_py` with ``_CHECK = check`` (:func:`specialise`)."""
    fn = specialise(_sincos_py, "sincos_range" if check else "sincos_inrange", _CHECK=check)
    return njit(cache=True, nogil=True, error_model="numpy", fastmath=FASTMATH)(fn)


sincos_range = _bind_check(True)
sincos_inrange = _bind_check(False)


@njit(cache=True, nogil=True, error_model="numpy")
def sincos_libm(cw, sw, i0, i1):
    """``cw[i], sw[i] = cos(cw[i]), sin(cw[i])`` by libm (huge or non-finite phases)."""
    wide_vectors()
    for i in range(i0, i1):
        u = cw[i]
        cw[i] = math.cos(u)
        sw[i] = math.sin(u)


@njit(cache=True, nogil=True, error_model="numpy")
def sincos(u):
    """``(cos u, sin u)`` by the kernel's routine, with its libm fallback (for tests).

    Examples
    --------
    >>> import numpy as np
    >>> c, s = sincos(np.array([0.0, 1.0]))
    >>> bool(abs(c[1] - np.cos(1.0)) < 1e-15 and s[0] == 0.0)
    True
    """
    wide_vectors()
    c = np.ascontiguousarray(u).copy()
    s = np.empty_like(c)
    n = c.shape[0]
    for i0 in range(0, n, BLOCK):
        i1 = min(n, i0 + BLOCK)
        if not sincos_range(c, s, i0, i1):
            for i in range(i0, i1):
                c[i] = u[i]
            sincos_libm(c, s, i0, i1)
    return c, s
