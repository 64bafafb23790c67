"""The problem protocol every model implements, and what models share.

Contract
--------
A *problem* is the mathematics of one model at one parameter point, in the frame of its
twisted target.  Integrators (:mod:`twistkit.solve`), continuation
(:mod:`twistkit.continuation`), steady-state drivers, ensembles, sweeps and basin sampling
(:mod:`twistkit.experiments`) take a problem and use only what :class:`Problem` lists; they
never look at which model it is.

``n``
    number of unknowns (oscillators of the network, collocation points of the CL).
``params``, ``backend``
    the validated :class:`~twistkit.params.Params` and the name of the kernel backend the
    solvers should evaluate ``rhs`` with (:func:`twistkit.solve.kernels.make_rhs`).
``rhs(t, y)``
    ``dy/dt`` of the deviation ``y = u - hat u(t)`` from the target orbit (the NumPy
    reference; works on ``(..., n)`` stacks).
``jacobian(y, rows)``, ``jacobian_operator(y)``
    ``d rhs / d y`` as a dense array (small ``n``; with ``rows`` only its first ``rows``
    rows, which continuation's symmetry-reduced solves read) and as a
    :class:`scipy.sparse.linalg.LinearOperator` (any ``n``; one coupling product per
    application).
``kernel_spec()``
    a :class:`KernelSpec` for the compiled backends, or ``None`` when the model has no
    compiled kernel (the solvers then use ``rhs``).
``describe()``
    a JSON-serialisable description (stored in every output's provenance).
``to_phase(t, y)``, ``from_phase(t, u)``, ``target(t)``
    the target frame.
``initial_deviation(seed)``
    the model's random initial state.
``symmetry``
    a :class:`Symmetry`: the translation group of the ring / circle and, at ``sigma = 0``,
    the reflection.
``node_offset``, ``space``, ``coords()``, ``x``, ``theta``
    how the unknowns are labelled (nodes ``k = 1..n`` of the network, points ``x = m/M`` of
    the CL) for estimators and datasets; their positions ``x`` on the circle (mod 1) and
    the target's phase offsets ``theta`` (``2 pi q x``), from which continuation builds its
    phase conditions and the mode-q amplitude.
``circulant_row()``
    the offset weights of a circulant coupling (the exact twisted-state spectrum by FFT), or
    ``None``.
``with_params(params)``, ``continuous_parameters``
    the same model at other parameters, and which parameters vary continuously in it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from twistkit.graphs.couplings import CIRCULANT, COMPLETE, DENSE, RING
from twistkit.params import Params

if TYPE_CHECKING:  # SciPy's sparse linear algebra loads only when an operator is built
    from scipy.sparse.linalg import LinearOperator

__all__ = [
    "Problem",
    "KernelSpec",
    "Symmetry",
    "TargetFrame",
    "feedback_field",
    "feedback_jvp",
    "build_kernel_spec",
    "CouplingLayout",
    "twisted_factor",
    "RING",
    "COMPLETE",
    "CIRCULANT",
    "DENSE",
    "KIND_NAMES",
    "FeedbackSplit",
]

# kinds of KernelSpec (the compiled kernels in twistkit.solve.kernels._numba switch on them)
KIND_NAMES = {RING: "ring", COMPLETE: "complete", CIRCULANT: "circulant", DENSE: "dense"}


@dataclass
class KernelSpec:
    """Flat description of a problem for the compiled kernels.

    ``ipar = [kind, p, n]``, ``fpar = [scale, drift, b1, b3, cos sigma, sin sigma]``,
    ``theta`` the target's phase offsets (``n`` values), or for the q-twisted target of a
    network the single value ``2 pi q`` (:func:`twisted_factor`), from which the kernels
    generate ``theta_i = ((i + 1) 2 pi q) / n`` with the same two roundings as
    :attr:`KuramotoProblem.theta <twistkit.models.network.KuramotoProblem.theta>` (8 bytes per
    node less to keep and to read at every evaluation), ``w`` the circulant row /
    flattened dense matrix (empty for ring and complete), ``fourier`` the Fourier
    multipliers of a circulant coupling in FFT order when it is cheaper to apply by FFT (the
    CL), else ``None``.  The right-hand side it describes is

        f_i(v) = drift - b1 v_i - b3 v_i^3 + scale * Im(exp(-i(u_i - sigma)) S_i),
        u_i = theta_i + v_i,   S_i = sum_j w_ij exp(i u_j).

    Parameters
    ----------
    ipar : ndarray of int
        ``[kind, p, n]``.
    fpar : ndarray of float
        ``[scale, drift, b1, b3, cos sigma, sin sigma]``.
    theta : ndarray
        The target's phase offsets, shape ``(n,)``, or ``[2 pi q]`` (generated offsets).
    w : ndarray
        Circulant row or flattened dense matrix (empty for ring and complete).
    fourier : ndarray, optional
        Fourier multipliers in FFT order, when applied by FFT.

    Examples
    --------
    >>> import twistkit as tk
    >>> spec = tk.ModelSpec("km").build(tk.Params(n=50, q=1, kappa=0.2, b1=0.5)).kernel_spec()
    >>> spec.kind, spec.n
    ('ring', 50)
    """

    ipar: np.ndarray
    fpar: np.ndarray
    theta: np.ndarray
    w: np.ndarray
    fourier: np.ndarray | None = None

    def __post_init__(self) -> None:
        # the kernels read theta without bounds checks: n offsets, or the one value 2 pi q
        if self.theta.ndim != 1 or self.theta.shape[0] not in (1, self.n):
            raise ValueError(f"KernelSpec.theta has shape {self.theta.shape}: it must hold "
                             f"n = {self.n} offsets or the one value 2 pi q")

    @property
    def n(self) -> int:
        return int(self.ipar[2])

    @property
    def kind(self) -> str:
        return KIND_NAMES[int(self.ipar[0])]

    @property
    def quadratic(self) -> bool:
        """The compiled loop applies the coupling in O(n^2) (circulant row or dense)."""
        return int(self.ipar[0]) in (CIRCULANT, DENSE)

    def args(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return self.ipar, self.fpar, self.theta, self.w


def twisted_factor(q: float) -> float:
    """``2 pi q``: the q-twisted target's offsets are ``theta_k = (k * 2 pi q) / n``.

    Examples
    --------
    >>> twisted_factor(1) == 2 * np.pi
    True
    """
    return 2 * np.pi * q


@dataclass(frozen=True)
class CouplingLayout:
    """How a coupling is laid out for the compiled kernels: its ``kind`` (``RING``,
    ``COMPLETE``, ``CIRCULANT``, ``DENSE``), the number of unknowns ``n``, the ring's
    neighbour count ``p``, the circulant row or flattened dense matrix ``w`` (``None`` for
    ring and complete) and the Fourier multipliers ``fourier`` of a coupling applied by FFT.

    Examples
    --------
    >>> CouplingLayout(RING, 10, p=4).n
    10
    """

    kind: int
    n: int
    p: int = 0
    w: np.ndarray | None = None
    fourier: np.ndarray | None = None


def build_kernel_spec(layout: CouplingLayout, scale: float, drift: float, params: Params,
                      theta: np.ndarray) -> KernelSpec:
    """Assemble a :class:`KernelSpec` (used by the models' ``kernel_spec``).

    Examples
    --------
    >>> spec = build_kernel_spec(CouplingLayout(RING, 10, p=4), 0.1, 0.0, Params(n=10),
    ...                          np.array([2 * np.pi]))
    >>> spec.kind, spec.n
    ('ring', 10)
    """
    fpar = np.array(
        [scale, drift, params.b1, params.b3, np.cos(params.sigma), np.sin(params.sigma)],
        dtype=float,
    )
    w, fourier = layout.w, layout.fourier
    return KernelSpec(
        ipar=np.array([layout.kind, layout.p, layout.n], dtype=np.int64),
        fpar=fpar,
        theta=np.ascontiguousarray(theta, dtype=float),
        w=np.ascontiguousarray(np.zeros(0) if w is None else w, dtype=float).ravel(),
        fourier=None if fourier is None else np.ascontiguousarray(fourier),
    )


def feedback_field(
    v: np.ndarray, z: np.ndarray, sums: np.ndarray, eis: complex, drift: float, b1: float,
    b3: float,
) -> np.ndarray:
    """Eqs. (1) and (6) in the frame of the target, given the coupling sums.

    ``dv/dt = drift + Im(conj(z) e^{i sigma} sums) - b1 v - b3 v^3`` with ``z = exp(i u)``
    and ``sums`` the graph's (KM) or the box kernel's (CL) weighted sums of ``z``:
    ``Im(exp(-i (u_k - sigma)) S_k) = (1/n) sum_j w_kj sin(u_j - u_k + sigma)``.  The KM and
    the CL share this one implementation; only ``sums`` differs.
    """
    out = np.imag(np.conj(z) * sums * eis) + drift
    if b1:
        out -= b1 * v
    if b3:
        out -= b3 * v * v * v
    return out


def feedback_jvp(
    v: np.ndarray, z: np.ndarray, sums: np.ndarray, sums_dz: np.ndarray, dv: np.ndarray,
    eis: complex, b1: float, b3: float,
) -> np.ndarray:
    """Directional derivative of :func:`feedback_field` at ``v`` along ``dv``.

    With ``dz = i z dv`` and ``sums_dz`` the coupling sums of ``z dv`` (so that the sums of
    ``dz`` are ``i sums_dz``),
    ``d/de Im(conj(z) e^{i sigma} S) = Re(conj(z) e^{i sigma} sums_dz) - dv Re(conj(z)
    e^{i sigma} sums)``, and the feedback contributes ``-(b1 + 3 b3 v^2) dv``.
    """
    a = np.conj(z) * eis
    return np.real(a * sums_dz) - dv * np.real(a * sums) - (b1 + 3 * b3 * v * v) * dv


@dataclass(frozen=True)
class Symmetry:
    """The symmetry a model has, in the frame of the target.

    Attributes
    ----------
    kind : str
        ``"ring-shift"`` (the network on a circulant graph: ``v_k -> v_{k+1}`` maps
        solutions to solutions), ``"translation"`` (the CL: ``v(x) -> v(x + a)`` for every
        ``a``) or ``"none"`` (a graph without the shift symmetry).
    reflection : bool
        ``sigma = 0``: ``v_k -> -v_{-k}`` (``v(x) -> -v(-x)``) maps solutions to solutions.
    period : int
        Number of nodes of the discrete group (``n``), 0 for a continuous one.
    offset : int
        Label of the first unknown (1 for nodes ``k = 1..n``, 0 for points ``x = m / M``);
        the reflection fixes label 0.
    """

    kind: str
    reflection: bool
    period: int = 0
    offset: int = 0
    info: dict[str, Any] = field(default_factory=dict, compare=False)

    def shift(self, v: np.ndarray, s: int = 1) -> np.ndarray:
        """The group action by ``s`` nodes (``s / n`` of the circle): ``v_k -> v_{k+s}``."""
        return np.roll(np.asarray(v), -s, axis=-1)

    def reflect(self, v: np.ndarray) -> np.ndarray:
        """``v_k -> -v_{-k}`` (labels mod ``n``; label 0, i.e. node ``n`` or ``x = 0``, fixed)."""
        v = np.asarray(v)
        return -np.roll(v[..., ::-1], 1 - 2 * self.offset, axis=-1)

    def generator(self, v: np.ndarray) -> np.ndarray:
        """Tangent of the group orbit at ``v``: the spectral derivative ``dv/dx`` (per unit
        of ``x``), the direction a phase condition must remove."""
        v = np.asarray(v, dtype=float)
        m = v.shape[-1]
        k = np.fft.fftfreq(m, d=1.0 / m)
        if m % 2 == 0:
            k[m // 2] = 0.0
        return np.real(np.fft.ifft(2j * np.pi * k * np.fft.fft(v, axis=-1), axis=-1))


class TargetFrame:
    """The co-moving frame of the twisted target ``hat u = theta + Omega_D t``.

    Subclasses set ``theta`` (``2 pi q x`` on their nodes) and ``Omega_D``.
    """

    theta: np.ndarray
    Omega_D: float

    def target(self, t: float | np.ndarray) -> np.ndarray:
        """``hat u(t) = theta + Omega_D t``, shape ``(..., n)`` (eqs. (3), (7))."""
        t = np.asarray(t, dtype=float)
        return self.theta + self.Omega_D * t[..., None]

    def to_phase(self, t: np.ndarray | float, v: np.ndarray) -> np.ndarray:
        """Unwrapped phases ``u = v + hat u(t)``."""
        return np.asarray(v) + self.target(t)

    def from_phase(self, t: np.ndarray | float, u: np.ndarray) -> np.ndarray:
        """Deviation ``v = u - hat u(t)``."""
        return np.asarray(u) - self.target(t)


def jacobian_operator(problem: Any, v: np.ndarray | None = None) -> LinearOperator:
    """``d rhs / d v`` at ``v`` as a matrix-free operator over ``problem.jvp``."""
    from scipy.sparse.linalg import LinearOperator  # SciPy's linear algebra: only here

    v = np.zeros(problem.n) if v is None else np.asarray(v, dtype=float)
    jvp = problem.jvp

    def matvec(x: np.ndarray) -> np.ndarray:
        return jvp(v, np.asarray(x, dtype=float).ravel())

    return LinearOperator((problem.n, problem.n), matvec=matvec, dtype=float)


@runtime_checkable
class Problem(Protocol):
    """What every model offers (see the module docstring for the contract).

    A structural type: :class:`~twistkit.models.network.KuramotoProblem` and
    :class:`~twistkit.models.continuum.ContinuumProblem` follow it, and so does any new model
    (the architecture page).  Algorithms (integrators, spectra, sweeps) see a model only
    through these members.

    A protocol: models are built by :meth:`twistkit.models.spec.ModelSpec.build`.

    Attributes
    ----------
    n : int
        Dimension of the state (nodes of the KM, collocation points of the CL).
    params : Params
        The model parameters.
    backend : str
        Kernel backend the solvers evaluate the right-hand side with.
    node_offset : int
        Index of the first node (1 for the KM, 0 for the CL grid).
    space : str
        Name of the spatial coordinate (``"node"`` or ``"x"``).
    symmetry : Symmetry
        The continuous symmetry of the model (the rotation of all phases).
    continuous_parameters : tuple of str
        The parameters the model varies continuously (continuation refuses the others).
    Omega_D, target_residual : float
        Rotation speed of the target orbit, and its residual (0 when it is exact).
    x, theta : ndarray
        Positions of the unknowns on the circle ``[0, 1]`` (mod 1) and the target's phase
        offsets there.

    Examples
    --------
    >>> import numpy as np
    >>> import twistkit as tk
    >>> prob = tk.ModelSpec("km").build(tk.Params(n=64, q=1, kappa=0.3, b1=0.5, b3=0.5))
    >>> prob.n, bool(np.abs(prob.rhs(0.0, np.zeros(prob.n))).max() < 1e-12)  # exact target
    (64, True)
    >>> prob.jacobian().shape
    (64, 64)
    """

    n: int
    params: Params
    backend: str
    node_offset: int
    space: str
    symmetry: Symmetry
    continuous_parameters: tuple[str, ...]
    Omega_D: float
    target_residual: float

    def rhs(self, t: float, v: np.ndarray) -> np.ndarray: ...

    def jvp(self, v: np.ndarray, dv: np.ndarray) -> np.ndarray: ...

    @property
    def x(self) -> np.ndarray: ...

    @property
    def theta(self) -> np.ndarray: ...

    def jacobian(self, v: np.ndarray | None = None, rows: int | None = None) -> np.ndarray: ...

    def jacobian_operator(self, v: np.ndarray | None = None) -> LinearOperator: ...

    def kernel_spec(self) -> KernelSpec | None: ...

    def describe(self) -> dict[str, Any]: ...

    def target(self, t: float | np.ndarray) -> np.ndarray: ...

    def to_phase(self, t: np.ndarray | float, v: np.ndarray) -> np.ndarray: ...

    def from_phase(self, t: np.ndarray | float, u: np.ndarray) -> np.ndarray: ...

    def initial_deviation(self, seed: int) -> np.ndarray: ...

    def coords(self) -> dict[str, Any]: ...

    def circulant_row(self) -> np.ndarray | None: ...

    def with_params(self, params: Params) -> Problem: ...

    # ---- solver door (twistkit.solve): the members the SDE, DDE and ODE solvers use --------
    def feedback_split(self) -> FeedbackSplit | None:
        """The right-hand side as coupling, forcing and per-node feedback, or ``None``.

        ``None``: the problem is one piece (the solvers evaluate its ``kernel_spec()`` or
        ``rhs``; the DDE solver splits off the feedback with ``with_params``).  A
        :class:`FeedbackSplit` (frequency offsets, partial control): the solvers evaluate
        the coupling with its compiled kernel and add the rest.
        """
        ...
    # ---- end of the solver door


# ---- solver door (twistkit.solve): how a perturbed model presents itself to the solvers ----
@dataclass(frozen=True)
class FeedbackSplit:
    """A right-hand side ``dv/dt = coupling(v) + forcing - gain1 v - gain3 v^3``.

    What :meth:`Problem.feedback_split` returns for a model whose feedback acts on a node
    subset or whose frequencies differ (:class:`~twistkit.models.perturbations.PerturbedProblem`).

    Attributes
    ----------
    coupling : Problem
        The model without feedback (``b1 = b3 = 0``: same graph, backend and target orbit),
        with its compiled kernel.
    gain1, gain3 : ndarray
        The per-node gains of the linear and the cubic feedback.
    forcing : ndarray
        The constant drift (frequency offsets in the frame of the target).
    whole : Problem or None
        The model with the feedback on every node (the gains uniform): then
        ``dv/dt = whole(v) + forcing``, with the whole model's compiled kernel.

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> from twistkit.models.perturbations import PerturbedProblem
    >>> base = tk.KuramotoProblem(tk.Params(n=8, kappa=0.25, b1=0.5))
    >>> split = PerturbedProblem(base, mask=np.arange(8) % 2 == 0).feedback_split()
    >>> split.gain1.tolist()[:2], split.whole is None
    ([0.5, 0.0], True)
    """

    coupling: Problem
    gain1: np.ndarray
    gain3: np.ndarray
    forcing: np.ndarray
    whole: Problem | None = None
# ---- end of the solver door
