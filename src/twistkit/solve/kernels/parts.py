"""The serial integrator's kernels compiled in two parts, in two processes at once.

numba compiles a function's callees while it types the function, one after the other, in
one process: with an empty cache the serial DOP853 integrator with dense output
(:func:`~twistkit.solve.kernels._dop853.advance`) took 9.5-10.7 s on a 2-core machine, on one
core, while the other waited.  Its callees fall into two independent parts of about the
same compile time:

``"pass1"``
    pass 1 of the right-hand side (:func:`~twistkit.solve.kernels._numba._pass1_block`,
    with its sin/cos), the integrator's step kernels (error norm, acceptance, finiteness
    test) and, first, the coupling of circulant and dense weights
    (:func:`~twistkit.solve.kernels._numba._quadratic_couple`), which pass 2 reaches last;
``"pass2"``
    pass 2 (:func:`~twistkit.solve.kernels._numba._pass2`: the prefix sums and the
    couplings of the ring and the complete graph, loading the one of ``"pass1"``).

:func:`compile_part` compiles one part into numba's disk cache by calling its kernels from
Python on tiny arrays of the types the integrator passes, so that the compiled signatures
are the ones :func:`~twistkit.solve.kernels._numba.stage_rhs` asks for.  Two processes that
compile one part each, followed by one that compiles ``advance`` (loading both parts from
the cache), reach a warm cache sooner than one process alone: in the reproduction, which
does that on its first two workers (:func:`twistkit.reproduce.runner.submit_warm_up`), the
simulations started 8.3 s after the cluster instead of 10.8 s (2 cores, empty cache).  With
a warm cache each part only loads (a few tenths of a second).

Examples
--------
>>> PARTS
('pass1', 'pass2')
"""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np

__all__ = ["PARTS", "compile_part", "compile_parts_at_once", "main"]

#: The parts, in the order in which :func:`compile_part` takes them.
PARTS = ("pass1", "pass2")

#: Size of the arrays the kernels are called on (any size compiles the same code).
_N = 64


def compile_part(name: str) -> float:
    """Compile (or load from numba's cache) the kernels of part ``name``; seconds taken.

    Parameters
    ----------
    name : {"pass1", "pass2"}
        The part (see the module's docstring).

    Raises
    ------
    ValueError
        For another name.

    Examples
    --------
    >>> compile_part("pass2") >= 0.0
    True
    """
    if name not in PARTS:
        raise ValueError(f"part: {name!r} is not one of {', '.join(PARTS)}")
    from twistkit.solve.kernels._layout import BLOCK, work_len
    from twistkit.solve.kernels._numba import CIRCULANT, PASS_KERNELS, RING

    t0 = time.perf_counter()
    n = _N
    nb = (n + BLOCK - 1) // BLOCK
    fpar = np.array([1.0, 0.0, 0.5, 0.5, 1.0, 0.0])
    cw, sw, out = np.zeros(n), np.zeros(n), np.zeros(n)
    bc, bs = np.zeros(work_len(n)), np.zeros(work_len(n))
    if name == "pass1":
        from twistkit.solve.kernels._dop853 import N_EXT, STEP_KERNELS

        PASS_KERNELS["quadratic"](np.int64(CIRCULANT), fpar, np.zeros(n), cw, sw, out)
        y = np.zeros(n)
        K_rows = np.zeros((N_EXT, n))
        a = np.zeros(N_EXT)
        a.setflags(write=False)  # the integrator passes rows of its read-only tableau
        PASS_KERNELS["pass1"](0, fpar, np.zeros(n), y, K_rows, a, np.int64(0), 0.0, out, cw, sw,
                       bc, bs, y[:0])
        step = STEP_KERNELS["full"]  # the layout with dense output, which the reproduction uses
        step["_combine"](y, K_rows, 0.1, np.zeros(n), 1e-6, 1e-8)
        step["_accept"](y, np.zeros(n), K_rows, 1)
        step["_finite"](y)
    else:
        ipar = np.array([RING, 1, n], dtype=np.int64)
        PASS_KERNELS["pass2"](ipar, fpar, np.zeros(0), n, nb, cw, sw, bc, bs, out)
    return time.perf_counter() - t0


def compile_parts_at_once(timeout: float = 600.0) -> float:
    """Compile every part, each in a process of its own, all at once; seconds taken.

    The processes inherit the environment (``NUMBA_CACHE_DIR`` included).  A part whose
    process fails or times out is left to whoever compiles the integrator next (numba then
    compiles what is missing), so this never makes a warm-up fail.
    """
    t0 = time.perf_counter()
    procs = [subprocess.Popen([sys.executable, "-m", "twistkit.solve.kernels.parts", name],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
             for name in PARTS]
    for p in procs:
        try:
            p.wait(timeout=max(1.0, timeout - (time.perf_counter() - t0)))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    """``python -m twistkit.solve.kernels.parts NAME``: compile one part."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1 or args[0] not in PARTS:
        sys.stderr.write(f"usage: python -m twistkit.solve.kernels.parts {{{','.join(PARTS)}}}\n")
        return 2
    compile_part(args[0])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
