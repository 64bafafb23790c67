"""Right-hand-side kernels behind one interface, with a registry of backends.

A *backend* turns a problem (its :class:`~twistkit.models.base.Problem` members ``rhs``,
``kernel_spec()`` and ``backend``) into a callable ``rhs(t, v) -> dv/dt`` with the
problem's contract, dispatching on ``problem.kernel_spec()`` only.  Two are built in:

``numpy``
    the reference: the problem's own :meth:`rhs` (complex arithmetic, prefix-sum window
    sums of :mod:`twistkit.graphs`, FFT convolution for the CL);
``numba``
    fused compiled loops (:mod:`twistkit.solve.kernels.numba_backend`): one pass computes
    the stage state, ``cos``/``sin`` and the feedback, a second adds the coupling from a
    sliding window sum (ring), the total (complete graph) or a circulant/dense product; a
    spec with Fourier multipliers (the CL) uses compiled pointwise passes around SciPy's
    FFT.  A problem whose ``kernel_spec()`` is ``None`` keeps its own ``rhs``.  Default when
    numba imports.

A GPU backend (CuPy, JAX) would register itself with :func:`register_backend` and return
the same kind of callable; nothing else in twistkit needs to change.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from twistkit.registry import backend_names, check_backend, numba_available, register_backend_name

__all__ = ["RHS", "Backend", "BACKENDS", "register_backend", "get_backend",
           "available_backends", "default_backend", "make_rhs", "has_kernel"]

#: A right-hand side ``rhs(t, v) -> dv/dt``.
RHS = Callable[[float, np.ndarray], np.ndarray]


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
    return get_backend(problem.backend if backend is None else backend).make_rhs(problem)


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
