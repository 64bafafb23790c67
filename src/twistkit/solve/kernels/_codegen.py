"""Code generation helpers shared by the compiled kernels (numba).

:func:`wide_vectors` asks LLVM for the full vector width in the function that calls it;
:func:`specialise` makes copies of a plain function with some of its globals fixed, so one
source yields several compiled entry points (checked and unchecked sin/cos, serial and
threaded integrators).  ``FASTMATH`` is the one floating-point relaxation the kernels
allow: contraction into fused multiply-adds.
"""

from __future__ import annotations

import types

from numba.core import types as _nbtypes
from numba.extending import intrinsic

__all__ = ["VECTOR_WIDTH", "FASTMATH", "wide_vectors", "specialise"]

#: Vector width (bits) the kernels ask LLVM's vectoriser and code generator to use
#: (:func:`wide_vectors`).
VECTOR_WIDTH = 512

#: numba options of the kernels: floating-point contraction (FMA) only; no reassociation,
#: no finite-math assumptions.
FASTMATH = {"contract"}


@intrinsic
def wide_vectors(typingctx):
    """Mark the compiled function that calls it ``"prefer-vector-width"="512"``.

    LLVM tunes Intel's AVX-512 cores (Skylake-SP to Sapphire Rapids) to prefer 256-bit
    vectors, so on those machines numba's code uses half the width the hardware has.  This
    function attribute lifts that for the one function that carries it, instead of
    ``NUMBA_CPU_FEATURES`` for the whole process (every numba function a user compiles).
    Each kernel calls it first: a function inlined into another is then compiled with the
    same width, so no 512-bit code is split at a boundary.  On a CPU without AVX-512 the
    attribute changes nothing (the widest vectors are 256-bit).  It alters no result: the
    kernels' arithmetic is element-wise or in explicit chains, never reassociated.  The
    speed-up is recorded in ``docs/performance.md``.  Should llvmlite ever refuse the
    attribute, the kernel compiles without it.
    """

    def codegen(context, builder, signature, args):
        try:  # FunctionAttributes admits only its own names: a string attribute goes around it
            set.add(builder.function.attributes, f'"prefer-vector-width"="{VECTOR_WIDTH}"')
        except Exception:  # pragma: no cover - a future llvmlite: the default width
            pass
        return context.get_dummy_value()

    return _nbtypes.none(), codegen


def specialise(fn, name, **bound):
    """A copy of the plain function ``fn`` named ``name`` whose globals ``bound`` are fixed.

    Each copy is its own numba dispatcher with its own cache file (named after
    ``__qualname__``); numba freezes the bound globals at compile time.  It makes the
    checked and unchecked sin/cos (:mod:`~twistkit.solve.kernels._sincos`) and the serial,
    threaded, full and lean integrators (:mod:`~twistkit.solve.kernels._dop853`), so a
    serial run never compiles or loads the threaded code.

    Examples
    --------
    >>> def f():
    ...     return K
    >>> specialise(f, "f_two", K=2)(), specialise(f, "f_two", K=2).__qualname__
    (2, 'f_two')
    """
    glob = dict(fn.__globals__)
    glob.update(bound)
    f = types.FunctionType(fn.__code__, glob, name, fn.__defaults__, fn.__closure__)
    f.__qualname__ = name
    f.__module__ = fn.__module__
    f.__doc__ = fn.__doc__
    return f
