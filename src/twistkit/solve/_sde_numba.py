"""Compiled fixed-step loops of :mod:`twistkit.solve.sde` over the fused KM/CL kernel."""

from __future__ import annotations

import math

from numba import njit

from twistkit.solve.kernels._cache import drop_stale_indexes
from twistkit.solve.kernels._codegen import wide_vectors
from twistkit.solve.kernels._numba import rhs_into

# compiled with _numba's right-hand side inside: a cache older than it is stale
drop_stale_indexes(__file__, ("kernels/_numba.py", "kernels/_sincos.py", "kernels/_codegen.py",
                              "kernels/_layout.py"))

SQRT3 = math.sqrt(3.0)


@njit(cache=True, nogil=True, error_model="numpy")
def sde_steps_compiled(ipar, fpar, theta, w, y, forcing, g, h, U, scheme, step0, stride, yout,
                       iout, k1, k2, yt, cw, sw, bc, bs):
    """Advance ``y`` over ``U.shape[0]`` steps; ``U[s, 0]``, ``U[s, 1]`` standard normals.

    ``dW = sqrt(h) U1``, ``dZ = h^{3/2} (U1 + U2/sqrt 3)/2`` (``U2`` only for SRA1).  Saves
    ``y`` into ``yout[iout]`` after every global step that is a multiple of ``stride``; returns
    ``(iout, finite)`` and stops at the first non-finite saved state.
    """
    wide_vectors()
    n = y.shape[0]
    sh = math.sqrt(h)
    zc = 0.5 * h * sh
    for s in range(U.shape[0]):
        rhs_into(ipar, fpar, theta, w, y, k1, cw, sw, bc, bs)
        if scheme == 0:
            for i in range(n):
                y[i] += h * (k1[i] + forcing[i]) + g * sh * U[s, 0, i]
        elif scheme == 1:
            for i in range(n):
                yt[i] = y[i] + h * (k1[i] + forcing[i]) + g * sh * U[s, 0, i]
            rhs_into(ipar, fpar, theta, w, yt, k2, cw, sw, bc, bs)
            for i in range(n):
                y[i] += 0.5 * h * (k1[i] + k2[i]) + h * forcing[i] + g * sh * U[s, 0, i]
        else:
            for i in range(n):
                dz = zc * (U[s, 0, i] + U[s, 1, i] / SQRT3)
                yt[i] = y[i] + 0.75 * h * (k1[i] + forcing[i]) + 1.5 * g * dz / h
            rhs_into(ipar, fpar, theta, w, yt, k2, cw, sw, bc, bs)
            for i in range(n):
                y[i] += h * (k1[i] / 3.0 + 2.0 * k2[i] / 3.0 + forcing[i]) + g * sh * U[s, 0, i]
        if (step0 + s + 1) % stride == 0:
            ok = True
            for i in range(n):
                yout[iout, i] = y[i]
                if not math.isfinite(y[i]):
                    ok = False
            iout += 1
            if not ok:
                return iout, False
    return iout, True
