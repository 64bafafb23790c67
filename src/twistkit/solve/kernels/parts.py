"""The serial integrator's kernels compiled in two parts, in two processes at once.

numba compiles a function's callees while it types the function, one after the other, in
one process: with an empty cache the serial DOP853 integrator with dense output
(:func:`~twistkit.solve.kernels._dop853.advance`) compiles on one core while the others
wait.  Its callees fall into two independent parts of about the same compile time:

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
the cache), reach a warm cache sooner than one process alone; the reproduction does that on
its first two workers (:func:`twistkit.reproduce.runner.submit_warm_up`), and ``twistkit
warmup`` in two processes.  With a warm cache each part only loads (a few tenths of a
second).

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

__all__ = ["PARTS", "NAMES", "compile_part", "compile_entries", "start", "finish", "main"]

#: The parts, in the order in which :func:`compile_part` takes them.
PARTS = ("pass1", "pass2")
#: What :func:`start` runs in a process of its own: a part, or ``threaded`` (the threaded
#: entry points, :func:`compile_entries` with ``parallel=True``).
NAMES = (*PARTS, "threaded")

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
        PASS_KERNELS["pass1"](0, fpar, np.zeros(n), y, K_rows, a, np.int64(0), 0.0, out, cw,
                              sw, bc, bs, y[:0])
        step = STEP_KERNELS["full"]  # the layout with dense output, which the reproduction uses
        step["_combine"](y, K_rows, 0.1, np.zeros(n), 1e-6, 1e-8)
        step["_accept"](y, np.zeros(n), K_rows, 1)
        step["_finite"](y)
    else:
        ipar = np.array([RING, 1, n], dtype=np.int64)
        PASS_KERNELS["pass2"](ipar, fpar, np.zeros(0), n, nb, cw, sw, bc, bs, out)
    return time.perf_counter() - t0


def compile_entries(parallel: bool) -> dict[str, float]:
    """Compile (or load) the integrator's two entry points, dense output (``advance``) and
    lean (``advance_lean``), on one core or (``parallel``) on numba's threads, by a short
    run of each; seconds per entry point (``_par`` appended for the threaded ones)."""
    from twistkit.models.network import KuramotoProblem
    from twistkit.params import Params
    from twistkit.solve.kernels.integrator import integrate_spec
    from twistkit.solve.options import BuildPolicy, ComputeOptions

    prob = KuramotoProblem(Params(n=64, q=1, kappa=0.25, b1=0.5, b3=0.5), backend="numpy")
    spec = prob.kernel_spec()
    assert spec is not None
    y0 = prob.initial_deviation(0)
    out: dict[str, float] = {}
    for name, t_eval in (("advance", np.array([0.0, 0.5, 1.0])),
                         ("advance_lean", np.array([0.0, 1.0]))):
        t0 = time.perf_counter()
        integrate_spec(spec, y0, t_eval, compute=ComputeOptions(parallel=parallel),
                       build=BuildPolicy(native=False))
        out[name + ("_par" if parallel else "")] = time.perf_counter() - t0
    return out


def start(name: str) -> subprocess.Popen:
    """Start ``python -m twistkit.solve.kernels.parts NAME`` (a part of :data:`PARTS`, or
    ``threaded``: :func:`compile_entries` on numba's threads) in the background.

    The process inherits the environment (``NUMBA_CACHE_DIR`` included) and the niceness.
    """
    if name not in NAMES:
        raise ValueError(f"part: {name!r} is not one of {', '.join(NAMES)}")
    return subprocess.Popen([sys.executable, "-m", "twistkit.solve.kernels.parts", name],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def finish(proc: subprocess.Popen, timeout: float = 600.0) -> float:
    """Wait for a process of :func:`start` (killed after ``timeout`` s); seconds waited.

    A part whose process failed or was killed is left to whoever compiles the integrator
    next (numba then compiles what is missing), so this never makes a warm-up fail.
    """
    t0 = time.perf_counter()
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    """``python -m twistkit.solve.kernels.parts NAME``: compile one part (or ``threaded``)."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1 or args[0] not in NAMES:
        sys.stderr.write(f"usage: python -m twistkit.solve.kernels.parts {{{','.join(NAMES)}}}\n")
        return 2
    if args[0] == "threaded":
        compile_entries(True)
    else:
        compile_part(args[0])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
