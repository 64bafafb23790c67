"""The continuum limit (CL), eq. (6), by a Fourier pseudo-spectral method.

On ``x in [0, 1)`` the state is the periodic part ``v(t, x) = u(t, x) - 2 pi q x - Omega t``
(eq. (5) with eq. (7)), sampled on ``M`` equispaced points ``x_m = m / M``.
The coupling integral is a convolution of ``exp(i u)`` with the box kernel of half-width
``kappa`` (``W(x, y) = 1`` iff the cyclic distance is at most ``kappa``, section 1.3)::

    int_{x-kappa}^{x+kappa} exp(i u(y)) dy = sum_k  hat z_k  K_k  exp(2 pi i k x),
    K_0 = 2 kappa,   K_k = sin(2 pi k kappa) / (pi k),

which is diagonal in Fourier space (``exp(i u)`` is periodic because ``q`` is an integer).
Then ``int W sin(u(y) - u(x) + sigma) dy = Im(exp(-i (u(x) - sigma)) (K * exp(i u))(x))``.
``Omega`` is eq. (8); with the default ``omega`` of eq. (26) it is zero.

The error is spectrally small in ``M`` for smooth solutions (tests measure it).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from twistkit.errors import ParameterError
from twistkit.graphs.coupling_kernels import CouplingKernel, box_multiplier, parse_kernel
from twistkit.models.base import (
    CIRCULANT,
    CouplingLayout,
    FeedbackSplit,
    KernelSpec,
    Symmetry,
    TargetFrame,
    build_kernel_spec,
    feedback_field,
    feedback_jvp,
    jacobian_operator,
)
from twistkit.params import Params
from twistkit.registry import check_backend

if TYPE_CHECKING:  # SciPy's sparse linear algebra loads only when an operator is built
    from scipy.sparse.linalg import LinearOperator

__all__ = ["ContinuumProblem", "box_kernel_multipliers", "convolution_matrix",
           "interpolate_periodic"]


def box_kernel_multipliers(modes: int, kappa: float) -> np.ndarray:
    """Fourier multipliers ``K_k`` of the box kernel of half-width ``kappa``, FFT order
    (:func:`twistkit.graphs.coupling_kernels.box_multiplier` at ``k = fftfreq(M) M``).

    The Nyquist mode (``k = -M/2`` for even ``M``) is ambiguous in sign; ``K`` is even in
    ``k``, so either sign gives the same multiplier.
    """
    import scipy.fft as sfft  # loaded with the continuum model's first use

    return np.asarray(box_multiplier(sfft.fftfreq(modes, d=1.0 / modes), kappa), dtype=float)


def convolution_matrix(kernel: np.ndarray) -> np.ndarray:
    """Dense circulant matrix ``C`` with ``C z = ifft(kernel * fft(z))`` (``kernel`` real and
    even: the Fourier multipliers of a convolution).

    Examples
    --------
    >>> import numpy as np
    >>> convolution_matrix(np.ones(4)).round(12).tolist() == np.eye(4).tolist()
    True
    """
    import scipy.fft as sfft  # loaded with the continuum model's first use

    kernel = np.asarray(kernel, dtype=float)
    col = np.real(sfft.ifft(kernel))  # first column: C e_0
    m = kernel.size
    idx = (np.arange(m)[:, None] - np.arange(m)[None, :]) % m
    return col[idx]


def interpolate_periodic(values: np.ndarray, points: int) -> np.ndarray:
    """Trigonometric interpolation of periodic samples on ``M`` points to ``points`` points.

    Exact for band-limited data; used to compare the CL with a network of ``n`` nodes at the
    node positions ``j / n``.  The spectrum is zero-padded (or truncated) symmetrically, so
    ``points`` may be any size; values are returned at ``j / points``, ``j = 0..points-1``.
    """
    import scipy.fft as sfft  # loaded with the continuum model's first use

    values = np.asarray(values, dtype=float)
    m = values.shape[-1]
    spec = sfft.rfft(values, axis=-1)
    out_spec = np.zeros((*values.shape[:-1], points // 2 + 1), dtype=complex)
    keep = min(spec.shape[-1], out_spec.shape[-1])
    out_spec[..., :keep] = spec[..., :keep]
    if m % 2 == 0 and keep == m // 2 + 1 and points > m:
        out_spec[..., m // 2] *= 0.5  # split the Nyquist coefficient symmetrically
    return sfft.irfft(out_spec, n=points, axis=-1) * (points / m)


class ContinuumProblem(TargetFrame):
    r"""The continuum limit of the model on ``modes`` collocation points (Fourier modes).

    $$\partial_t u(t, x) = \omega + \int_0^1 W(x, y) \sin(u(t, y) - u(t, x) + \sigma)\,dy
      + b_1 (\hat u - u) + b_3 (\hat u - u)^3 ,$$

    with the box kernel $W(x, y) = 1$ for $|x - y| \le \kappa$ on the circle (or another
    kernel) and the target $\hat u(t, x) = 2\pi q x + \Omega t$; integrated as the deviation
    from the target.

    Parameters
    ----------
    params : Params
        Model parameters (``n`` is not used).
    modes : int
        Number of collocation points / Fourier modes ``M``, ``M > 2 q`` and ``M >= 8``.
    backend : str or None
        Kernel backend the solvers evaluate :meth:`rhs` with (default numba when it imports):
        :func:`twistkit.solve.kernels.make_rhs`.  :meth:`rhs` itself is the NumPy reference.
    kernel : CouplingKernel or str, optional
        A translation-invariant coupling kernel (:mod:`twistkit.graphs.coupling_kernels`)
        whose Fourier multipliers ``W_hat(k)`` replace the box's; ``Omega`` becomes
        ``omega + W_hat(q) sin(sigma)``.  Default: the box of half-width ``params.kappa``.

    Examples
    --------
    >>> import twistkit as tk
    >>> prob = ContinuumProblem(tk.Params(q=2, kappa=0.4, b1=0.6, b3=0.5), modes=64)
    >>> prob.n, prob.describe()["model"]
    (64, 'cl')
    """

    node_offset = 0
    space = "x"
    #: Parameters that vary continuously in this model.
    continuous_parameters: tuple[str, ...] = ("b1", "b3", "sigma", "omega", "kappa")

    def __init__(self, params: Params, modes: int = 256, backend: str | None = None,
                 kernel: CouplingKernel | str | None = None):
        self.backend = check_backend(backend)
        if isinstance(modes, bool) or not isinstance(modes, int | np.integer) or modes < 8:
            raise ParameterError("modes", modes, "an integer modes >= 8")
        if modes <= 2 * params.q:
            raise ParameterError("modes", modes, f"modes > 2 q (q = {params.q})")
        self.params = params
        self.modes = self.n = int(modes)
        self.x = np.arange(self.modes) / self.modes
        self.theta = 2 * np.pi * params.q * self.x
        self.coupling_kernel: CouplingKernel | None = None
        if kernel is None:
            self.kernel = box_kernel_multipliers(self.modes, params.kappa)
            #: Omega of eq. (8).
            self.Omega = params.Omega
        else:
            self.coupling_kernel = parse_kernel(kernel)
            self.kernel = self.coupling_kernel.multipliers(self.modes)
            self.Omega = params.omega + self.coupling_kernel.omega_shift(params.q, params.sigma)
        self.Omega_D = self.Omega
        #: ``omega - Omega``: the constant term of the vector field in the target frame.
        self.drift = params.omega - self.Omega
        self._eis = np.exp(1j * params.sigma)
        self.target_residual = 0.0
        self._cmat: np.ndarray | None = None
        self.symmetry = Symmetry("translation", reflection=bool(params.sigma == 0),
                                 period=0, offset=self.node_offset)

    def convolve(self, z: np.ndarray) -> np.ndarray:
        """``int_{x-kappa}^{x+kappa} z(y) dy`` on the grid (last axis)."""
        import scipy.fft as sfft  # loaded with the continuum model's first use

        return sfft.ifft(sfft.fft(z, axis=-1) * self.kernel, axis=-1)

    def rhs(self, t: float, v: np.ndarray) -> np.ndarray:
        """``dv/dt`` for the periodic part ``v`` on the grid (NumPy; ``(..., M)`` arrays)."""
        p = self.params
        z = np.exp(1j * (self.theta + v))
        return feedback_field(v, z, self.convolve(z), self._eis, self.drift, p.b1, p.b3)

    def jvp(self, v: np.ndarray, dv: np.ndarray) -> np.ndarray:
        """``J(v) dv`` by two FFT convolutions (:func:`~twistkit.models.base.feedback_jvp`)."""
        p = self.params
        z = np.exp(1j * (self.theta + v))
        return feedback_jvp(v, z, self.convolve(z), self.convolve(z * dv), dv, self._eis,
                            p.b1, p.b3)

    def jacobian(self, v: np.ndarray | None = None, rows: int | None = None) -> np.ndarray:
        """Dense Jacobian at ``v`` (default the twisted state), O(M^2).

        With ``C`` the real circulant matrix of the convolution (:func:`convolution_matrix`)
        and ``dz_j / dv_j = i z_j``:
        ``dF_m/dv_j = Re(e^{i sigma} conj(z_m) C_mj z_j) - delta_mj [Re(e^{i sigma}
        conj(z_m) (C z)_m) + b1 + 3 b3 v_m^2]`` (tested against :meth:`jvp` and finite
        differences).  ``rows`` (default all): only the first ``rows`` rows, shape
        ``(rows, M)``.
        """
        p = self.params
        v = np.zeros(self.n) if v is None else np.asarray(v, dtype=float)
        k = self.n if rows is None else int(rows)
        z = np.exp(1j * (self.theta + v))
        if self._cmat is None:
            self._cmat = convolution_matrix(self.kernel)
        cmat = self._cmat[:k]
        zk = np.conj(z[:k])
        jac = np.real(self._eis * zk[:, None] * cmat * z[None, :])
        diag = np.real(self._eis * zk * (cmat @ z)) + p.b1 + 3 * p.b3 * v[:k] ** 2
        jac[np.arange(k), np.arange(k)] -= diag
        return jac

    def circulant_row(self) -> np.ndarray | None:
        """The grid convolution as offset weights ``w(d)`` with ``S_k = (1/M) sum_d w(d)
        z_{k+d}`` (``w(d) = M ifft(K)_d``; ``K`` is even), so the twisted state's spectrum on
        the grid is :func:`twistkit.theory.spectrum.circulant_eigenvalues` of it (exact for
        the modes the grid resolves)."""
        return self.n * np.real(np.fft.ifft(self.kernel))

    def with_params(self, params: Params) -> ContinuumProblem:
        """The same discretisation (modes, backend, kernel) at other parameters."""
        return ContinuumProblem(params, self.modes, self.backend, kernel=self.coupling_kernel)

    def jacobian_operator(self, v: np.ndarray | None = None) -> LinearOperator:
        """The Jacobian at ``v`` as a matrix-free operator (O(M log M) per product)."""
        return jacobian_operator(self, v)

    # target(t) = 2 pi q x + Omega t (eq. (7)), to_phase, from_phase: TargetFrame.

    def initial_deviation(self, seed: int) -> np.ndarray:
        """Random initial state, uniform on ``[-pi, pi]`` per grid point (as the KM).

        This is not smooth; the CL's spectral accuracy needs a smooth profile, so pass one
        explicitly (``simulate(..., v0=...)``) for convergence studies.
        """
        rng = np.random.default_rng(seed)
        return rng.uniform(-np.pi, np.pi, size=self.modes)

    def kernel_spec(self) -> KernelSpec | None:
        """The kernel's convolution on the grid as a circulant row ``r_d = ifft(K)_{-d}``
        (real, exact to rounding), ``scale = 1``, with the Fourier multipliers ``K`` for the
        FFT path of large grids."""
        row = np.real(np.fft.ifft(self.kernel))
        m = self.modes
        w = row[(-np.arange(m)) % m]
        return build_kernel_spec(CouplingLayout(CIRCULANT, m, w=w, fourier=self.kernel), 1.0,
                                 self.drift, self.params, self.theta)

    def coords(self) -> dict:
        """Dataset coordinates of the unknowns: the grid ``x = m / M``."""
        return {"x": self.x}

    def describe(self) -> dict:
        d = {
            "model": "cl",
            "backend": self.backend,
            "modes": self.modes,
            "Omega": self.Omega,
            "target_residual": 0.0,
            "target_exact": True,
            "symmetry": self.symmetry.kind,
        }
        if self.coupling_kernel is not None:
            d["kernel"] = self.coupling_kernel.describe()
        return d

    # ---- solver door (twistkit.solve) -------------------------------------------------
    def feedback_split(self) -> FeedbackSplit | None:
        """``None``: one piece for the solvers (its kernel or its ``rhs``)."""
        return None
    # ---- end of the solver door
