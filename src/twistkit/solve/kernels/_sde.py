"""Compiled fixed-step SDE loops of :mod:`twistkit.solve.sde` over the fused KM/CL stage.

One call advances the state over a chunk of ``steps`` steps.  Its standard normals are
drawn inside the step (``draw``: :func:`~twistkit.solve.kernels._normals.fill_normals` into
the one row pair ``U[0]``, shape ``(1, 1 or 2, n)``, from the generator state ``rng``), or
given (``U`` of shape ``(steps, 1 or 2, n)``: the convergence tests' Brownian paths; a
``U`` of fewer rows than steps, with ``rng`` empty, is its first row pair for every step:
zeros for a run without noise).  Nothing of size ``n`` is allocated, and no Python runs
between the steps.  Each drift evaluation is the fused stage kernel of the ODE path
(:func:`~twistkit.solve.kernels._numba.stage_rhs`), which forms the stage argument
``y + h sum_j a_j K_j`` block by block inside its first pass, so the schemes' intermediate
states are never stored.  The work rows ``K`` (shape ``(4, n)``) hold

``K[0]``  the drift ``f(y)`` at the step's start,
``K[1]``  the constant forcing (frequency offsets),
``K[2]``  the stage's noise row: ``U1 + U2 / sqrt 3`` (SRA1) or ``U1`` (Heun),
``K[3]``  the drift at the stage.

With ``g = sqrt(2 D)``, ``dW = sqrt(h) U1`` and ``dZ = h^{3/2} (U1 + U2/sqrt 3)/2``:

SRA1 (``scheme = 2``)
    ``H = y + h (3/4 (f(y) + F) + a2 K[2])`` with ``a2 = (3/2) g h^{3/2} / (2 h^2)`` (the
    ``(3/2) g dZ / h`` of the scheme), ``y+ = y + h (f(y)/3 + 2 f(H)/3 + F) + g dW``;
Heun (``scheme = 1``)
    ``Y = y + h (f(y) + F + (g sqrt(h)/h) U1)``, ``y+ = y + h ((f(y) + f(Y))/2 + F) + g dW``;
Euler (``scheme = 0``)
    ``y+ = y + h (f(y) + F) + g dW``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from twistkit.solve.kernels._cache import drop_stale_indexes
from twistkit.solve.kernels._codegen import wide_vectors
from twistkit.solve.kernels._normals import fill_normals
from twistkit.solve.kernels._numba import stage_rhs

# compiled with _numba's stage kernel inside: a cache older than it is stale
drop_stale_indexes(__file__, ("_numba.py", "_sincos.py", "_codegen.py", "_layout.py",
                              "_normals.py"))

SQRT3 = math.sqrt(3.0)


def stage_coefficients(scheme: int, g: float, h: float) -> np.ndarray:
    """The weights ``a`` of ``K[0], K[1], K[2]`` in the scheme's stage argument."""
    if scheme == 2:
        return np.array([0.75, 0.75, 1.5 * g * 0.5 * h * math.sqrt(h) / (h * h)])
    return np.array([1.0, 1.0, g * math.sqrt(h) / h])


@njit(cache=True, nogil=True, error_model="numpy")
def sde_chunk(ipar, fpar, theta, w, y, U, steps, rng, scheme, g, h, a, step0, stride, yout,
              iout, K, cw, sw, bc, bs):
    """Advance ``y`` over ``steps`` steps (see the module docstring; ``rng`` of length 0:
    the normals are given in ``U``, else drawn into ``U[0]`` step by step).

    ``K[1]`` must hold the forcing.  Saves ``y`` into ``yout[iout]`` after every global
    step that is a multiple of ``stride``; returns ``(iout, finite)`` and stops at the first
    non-finite saved state.
    """
    wide_vectors()
    n = y.shape[0]
    sh = math.sqrt(h)
    gw = g * sh
    k1 = K[0]
    fo = K[1]
    z = K[2]
    k2 = K[3]
    keep = y[:0]
    draw = rng.shape[0] > 0
    reuse = draw or U.shape[0] < steps
    for s in range(steps):
        r = 0 if reuse else s
        if draw:
            for row in range(U.shape[1]):
                fill_normals(rng, U[0, row])
        u1 = U[r, 0]
        stage_rhs(ipar, fpar, theta, w, y, K, a, np.int64(0), h, k1, cw, sw, bc, bs, keep)
        if scheme == 0:
            for i in range(n):
                y[i] += h * (k1[i] + fo[i]) + gw * u1[i]
        elif scheme == 1:
            for i in range(n):
                z[i] = u1[i]
            stage_rhs(ipar, fpar, theta, w, y, K, a, np.int64(3), h, k2, cw, sw, bc, bs, keep)
            for i in range(n):
                y[i] += h * (0.5 * (k1[i] + k2[i]) + fo[i]) + gw * u1[i]
        else:
            u2 = U[r, 1]
            for i in range(n):
                z[i] = u1[i] + u2[i] / SQRT3
            stage_rhs(ipar, fpar, theta, w, y, K, a, np.int64(3), h, k2, cw, sw, bc, bs, keep)
            for i in range(n):
                y[i] += h * (k1[i] / 3.0 + 2.0 * k2[i] / 3.0 + fo[i]) + gw * u1[i]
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
