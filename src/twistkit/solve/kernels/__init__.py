"""Right-hand-side kernels behind one interface, with a registry of backends.

A *backend* turns a problem (anything following :class:`twistkit.models.base.Problem`)
into a callable ``rhs(t, v) -> dv/dt`` with the problem's contract, dispatching on
``problem.kernel_spec()`` only.  Two are built in:

``numpy``
    the reference: the problem's own :meth:`rhs` (complex arithmetic, prefix-sum window
    sums of :mod:`twistkit.graphs`, FFT convolution for the CL);
``numba``
    fused compiled loops (:mod:`twistkit.solve.kernels._numba`): one pass computes the
    stage state, ``cos``/``sin`` and the feedback, a second adds the coupling from a sliding
    window sum (ring), the total (complete graph) or a circulant/dense product; a spec with
    Fourier multipliers (the CL) uses compiled pointwise passes around SciPy's FFT.  A
    problem whose ``kernel_spec()`` is ``None`` keeps its own ``rhs``.  Default when numba
    imports.

A GPU backend (CuPy, JAX) would register itself with :func:`register_backend` and return
the same kind of callable; nothing else in twistkit needs to change.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from twistkit.models.base import KernelSpec
from twistkit.registry import backend_names, check_backend, numba_available, register_backend_name

__all__ = [
    "Backend",
    "BACKENDS",
    "KernelSpec",
    "register_backend",
    "get_backend",
    "available_backends",
    "default_backend",
    "make_rhs",
    "has_kernel",
    "numba_available",
    "O_N2_LIMIT",
    "PARALLEL_MIN_N",
    "use_parallel",
    "kernel_info",
    "warm_up",
]

RHS = Callable[[float, np.ndarray], np.ndarray]

#: Above this many unknowns, O(n^2) couplings (the CL's box kernel, a DenseCoupling) are
#: applied by the problem's FFT/BLAS rhs instead of the compiled O(n^2) loop (measured
#: crossover between 128 and 256 CL modes); the compiled integrators share this limit.
O_N2_LIMIT = 128

#: Fewest unknowns for which :func:`use_parallel` takes the threaded kernels (the
#: ``parallel=True`` twins in :mod:`twistkit.solve.kernels._numba` and ``_dop853``); below
#: it the start of the threads at every evaluation costs more than the other cores gain.
#: Read at every call, so it can be changed at run time.
PARALLEL_MIN_N = 50_000

#: One-line description of the compiled sin/cos (reported by :func:`kernel_info`).
SINCOS_DESCRIPTION = ("fdlibm reduction (pi/2 in 4 parts) + k_sin/k_cos polynomials, branch-free, "
                      "SIMD-vectorised by LLVM with FMA; <= 2 ulp from NumPy for |u| <= 1e5, "
                      "libm beyond")


@dataclass(frozen=True)
class Backend:
    """A kernel backend.

    Attributes
    ----------
    name : str
    available : callable
        ``available() -> bool``; a backend that is not available cannot be selected.
    make_rhs : callable
        ``make_rhs(problem) -> rhs(t, v)``.
    description : str
    """

    name: str
    available: Callable[[], bool]
    make_rhs: Callable[[Any], RHS]
    description: str = ""


#: Registered backends by name.
BACKENDS: dict[str, Backend] = {}


def register_backend(backend: Backend) -> None:
    """Add (or replace) a backend in :data:`BACKENDS` (its name becomes a valid option)."""
    BACKENDS[backend.name] = backend
    register_backend_name(backend.name, backend.available)


def available_backends() -> list[str]:
    """Names of the registered backends that can run here."""
    return backend_names()


def default_backend() -> str:
    """``"numba"`` when numba imports, else ``"numpy"``."""
    return check_backend(None)


def get_backend(name: str | None = None) -> Backend:
    """The backend ``name`` (default: :func:`default_backend`)."""
    return BACKENDS[check_backend(name)]


def make_rhs(problem: Any, backend: str | None = None) -> RHS:
    """``rhs(t, v)`` of ``problem`` evaluated by ``backend`` (default: ``problem.backend``).

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> prob = tk.KuramotoProblem(tk.Params(n=64, q=1, kappa=0.25, b1=0.3))
    >>> f = make_rhs(prob, "numpy")
    >>> bool(np.max(np.abs(f(0.0, np.zeros(64)))) < 1e-12)   # the twisted state is exact
    True
    """
    name = getattr(problem, "backend", None) if backend is None else backend
    return get_backend(name).make_rhs(problem)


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
    import threading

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
    import numba

    try:
        layer: str | None = numba.threading_layer()
    except ValueError:
        layer = None
    from twistkit.solve.kernels._numba import VECTOR_WIDTH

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


def warm_up(parallel: bool | None = None, native: bool = True,
            split: bool = False) -> dict[str, float]:
    """Compile the integrator's entry points into numba's disk cache, and the native library.

    A fresh checkout compiles them on its first run (about ten seconds); running this once
    after installing (``python -m twistkit.solve.kernels.warmup``) moves that cost out of
    the first simulation.  ``parallel``: also the threaded variants (default: when numba
    has more than one thread).  ``native``: also build the ahead-of-time library of the
    serial integrator (:mod:`twistkit.solve.kernels._native`), which later processes load
    with ctypes instead of starting numba (first-call overhead about 10 ms instead of
    0.2-0.3 s).

    ``split``: when the serial integrator is not in the cache yet, use a second process
    (:mod:`twistkit.solve.kernels.parts`): the two halves of the serial kernels are compiled
    at once, one here and one there (``parts`` in the result), and then the threaded
    variants there while the serial ones and the library are made here (``threaded``: the
    time then waited for them).

    Returns
    -------
    dict
        Seconds spent per step (near zero when already warm), and ``native`` when the
        library was built or found.

    Examples
    --------
    >>> times = warm_up(parallel=False, native=False)
    >>> sorted(times)
    ['advance', 'advance_lean']
    """
    import time

    import numba

    from twistkit.solve.kernels import coldstart, parts

    threaded = numba.get_num_threads() > 1 if parallel is None else bool(parallel)
    out: dict[str, float] = {}
    other = None
    if split and not coldstart.serial_ready():
        t0 = time.perf_counter()
        half = parts.start(parts.PARTS[1])
        parts.compile_part(parts.PARTS[0])
        parts.finish(half)
        out["parts"] = time.perf_counter() - t0
        if threaded:
            other = parts.start("threaded")
    out.update(parts.compile_entries(False))
    if native:
        from twistkit.solve.kernels._native import build

        t0 = time.perf_counter()
        if build() is not None:
            out["native"] = time.perf_counter() - t0
    if threaded:
        if other is not None:
            out["threaded"] = parts.finish(other)
        out.update(parts.compile_entries(True))
    return out


def has_kernel(problem: Any) -> bool:
    """Whether ``problem`` has a compiled description (``kernel_spec()`` is not ``None``)."""
    return problem.kernel_spec() is not None


def _numpy_rhs(problem: Any) -> RHS:
    return problem.rhs


def _numba_rhs(problem: Any) -> RHS:
    spec = problem.kernel_spec()
    if spec is None:
        return problem.rhs
    from twistkit.solve.kernels.numba_backend import make_numba_rhs

    return make_numba_rhs(spec)


register_backend(Backend("numpy", lambda: True, _numpy_rhs, "NumPy reference implementation"))
register_backend(Backend("numba", numba_available, _numba_rhs, "fused numba kernels (CPU)"))
