"""The ``numba`` backend: compiled right-hand sides with preallocated work rows."""

from __future__ import annotations

import numpy as np

from twistkit.models.base import KernelSpec
from twistkit.solve.kernels._numba import (
    NO_STAGES,
    cl_exp,
    cl_finish,
    stage_rhs,
    stage_rhs_par,
    work_len,
)
from twistkit.solve.kernels.policy import prepare_threads, use_parallel

__all__ = ["NumbaRHS", "NumbaFourierRHS", "make_numba_rhs", "Workspace"]


class Workspace:
    """Work rows of one kernel call: ``cw, sw`` (length n) and the block sums."""

    def __init__(self, n: int):
        self.cw = np.empty(n)
        self.sw = np.empty(n)
        nb = work_len(n)
        self.bc = np.empty(nb)
        self.bs = np.empty(nb)

    def args(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The rows in the kernels' argument order ``(cw, sw, bc, bs)``."""
        return self.cw, self.sw, self.bc, self.bs


class NumbaRHS:
    """``rhs(t, v)`` of a KM problem (or of any :class:`KernelSpec`) by the fused kernel.

    Calling it returns a new array; :meth:`into` writes into ``out``.  The work rows are
    owned by the object, so one instance must not be called from two threads at once
    (:func:`twistkit.experiments.ensemble.simulate_ensemble` gives each member its own).
    """

    def __init__(self, spec: KernelSpec, parallel: bool | None = None):
        self.spec = spec
        self.n = spec.n
        self.work = Workspace(self.n)
        self.parallel = parallel

    def into(self, v: np.ndarray, out: np.ndarray) -> np.ndarray:
        """``out = f(v)``; threaded when ``parallel`` (default: :func:`use_parallel` ``(n)``,
        decided at every call)."""
        if not (out.flags.c_contiguous and out.dtype == np.float64):
            out[...] = self.into(v, np.empty(self.n))
            return out
        par = use_parallel(self.n) if self.parallel is None else self.parallel
        if par:
            prepare_threads()
        # the stage kernel itself (the integrators' signature: nothing more to compile)
        (stage_rhs_par if par else stage_rhs)(*self.spec.args(), v, out.reshape(1, self.n),
                                              NO_STAGES, 0, 0.0, out, *self.work.args(),
                                              out[:0])
        return out

    def __call__(self, t: float, v: np.ndarray) -> np.ndarray:
        v = np.ascontiguousarray(v, dtype=float)
        if v.shape != (self.n,):
            raise ValueError(f"expected a state of shape ({self.n},), got {v.shape}")
        return self.into(v, np.empty(self.n))


class NumbaFourierRHS:
    """A circulant coupling applied by FFT (the CL's box kernel): compiled pointwise passes
    around SciPy's FFT, with the spec's Fourier multipliers."""

    def __init__(self, spec: KernelSpec):
        if spec.fourier is None:
            raise ValueError("the spec has no Fourier multipliers")
        self.spec = spec
        self.n = spec.n
        self.z = np.empty(self.n, dtype=complex)
        self.kernel = spec.fourier

    def into(self, v: np.ndarray, out: np.ndarray) -> np.ndarray:
        import scipy.fft as sfft  # the FFT loads with the first Fourier evaluation

        cl_exp(self.spec.theta, v, self.z)
        conv = sfft.ifft(sfft.fft(self.z) * self.kernel, overwrite_x=True)
        cl_finish(self.spec.fpar, v, self.z, conv, out)
        return out

    def __call__(self, t: float, v: np.ndarray) -> np.ndarray:
        v = np.ascontiguousarray(v, dtype=float)
        if v.shape != (self.n,):
            raise ValueError(f"expected a state of shape ({self.n},), got {v.shape}")
        return self.into(v, np.empty(self.n))


def make_numba_rhs(spec: KernelSpec) -> NumbaRHS | NumbaFourierRHS:
    """The compiled ``rhs(t, v)`` of a spec: by FFT when it carries Fourier multipliers."""
    if spec.fourier is not None:
        return NumbaFourierRHS(spec)
    return NumbaRHS(spec)
