"""The compiled kernels of the solvers: backends, the policy of their use, and warm-up.

This package only re-exports.  The right-hand-side backends (``numpy``, ``numba``) are in
:mod:`~twistkit.solve.kernels.backends`; when the compiled kernels run (size limits,
threads) in :mod:`~twistkit.solve.kernels.policy`; compiling ahead of time in
:mod:`~twistkit.solve.kernels.build`; the first run on an empty cache in
:mod:`~twistkit.solve.kernels.coldstart`; the compiled DOP853 in
:mod:`~twistkit.solve.kernels.integrator`.  The modules whose names start with ``_`` are the
compiled code itself, private to :mod:`twistkit.solve` (an import-linter contract).
"""

from __future__ import annotations

from twistkit.models.base import KernelSpec
from twistkit.registry import numba_available
from twistkit.solve.kernels.backends import (
    BACKENDS,
    Backend,
    available_backends,
    default_backend,
    get_backend,
    has_kernel,
    make_rhs,
    register_backend,
)
from twistkit.solve.kernels.build import warm_up
from twistkit.solve.kernels.policy import O_N2_LIMIT, PARALLEL_MIN_N, kernel_info, use_parallel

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
