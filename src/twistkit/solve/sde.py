"""Additive-noise SDEs ``dv = f(v) dt + sqrt(2 D) dW`` for the KM and CL problems.

Schemes (fixed step ``h``; ``dW`` and ``dZ = int_t^{t+h} (W_s - W_t) ds`` per component)
------------------------------------------------------------------------------------------
``sra1`` (default)
    Rößler's SRA1 (SIAM J. Numer. Anal. 48 (2010) 922, table 1, additive noise): strong
    order 1.5, weak order 2, two drift evaluations per step.  For a constant diffusion
    ``g = sqrt(2D)`` its stochastic stages reduce to
    ``H = y + (3/4) h f(y) + (3/2) g dZ/h`` and
    ``y+ = y + h (f(y)/3 + 2 f(H)/3) + g dW``.
``heun``
    stochastic Heun (Kloeden & Platen, sec. 15.1): strong order 1 and weak order 2 for
    additive noise, two evaluations per step.
``euler``
    Euler-Maruyama: strong order 1 for additive noise, weak order 1 (reference).

The increments are exact in law: ``dW = sqrt(h) U1``, ``dZ = h^{3/2} (U1 + U2/sqrt(3))/2``
with independent standard normals ``U1, U2`` (``Var dZ = h^3/3``, ``Cov(dW, dZ) = h^2/2``),
drawn step by step as ``(U1, U2)`` rows of ``n`` (``U1`` only for ``heun`` and ``euler``)
from the compiled xoshiro256++ and ziggurat generator of
:mod:`twistkit.solve.kernels._normals` seeded with ``seed``: the compiled stepper draws them
inside the step, the NumPy stepper in chunks, the same numbers in the same order, so a run
is reproducible for a fixed seed whatever the chunking and the path.

Why not a library: ``sdeint``'s loops take a dense ``n x n`` diffusion (its ``itoSRI2`` is
O(n^2) per step in the repeated integrals), ``diffrax`` needs JAX and ``torchsde`` needs
PyTorch: heavy dependencies for a two-stage scheme.  The compiled loop here calls the fused
right-hand side of ``dop853-numba`` directly; problems without a compiled kernel go through
``problem.rhs`` (NumPy).  A problem in pieces (frequency offsets, partial control:
``feedback_split()``) is integrated as its whole model plus the offsets as a forcing when
every node is controlled, else as the coupling's compiled kernel plus the per-node feedback
(:func:`sde_form`).

:class:`SDESolver` is the registered solver object (``sde-sra1``, ``sde-heun``,
``sde-euler``): it reads the noise intensity and the step from the run's
:class:`~twistkit.models.perturbations.Perturbations`, seeds the noise from the run's seed
(:func:`noise_seed`) and integrates on the output times of the run.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from twistkit.errors import ParameterError
from twistkit.guards import MIN_S_PER_OSC_EVAL, RUNAWAY_S, require_time
from twistkit.models.base import KernelSpec
from twistkit.params import RunSettings
from twistkit.solve.forms import FunctionProblem, split_rhs
from twistkit.solve.kernels.policy import O_N2_LIMIT
from twistkit.solve.options import BuildPolicy
from twistkit.solve.solution import DIVERGED_BOUND as _DIVERGED_BOUND
from twistkit.solve.solution import Solution, Status, diverged_message
from twistkit.solve.solver import Integrable, Progress, Solver, SolverKind, equispaced, on_times

if TYPE_CHECKING:
    from twistkit.models.perturbations import Perturbations

__all__ = ["check_sde_cost", "SCHEMES", "SDEOptions", "SDESolver", "solve_sde", "sde_steps",
           "sde_form", "noise_seed", "increments", "normals_from_increments",
           "coarsen_increments", "STABILITY_LIMIT", "DIVERGED_BOUND", "decay_rate",
           "check_stability"]

#: Implemented schemes (see the module docstring).
SCHEMES = ("sra1", "heun", "euler")
_SCHEME_ID = {"euler": 0, "heun": 1, "sra1": 2}
#: ``h |Re lambda|`` beyond which the drift part of a scheme amplifies the mode ``lambda``:
#: Euler's ``1 + z`` and the ``1 + z + z^2/2`` of Heun and SRA1 (``H = y + 3/4 h f``,
#: ``y+ = y + h (f(y)/3 + 2 f(H)/3)``) both have the real stability interval ``[-2, 0]``,
#: and their stability regions lie in ``Re z >= -2``.
STABILITY_LIMIT = {"euler": 2.0, "heun": 2.0, "sra1": 2.0}
#: A deviation beyond this many radians ends a fixed-step run with ``Status.DIVERGED``
#: (:data:`twistkit.solve.solution.DIVERGED_BOUND`, the one bound of every solver): the
#: bounded coupling and the restoring feedback keep a resolved run far below it, an unstable
#: explicit step grows geometrically through it.
DIVERGED_BOUND = _DIVERGED_BOUND
#: Power iterations of :func:`decay_rate`.
_RATE_ITERATIONS = 40
#: Standard normals drawn per chunk (memory bound of the noise buffer, 2 x 8 bytes each).
CHUNK_NUMBERS = 1 << 20


def _multiple(x: float, h: float) -> int | None:
    k = round(x / h)
    return int(k) if k >= 1 and abs(k * h - x) <= 1e-9 * max(x, h) else None


@dataclass(frozen=True)
class SDEOptions:
    """Settings of :func:`solve_sde`.

    Parameters
    ----------
    t_end : float
        Final time ``> 0``, an integer multiple of ``dt``.
    dt : float
        Fixed step ``> 0``.
    D : float
        Noise intensity ``>= 0``: every component gets ``sqrt(2 D) dW``.
    seed : int
        Seed of the noise generator (``>= 0``; :mod:`twistkit.solve.kernels._normals`).
    save_every : float
        Output interval, an integer multiple of ``dt``, ``<= t_end``.
    scheme : {"sra1", "heun", "euler"}

    Examples
    --------
    >>> SDEOptions(t_end=1.0, dt=0.01, D=0.1).n_steps
    100
    """

    t_end: float
    dt: float = 0.01
    D: float = 0.0
    seed: int = 0
    save_every: float = 1.0
    scheme: str = "sra1"

    def __post_init__(self) -> None:
        def num(name, positive):
            v = getattr(self, name)
            try:
                x = float(v)
            except (TypeError, ValueError):
                raise ParameterError(name, v, "a finite number", "not a number") from None
            if isinstance(v, bool) or not math.isfinite(x) or (x <= 0 if positive else x < 0):
                rel = ">" if positive else ">="
                raise ParameterError(name, v, f"a finite number {name} {rel} 0")
            object.__setattr__(self, name, x)

        num("t_end", True)
        num("dt", True)
        num("D", False)
        num("save_every", True)
        if self.dt > self.t_end or _multiple(self.t_end, self.dt) is None:
            raise ParameterError("dt", self.dt, f"t_end/dt an integer (t_end = {self.t_end:g})")
        if self.save_every > self.t_end or _multiple(self.save_every, self.dt) is None:
            raise ParameterError("save_every", self.save_every,
                                 f"a multiple of dt = {self.dt:g} and <= t_end")
        s = self.seed
        if isinstance(s, bool) or not isinstance(s, int | np.integer) or s < 0:
            raise ParameterError("seed", s, "an integer seed >= 0")
        object.__setattr__(self, "seed", int(s))
        if self.scheme not in SCHEMES:
            raise ParameterError("scheme", self.scheme, "one of " + ", ".join(SCHEMES), "unknown")

    @property
    def n_steps(self) -> int:
        return round(self.t_end / self.dt)  # an integer multiple, checked in __post_init__

    @property
    def stride(self) -> int:
        """Steps between saved states."""
        return round(self.save_every / self.dt)

    def t_eval(self) -> np.ndarray:
        """Saved times ``0, save_every, ...`` (and ``t_end`` if it is not among them)."""
        k = np.arange(0, self.n_steps + 1, self.stride)
        if k[-1] != self.n_steps:
            k = np.append(k, self.n_steps)
        return k * self.dt

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


# ----------------------------------------------------------------------------- increments
def increments(U: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """``(dW, dZ)`` from standard normals ``U`` of shape ``(steps, 2, n)``."""
    U = np.asarray(U, dtype=float)
    dW = math.sqrt(h) * U[:, 0]
    dZ = 0.5 * h**1.5 * (U[:, 0] + U[:, 1] / math.sqrt(3.0))
    return dW, dZ


def normals_from_increments(dW: np.ndarray, dZ: np.ndarray, h: float) -> np.ndarray:
    """The inverse of :func:`increments`: ``U`` of shape ``(steps, 2, n)``."""
    dW = np.asarray(dW, dtype=float)
    u1 = dW / math.sqrt(h)
    u2 = math.sqrt(3.0) * (2.0 * np.asarray(dZ, dtype=float) / h**1.5 - u1)
    return np.ascontiguousarray(np.stack([u1, u2], axis=1))


def coarsen_increments(dW: np.ndarray, dZ: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """The same Brownian path on steps ``2 h``: pairs of fine steps joined exactly.

    ``dW_c = dW_1 + dW_2`` and ``dZ_c = dZ_1 + dZ_2 + h dW_1`` (the second half integrates
    ``W_s - W_t = (W_s - W_{t+h}) + dW_1``).  An odd last step is dropped.
    """
    k = (len(dW) // 2) * 2
    w1, w2 = dW[0:k:2], dW[1:k:2]
    return w1 + w2, dZ[0:k:2] + dZ[1:k:2] + h * w1


_NOISE_STREAM = 0x6E6F697365  # "noise": keeps the noise apart from the initial condition


def noise_seed(seed: int, step0: int = 0) -> int:
    """Seed of the noise of a run of ``seed`` from step ``step0`` on (a ``SeedSequence`` of
    both, so it is independent of the initial condition drawn with ``seed``).

    Examples
    --------
    >>> noise_seed(1, 0) == noise_seed(1, 0) != noise_seed(1, 100)
    True
    """
    ss = np.random.SeedSequence([int(seed), _NOISE_STREAM, int(step0)])
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))


def sde_form(problem: Integrable) -> tuple[Integrable, np.ndarray | None]:
    """The drift the SDE schemes integrate: ``(problem, forcing)`` with ``forcing`` a constant
    added to the problem's right-hand side (``None``: none).

    A problem in pieces (``feedback_split()``) is its whole model plus the frequency offsets
    when every node is controlled (the whole model's compiled kernel), else the coupling's
    compiled kernel plus offsets and per-node feedback (:func:`~twistkit.solve.forms.split_rhs`).

    Examples
    --------
    >>> import twistkit as tk
    >>> prob = tk.KuramotoProblem(tk.Params(n=8, kappa=0.25))
    >>> sde_form(prob) == (prob, None)
    True
    """
    split = problem.feedback_split()
    if split is None:
        return problem, None
    if split.whole is not None:
        return split.whole, split.forcing
    return FunctionProblem(split_rhs(split), problem.n), None


def _spec(problem: Integrable) -> KernelSpec | None:
    """The problem's KernelSpec, or None (no compiled kernel, O(n^2) coupling at large n)."""
    if problem.backend == "numpy":
        return None
    spec = problem.kernel_spec()
    if spec is None or (spec.quadratic and spec.n > O_N2_LIMIT):
        return None  # the problem's FFT/BLAS rhs is faster than the O(n^2) compiled loop
    return spec


def _compiled_drift(problem: Integrable, n: int) -> Integrable:
    """``problem`` with its compiled right-hand side where the stepper has one (the power
    iteration of :func:`decay_rate` then costs a tenth of the NumPy rhs's time)."""
    spec = _spec(problem)
    if spec is None:
        return problem
    from twistkit.solve.kernels.numba_backend import NumbaRHS

    return FunctionProblem(NumbaRHS(spec), n)


class _Noise:
    """The standard normals of a run, in chunks of steps, from the compiled generator of
    :mod:`twistkit.solve.kernels._normals` seeded with ``seed``.

    With ``draw`` (the compiled stepper) no chunk is filled here: the stepper draws each
    step's normals itself from :attr:`state` into the one row pair of :meth:`next`, the same
    numbers in the same order as the buffers filled for the NumPy stepper, so both give the
    same path for a seed, whatever the chunking.
    """

    def __init__(self, seed: int, shape: tuple[int, int, int], noisy: bool, draw: bool):
        from twistkit.solve.kernels._normals import normal_state

        self.noisy = noisy
        self.draw = draw and noisy
        self.state = normal_state(seed) if noisy else np.zeros(0, dtype=np.uint64)
        rows = (1,) + shape[1:] if self.draw or not noisy else shape
        self.buf = np.zeros(rows)

    def next(self, k: int) -> np.ndarray:
        """The normals of the next ``k`` steps (one row pair when the stepper draws them,
        or for a run without noise: zeros)."""
        if not self.noisy or self.draw:
            return self.buf
        from twistkit.solve.kernels._normals import fill_normals

        fill_normals(self.state, self.buf[:k].reshape(-1))
        return self.buf[:k]

    @property
    def stepper_state(self) -> np.ndarray:
        """The generator state the stepper draws from (empty: it draws nothing)."""
        return self.state if self.draw else np.zeros(0, dtype=np.uint64)


class _Stepper:
    """Advances a state over given increments, saving every ``stride`` steps."""

    def __init__(self, problem: Integrable, n, g, h, scheme, stride, forcing):
        self.problem = problem
        self.spec = _spec(problem)
        self.n, self.g, self.h, self.stride = n, g, h, stride
        self.scheme = _SCHEME_ID[scheme]
        self.forcing = np.zeros(n) if forcing is None else np.ascontiguousarray(forcing, float)
        if self.spec is not None:
            from twistkit.solve.kernels._sde import stage_coefficients
            from twistkit.solve.kernels.numba_backend import Workspace

            self.work = Workspace(n).args()
            self.K = np.zeros((4, n))  # f(y), forcing, noise row, f(stage)
            self.K[1] = self.forcing
            self.a = stage_coefficients(self.scheme, g, h)
            if not np.any(self.forcing):
                self.a[1] = 0.0  # the stage kernel skips a row of weight 0: no forcing row read

    def run(self, y, U, step0, yout, iout, steps=None, rng=None):
        """``steps`` steps (default ``U.shape[0]``) over the standard normals ``U`` (shape
        ``(steps, 1 or 2, n)``, or one row pair reused for every step), or with a non-empty
        generator state ``rng`` (compiled stepper only) over normals drawn step by step."""
        steps = U.shape[0] if steps is None else steps
        if self.spec is not None:
            from twistkit.solve.kernels._sde import sde_chunk

            rng = np.zeros(0, dtype=np.uint64) if rng is None else rng
            return sde_chunk(*self.spec.args(), y, U, steps, rng, self.scheme, self.g,
                             self.h, self.a, step0, self.stride, yout, iout, self.K,
                             *self.work)
        f = self.problem.rhs
        h, g, fo = self.h, self.g, self.forcing
        sh = math.sqrt(h)
        one = U.shape[0] < steps
        for s in range(steps):
            t = (step0 + s) * h
            r = 0 if one else s
            dw = sh * U[r, 0]
            k1 = f(t, y) + fo
            if self.scheme == 0:
                y += h * k1 + g * dw
            elif self.scheme == 1:
                k2 = f(t + h, y + h * k1 + g * dw) + fo
                y += 0.5 * h * (k1 + k2) + g * dw
            else:
                dz = 0.5 * h * sh * (U[r, 0] + U[r, 1] / math.sqrt(3.0))
                k2 = f(t + 0.75 * h, y + 0.75 * h * k1 + 1.5 * g * dz / h) + fo
                y += h * (k1 / 3.0 + 2.0 * k2 / 3.0) + g * dw
            if (step0 + s + 1) % self.stride == 0:
                yout[iout] = y
                iout += 1
                if not np.all(np.isfinite(y)):
                    return iout, False
        return iout, True


def sde_steps(problem: Integrable, y0: np.ndarray, h: float, dW: np.ndarray, dZ: np.ndarray,
              D: float, scheme: str = "sra1", forcing: np.ndarray | None = None) -> np.ndarray:
    """Advance ``y0`` over the given increments and return the final state.

    The low-level entry used by the convergence tests (Brownian path refinement with
    :func:`coarsen_increments`).  ``dW, dZ``: shape ``(steps, n)``.

    Examples
    --------
    >>> import numpy as np
    >>> from twistkit.solve.forms import FunctionProblem
    >>> y = sde_steps(FunctionProblem(lambda t, y: -y, 2), np.ones(2), 0.1, np.zeros((3, 2)),
    ...               np.zeros((3, 2)), 0.0, "euler")
    >>> y.round(3).tolist()
    [0.729, 0.729]
    """
    if scheme not in SCHEMES:
        raise ParameterError("scheme", scheme, "one of " + ", ".join(SCHEMES), "unknown")
    y = np.array(y0, dtype=float)
    n = y.size
    h = float(h)
    st = _Stepper(problem, n, math.sqrt(2.0 * D), h, scheme, 1 << 62, forcing)
    st.run(y, normals_from_increments(dW, dZ, h), 0, np.empty((1, n)), 0)
    return y


def check_sde_cost(n: int, t_end: float, dt: float) -> None:
    """Refuse ``t_end / dt`` steps of ``n`` unknowns if even one evaluation per step (SRA1
    takes two) at :data:`~twistkit.guards.MIN_S_PER_OSC_EVAL` per unknown makes them take
    longer than :data:`~twistkit.guards.RUNAWAY_S` (:func:`~twistkit.guards.require_time`:
    one line naming ``dt``).  :func:`solve_sde` and every noisy point of a sweep's plan
    call it.

    Examples
    --------
    >>> check_sde_cost(1000, 1000.0, 0.01)  # 1e5 steps: fine
    >>> check_sde_cost(1000, 1000.0, 1e-9)  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: dt = 1e-09 is out of proportion: ...
    """
    steps = float(t_end) / float(dt)
    require_time("dt", dt, steps * int(n) * MIN_S_PER_OSC_EVAL,
                 f"{steps:.3g} steps of n = {int(n)}",
                 f"(t_end / dt) * n <= {RUNAWAY_S / MIN_S_PER_OSC_EVAL:.3g}")


def decay_rate(problem: Integrable, n: int) -> float:
    """The fastest linear decay rate ``-Re lambda`` of the target (``v = 0``, ``n`` unknowns),
    ``0`` if none.

    Power iteration on the Jacobian of the drift at ``v = 0`` (central differences of
    ``rhs``; a constant forcing cancels), from a fixed start: the Rayleigh quotient of the
    dominant mode.  For a normal Jacobian (circulant couplings, the q-twisted states of the
    ring and the continuum, symmetric graphs without phase lag) every Rayleigh quotient is
    a mean of the ``Re lambda``, so the estimate never exceeds the true rate and a refusal by
    :func:`check_stability` is never spurious.  For the KM ring it is at most
    ``b1 + 2 * coupling`` (Gershgorin).

    Examples
    --------
    >>> from twistkit.solve.forms import FunctionProblem
    >>> round(decay_rate(FunctionProblem(lambda t, y: -3.0 * y, 4), 4), 6)
    3.0
    """
    x = np.random.default_rng(0).standard_normal(n)
    eps = 1e-6
    rate = 0.0
    with np.errstate(all="ignore"):
        for _ in range(_RATE_ITERATIONS):
            nx = float(np.linalg.norm(x))
            if not nx > 0 or not math.isfinite(nx):
                return 0.0
            x /= nx
            jx = (np.asarray(problem.rhs(0.0, eps * x)) - np.asarray(problem.rhs(0.0, -eps * x)))
            jx = jx / (2 * eps)
            rate = -float(x @ jx)
            x = jx
    return rate if math.isfinite(rate) and rate > 0 else 0.0


def check_stability(problem: Integrable, n: int, dt: float, scheme: str) -> None:
    """Refuse a step ``dt`` whose ``dt * decay_rate`` exceeds the scheme's
    :data:`STABILITY_LIMIT` (the scheme amplifies the fastest decaying mode of the target:
    the run would return garbage).

    Examples
    --------
    >>> from twistkit.solve.forms import FunctionProblem
    >>> check_stability(FunctionProblem(lambda t, y: -y, 3), 3, 0.5, "sra1")
    >>> check_stability(FunctionProblem(lambda t, y: -y, 3), 3, 2.5, "sra1")
    ... # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: dt = 2.5 is outside the stability region: ...
    """
    rate = decay_rate(problem, n)
    limit = STABILITY_LIMIT[scheme]
    if dt * rate > limit:
        raise ParameterError(
            "dt", dt, f"dt <= {limit:g} / {rate:.3g} = {limit / rate:.3g} (the fastest linear "
            f"decay rate of the target is {rate:.3g}; {scheme} is stable for dt * rate <= "
            f"{limit:g})", "outside the stability region")


def solve_sde(problem: Integrable, y0: np.ndarray, options: SDEOptions, *,
              forcing: np.ndarray | None = None, progress: Progress | None = None) -> Solution:
    """Integrate ``dv = (f(v) + forcing) dt + sqrt(2 D) dW`` with a fixed-step scheme.

    Parameters
    ----------
    problem : Integrable
        A twistkit problem (:class:`twistkit.KuramotoProblem`, :class:`twistkit.ContinuumProblem`,
        a perturbed model: :func:`sde_form`) or a
        :class:`~twistkit.solve.forms.FunctionProblem`; its compiled kernel is used when it
        has one.
    y0 : ndarray, shape (n,)
        Initial deviation.
    options : SDEOptions
    forcing : ndarray, optional
        A constant drift added to ``f`` (e.g. frequency offsets ``delta_omega``).
    progress : callable, optional
        Called with the time reached after each chunk.

    Returns
    -------
    Solution
        States at :meth:`SDEOptions.t_eval`; ``method = "sde-<scheme>"``; ``extra`` holds
        ``dt``, ``D``, ``seed`` and ``compiled``.  A non-finite state stops the run with
        ``Status.NONFINITE``; a deviation beyond :data:`DIVERGED_BOUND` ends it with
        ``Status.DIVERGED`` (the outputs before it are kept).

    Raises
    ------
    ParameterError
        Naming ``dt``: a step outside the scheme's stability region
        (:func:`check_stability`) or out of proportion (:func:`check_sde_cost`).

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> prob = tk.KuramotoProblem(tk.Params(n=50, kappa=0.3, b1=0.5))
    >>> sol = solve_sde(prob, np.zeros(50), SDEOptions(t_end=2.0, dt=0.01, D=1e-3, seed=1))
    >>> sol.y.shape, sol.success
    ((3, 50), True)
    """
    if not isinstance(options, SDEOptions):
        raise TypeError("options must be an SDEOptions")
    start = time.perf_counter()
    y = np.array(y0, dtype=float)
    if y.ndim != 1:
        raise ParameterError("y0", y.shape, "a 1-D initial state")
    n = y.size
    check_sde_cost(n, options.t_end, options.dt)
    if forcing is not None:
        forcing = np.asarray(forcing, dtype=float)
        if forcing.shape != (n,) or not np.all(np.isfinite(forcing)):
            raise ParameterError("forcing", forcing.shape, f"{n} finite values")
    problem, own = sde_form(problem)
    if own is not None:
        forcing = own if forcing is None else own + forcing
    o = options
    check_stability(_compiled_drift(problem, n), n, o.dt, o.scheme)
    t_eval = o.t_eval()
    yout = np.empty((len(t_eval), n))
    yout[0] = y
    h = o.dt
    st = _Stepper(problem, n, math.sqrt(2.0 * o.D), h, o.scheme, o.stride, forcing)
    chunk = max(1, CHUNK_NUMBERS // (2 * n))
    nsteps = o.n_steps
    iout, ok, done = 1, True, 0
    rows = 2 if o.scheme == "sra1" else 1
    noise = _Noise(o.seed, (chunk, rows, n), o.D > 0, draw=st.spec is not None)
    while done < nsteps and ok:
        k = min(chunk, nsteps - done)
        U = noise.next(k)
        with np.errstate(over="ignore", invalid="ignore"):
            iout, ok = st.run(y, U, done, yout, iout, k, noise.stepper_state)
        done += k
        if progress is not None:
            progress(done * h)
    if ok and nsteps % o.stride:  # t_end is not a multiple of save_every
        yout[iout] = y
        iout += 1
    nev = 1 if o.scheme == "euler" else 2
    t_out, y_out = t_eval[:iout], yout[:iout]
    big = float(np.max(np.abs(y_out))) if ok and np.all(np.isfinite(y_out)) else 0.0
    if ok and np.all(np.isfinite(y)) and big > DIVERGED_BOUND:
        first = int(np.argmax(np.max(np.abs(y_out), axis=1) > DIVERGED_BOUND))
        status = Status.DIVERGED
        msg = diverged_message(f"sde-{o.scheme}", big, float(t_out[first]),
                               f"past the bound {DIVERGED_BOUND:g}; or dt = {h:g} is too "
                               "large for the scheme")
        t_out, y_out = t_out[:first], y_out[:first]
    elif ok and np.all(np.isfinite(y)):
        status, msg = Status.SUCCESS, Status.SUCCESS.message
    else:
        status = Status.NONFINITE
        msg = f"{Status.NONFINITE.message} at t = {float(t_out[-1]):g}"
        t_out, y_out = t_out[:-1], y_out[:-1]
    return Solution(
        t=t_out, y=y_out, status=status, message=msg, nfev=nev * done, nsteps=done,
        wall_s=time.perf_counter() - start, method=f"sde-{o.scheme}",
        extra={"dt": h, "D": o.D, "seed": o.seed, "compiled": st.spec is not None},
    )


@dataclass(frozen=True)
class SDESolver(Solver):
    """A fixed-step SDE scheme behind the solver contract (see the module docstring).

    Attributes
    ----------
    scheme : {"sra1", "heun", "euler"}
    noise, dt : float
        Noise intensity ``D`` and step, from the run's perturbations (:meth:`configure`).

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> from twistkit.models.perturbations import Perturbations
    >>> prob = tk.KuramotoProblem(tk.Params(n=20, kappa=0.2, b1=0.5))
    >>> solver = SDESolver().configure(Perturbations(noise=1e-4, dt=0.01))
    >>> sol = solver(prob, np.zeros(20), np.linspace(0.0, 2.0, 3), tk.RunSettings(t_end=2))
    >>> sol.method, sol.t.tolist()
    ('sde-sra1', [0.0, 1.0, 2.0])
    """

    scheme: str = "sra1"
    noise: float = 0.0
    dt: float = 0.01
    kind: ClassVar[SolverKind] = SolverKind.SDE

    def __post_init__(self) -> None:
        if self.scheme not in SCHEMES:
            raise ParameterError("scheme", self.scheme, "one of " + ", ".join(SCHEMES), "unknown")

    @property
    def name(self) -> str:  # type: ignore[override]
        """``sde-<scheme>``."""
        return f"sde-{self.scheme}"

    def configure(self, perturbations: Perturbations | None = None,
                  build: BuildPolicy | None = None) -> Solver:
        """This scheme with the noise intensity and step of ``perturbations``."""
        if perturbations is None:
            return self
        return dataclasses.replace(self, noise=perturbations.noise, dt=perturbations.dt)

    def options(self, t_eval: np.ndarray, settings: RunSettings) -> tuple[float, SDEOptions]:
        """The start time and the :class:`SDEOptions` of a run on the output times ``t_eval``
        (multiples of ``dt``), the noise seeded by :func:`noise_seed` from ``settings.seed``
        and the first step.  With ``settings.max_steps`` given, a run of more fixed steps
        (``t_end / dt``, known in advance) is refused (:class:`ParameterError` naming
        ``dt``); without it the step count is bounded by :func:`check_sde_cost`."""
        t0, span, every = equispaced(t_eval)
        if settings.max_steps is not None and span / self.dt > settings.max_steps * (1 + 1e-9):
            raise ParameterError(
                "dt", self.dt, f"dt >= t_end / max_steps = {span / settings.max_steps:.3g} "
                f"(t_end = {span:g} takes {span / self.dt:.3g} fixed steps; max_steps = "
                f"{settings.max_steps})", "too small for the step limit")
        step0 = int(round(t0 / self.dt))
        return t0, SDEOptions(t_end=span, dt=self.dt, D=self.noise, scheme=self.scheme,
                              seed=noise_seed(settings.seed, step0), save_every=every)

    def check(self, t_eval: np.ndarray, settings: RunSettings) -> None:
        """The options of :meth:`options` are valid and the output times lie on the step
        grid (``save_every``, ``t_end`` and segment lengths multiples of ``dt``)."""
        t_eval = np.asarray(t_eval, dtype=float)
        t0, opts = self.options(t_eval, settings)
        grid = opts.t_eval() + t0
        if grid.size != t_eval.size or (np.max(np.abs(grid - t_eval))
                                        > 1e-9 * max(1.0, abs(float(t_eval[-1])))):
            raise ParameterError("dt", self.dt, "output times on the step grid "
                                 "(save_every, t_end and chunk multiples of dt)",
                                 "inconsistent")

    def solve(self, problem: Integrable, y0: np.ndarray, t_eval: np.ndarray,
              settings: RunSettings, progress: Progress | None = None) -> Solution:
        """:func:`solve_sde` with the options of :meth:`options`."""
        t0, opts = self.options(t_eval, settings)
        sol = solve_sde(problem, np.asarray(y0, dtype=float), opts, progress=progress)
        return on_times(sol, t0, t_eval, "dt", self.dt)
