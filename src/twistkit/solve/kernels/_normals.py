"""Standard normals for the compiled SDE loop: xoshiro256++ and a 256-layer ziggurat.

The stream of a seed is defined here, in compiled code, so that the SDE loop can draw its
normals inside the step (no buffer of ``steps x n`` numbers in memory, no second thread) and
the NumPy path of :mod:`twistkit.solve.sde` can fill its buffers with the very same numbers
(:func:`fill_normals`): the same seed gives the same path on both, whatever the chunking.

Bits
    xoshiro256++ (Blackman & Vigna, "Scrambled linear pseudorandom number generators",
    ACM TOMS 47 (2021) 36), a state of four 64-bit words set from the seed by NumPy's
    ``SeedSequence`` (:func:`normal_state`); period ``2^256 - 1``.
Normals
    the ziggurat of Marsaglia & Tsang (J. Stat. Softw. 5 (2000) 8) with 256 layers and
    52-bit abscissae, laid out as NumPy's ``Generator.standard_normal``: of one 64-bit word,
    8 bits pick the layer, 1 the sign and 52 the abscissa; the rectangle's inner part
    (about 99 % of the draws) returns at once, the wedges and the tail (``x > r``,
    Marsaglia's exponential method) draw further words.  Exact in law up to the 52-bit
    resolution of the abscissa.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["normal_state", "fill_normals", "ZIG_R"]

#: The ziggurat's base strip ends at ``x = ZIG_R``; its layers have area ``_ZIG_V`` each.
ZIG_R = 3.6541528853610088
_ZIG_V = 0.00492867323399
_U = np.uint64
_M52 = _U((1 << 52) - 1)
_MASK8 = _U(0xFF)
_ONE = _U(1)
_B8 = _U(8)
_B9 = _U(9)
_B11 = _U(11)
_B17 = _U(17)
_R23 = _U(23)
_R45 = _U(45)
_B64 = _U(64)
_TO_UNIT = 1.0 / 9007199254740992.0  # 2^-53


def _tables() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``ki`` (acceptance bounds of the 52-bit abscissa), ``wi`` (abscissa scale) and ``fi``
    (density at the layer's edge) of the 256 layers (Marsaglia & Tsang's ``zigset``)."""
    m = 2.0**52
    ki = np.zeros(256, dtype=np.uint64)
    wi = np.zeros(256)
    fi = np.zeros(256)
    dn = tn = ZIG_R
    q = _ZIG_V / math.exp(-0.5 * dn * dn)
    ki[0] = _U(int((dn / q) * m))
    wi[0] = q / m
    wi[255] = dn / m
    fi[0] = 1.0
    fi[255] = math.exp(-0.5 * dn * dn)
    for i in range(254, 0, -1):
        dn = math.sqrt(-2.0 * math.log(_ZIG_V / dn + math.exp(-0.5 * dn * dn)))
        ki[i + 1] = _U(int((dn / tn) * m))
        tn = dn
        fi[i] = math.exp(-0.5 * dn * dn)
        wi[i] = dn / m
    return ki, wi, fi


_KI, _WI, _FI = _tables()
for _t in (_KI, _WI, _FI):
    _t.setflags(write=False)


def normal_state(seed: int) -> np.ndarray:
    """The generator's state for ``seed`` (four words from ``SeedSequence(seed)``).

    Examples
    --------
    >>> s = normal_state(1)
    >>> s.dtype.name, s.shape, bool(np.any(s != 0))
    ('uint64', (4,), True)
    """
    st = np.random.SeedSequence(int(seed)).generate_state(4, np.uint64)
    if not np.any(st):  # the one state xoshiro cannot leave; never met in practice
        st[0] = _U(0x9E3779B97F4A7C15)
    return st


@njit(cache=True, nogil=True, inline="always")
def _rotl(x, k):
    return (x << k) | (x >> (_B64 - k))


@njit(cache=True, nogil=True)
def _next(s):
    """One 64-bit word of xoshiro256++ from the state row ``s`` (advanced in place)."""
    s0, s1, s2, s3 = s[0], s[1], s[2], s[3]
    out = _rotl(s0 + s3, _R23) + s0
    t = s1 << _B17
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = _rotl(s3, _R45)
    s[0], s[1], s[2], s[3] = s0, s1, s2, s3
    return out


@njit(cache=True, nogil=True)
def _unit(s):
    """A uniform in ``[0, 1)`` with 53 bits."""
    return np.float64(np.int64(_next(s) >> _B11)) * _TO_UNIT


@njit(cache=True, nogil=True)
def _slow(s, idx, x, negative):
    """The draw whose word fell outside its layer's rectangle: the wedge test or the tail,
    then fresh words until one is accepted."""
    while True:
        if idx == 0:
            while True:
                xx = -math.log1p(-_unit(s)) / ZIG_R
                yy = -math.log1p(-_unit(s))
                if yy + yy > xx * xx:
                    return -(ZIG_R + xx) if negative else ZIG_R + xx
        if (_FI[idx - 1] - _FI[idx]) * _unit(s) + _FI[idx] < math.exp(-0.5 * x * x):
            return x
        r = _next(s)
        idx = np.int64(r & _MASK8)
        negative = ((r >> _B8) & _ONE) == _ONE
        rabs = (r >> _B9) & _M52
        x = np.float64(np.int64(rabs)) * _WI[idx]
        if negative:
            x = -x
        if rabs < _KI[idx]:
            return x


@njit(cache=True, nogil=True, error_model="numpy")
def fill_normals(s, out):
    """Fill the 1-d row ``out`` with standard normals, advancing the state ``s`` (see the
    module docstring); the stream does not depend on how it is cut into rows."""
    s0, s1, s2, s3 = s[0], s[1], s[2], s[3]
    for i in range(out.shape[0]):
        r = _rotl(s0 + s3, _R23) + s0
        t = s1 << _B17
        s2 ^= s0
        s3 ^= s1
        s1 ^= s2
        s0 ^= s3
        s2 ^= t
        s3 = _rotl(s3, _R45)
        idx = np.int64(r & _MASK8)
        rabs = (r >> _B9) & _M52
        # the sign bit as a factor +-1, not a branch (which would be mispredicted half the time)
        sign = 1.0 - 2.0 * np.float64(np.int64((r >> _B8) & _ONE))
        x = np.float64(np.int64(rabs)) * (_WI[idx] * sign)
        if rabs < _KI[idx]:
            out[i] = x
        else:
            s[0], s[1], s[2], s[3] = s0, s1, s2, s3
            out[i] = _slow(s, idx, x, sign < 0.0)
            s0, s1, s2, s3 = s[0], s[1], s[2], s[3]
    s[0], s[1], s[2], s[3] = s0, s1, s2, s3
