"""When the compiled kernels run, and how: size limits, threads, and a report of the host.

:func:`use_parallel` decides whether a run of ``n`` unknowns takes the threaded kernels
(the ``parallel=True`` twins in :mod:`twistkit.solve.kernels._numba` and ``_dop853``);
:func:`prepare_threads` is called before anything starts numba's threading layer (it
sets GNU OpenMP's spin count, see there); :func:`kernel_info` reports
how the kernels run here.  This module imports no numba at import time.
"""

from __future__ import annotations

import os
import threading
from typing import Any

__all__ = ["O_N2_LIMIT", "PARALLEL_MIN_N", "SINCOS_DESCRIPTION", "GOMP_SPIN", "use_parallel",
           "prepare_threads", "kernel_info"]

#: Above this many unknowns, O(n^2) couplings (the CL's box kernel, a DenseCoupling) are
#: applied by the problem's FFT/BLAS rhs instead of the compiled O(n^2) loop (the crossover
#: lies between 128 and 256 CL modes); the compiled integrators share this limit.
O_N2_LIMIT = 128

#: Fewest unknowns for which :func:`use_parallel` takes the threaded kernels; below it the
#: start of the threads at every evaluation costs more than the other cores gain.
PARALLEL_MIN_N = 50_000

#: GNU OpenMP spin count set by :func:`prepare_threads` (``GOMP_SPINCOUNT``).
GOMP_SPIN = "10000"

#: One-line description of the compiled sin/cos (reported by :func:`kernel_info`).
SINCOS_DESCRIPTION = ("fdlibm reduction (pi/2 in 4 parts) + k_sin/k_cos polynomials, branch-free, "
                      "SIMD-vectorised by LLVM with FMA; <= 2 ulp from NumPy for |u| <= 1e5, "
                      "libm beyond")


def use_parallel(n: int) -> bool:
    """Whether a compiled run of ``n`` unknowns takes the threaded kernels.

    True when ``n >= PARALLEL_MIN_N`` and numba has more than one thread
    (``numba.get_num_threads()``; set it to 1, e.g. inside Dask workers, and every run is
    serial).  Off the main thread it also needs a thread-safe threading layer (OpenMP or
    TBB; numba's ``workqueue`` layer must not be entered from two threads at once).

    Examples
    --------
    >>> use_parallel(10)
    False
    """
    if n < PARALLEL_MIN_N:
        return False
    prepare_threads()  # numba.get_num_threads() starts the threading layer
    import numba

    if numba.get_num_threads() < 2:
        return False
    if threading.current_thread() is not threading.main_thread():
        try:
            layer = numba.threading_layer()
        except ValueError:  # not started yet: its kind is unknown
            return False
        return layer in ("omp", "tbb")
    return True


def prepare_threads() -> None:
    """Set ``GOMP_SPINCOUNT`` before numba's threading layer starts.

    Why: the threaded kernels enter a parallel region several times per evaluation, and GNU
    OpenMP's default spinning between regions collapses throughput when the cores are
    shared, while a short spin keeps the quick hand-over.  Only when the user set neither
    ``OMP_WAIT_POLICY`` nor ``GOMP_SPINCOUNT``; OpenMP reads it when the layer starts (the
    first threaded kernel, or ``numba.get_num_threads()``), so calling it later changes
    nothing.  :func:`use_parallel`, :func:`kernel_info`, the warm-up and every caller of a
    threaded kernel call it first; importing the kernels changes no environment variable.

    Examples
    --------
    >>> prepare_threads()
    >>> "GOMP_SPINCOUNT" in os.environ or "OMP_WAIT_POLICY" in os.environ
    True
    """
    if "OMP_WAIT_POLICY" not in os.environ and "GOMP_SPINCOUNT" not in os.environ:
        os.environ["GOMP_SPINCOUNT"] = GOMP_SPIN


def kernel_info() -> dict[str, Any]:
    """How the compiled kernels run here (for benchmark reports).

    Returns
    -------
    dict
        ``svml`` (numba uses Intel SVML), ``threads`` (``numba.get_num_threads()``),
        ``threading_layer`` (the layer in use, or ``None`` before the first threaded call),
        ``parallel_threshold`` (:data:`PARALLEL_MIN_N`), ``sincos`` (the sin/cos used),
        ``cpu`` (LLVM's name of the host CPU), ``vector_bits`` (the widest vectors the
        kernels' loops use here: the kernels' ``VECTOR_WIDTH``, 512, where the CPU has
        AVX-512, else 256 with AVX2, else 128).

    Examples
    --------
    >>> info = kernel_info()
    >>> sorted(info)[:3]
    ['cpu', 'parallel_threshold', 'sincos']
    """
    prepare_threads()  # numba.get_num_threads() starts the threading layer
    import numba

    from twistkit.solve.kernels._codegen import VECTOR_WIDTH

    try:
        layer: str | None = numba.threading_layer()
    except ValueError:
        layer = None
    try:
        import llvmlite.binding as llvm

        cpu = str(llvm.get_host_cpu_name())
        features = str(llvm.get_host_cpu_features().flatten()).split(",")
    except Exception:  # pragma: no cover
        cpu, features = "unknown", []
    host = 512 if "+avx512f" in features else 256 if "+avx2" in features else 128
    return {"svml": bool(numba.config.USING_SVML), "threads": int(numba.get_num_threads()),
            "threading_layer": layer, "parallel_threshold": int(PARALLEL_MIN_N),
            "sincos": SINCOS_DESCRIPTION, "cpu": cpu, "vector_bits": min(VECTOR_WIDTH, host)}
