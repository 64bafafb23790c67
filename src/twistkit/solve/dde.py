"""Delayed feedback: ``dv/dt = f_c(v(t)) - b1 v(t - tau) - b3 v(t - tau)^3``.

The controller of eq. (1) sees the phases with a delay: ``b1 e(t - tau) + b3
e(t - tau)^3`` with ``e = hat u - u = -v``.  ``f_c`` is the problem's right-hand side without
feedback (``b1 = b3 = 0``, the same graph, backend and target orbit ``Omega_D``); the
history is the initial deviation held constant, ``v(t) = v0`` for ``t <= 0``.

Method
------
Method of steps with the Dormand-Prince 5(4) pair (SciPy's ``RK45`` tableau and step-size
control: safety 0.9, factors in [0.2, 10], error exponent -1/5, mixed rms norm of
``atol + rtol max(|y|, |y_new|)``).  Steps are at most ``tau`` long, so every delayed stage
argument ``t + c_i h - tau <= t`` lies in the computed past, which is represented by the
pair's own 4th-order continuous extension on every accepted step (SciPy's ``RK45.P``; a
cubic Hermite interpolant, local error ``O(h^4)``, would limit the accuracy on
``[tau, 2 tau]``).  The derivative discontinuity of the constant history at ``t = 0``
propagates to ``t = k tau`` with one more order of smoothness each time; the first
:attr:`DDEOptions.breakpoints` of them are step end points (Bellen & Zennaro, *Numerical
Methods for Delay Differential Equations*, ch. 4).  Only the last ``tau`` of history is
kept.

Why not a library: ``ddeint`` wraps ``odeint`` on the output grid with the history
interpolated from the grid, first order in the grid spacing; ``jitcdde`` generates C code
from symbolic equations, which for the ring needs O(n) helper terms and a long compile at
``n = 1000``.  Here the compiled right-hand side does the work and NumPy the stages.

A problem in pieces (frequency offsets, partial control: ``feedback_split()``) enters as
its coupling, its per-node gains and its offsets as a forcing (:func:`dde_form`).
:class:`DDESolver` is the registered solver object (``dde-rk45``): it reads the delay from
the run's :class:`~twistkit.models.perturbations.Perturbations`, the tolerances and the
largest step from the run settings, and integrates on the output times of the run.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from twistkit.errors import ParameterError
from twistkit.guards import DEFAULT_MAX_STEPS
from twistkit.models.base import Problem
from twistkit.params import RunSettings
from twistkit.solve.kernels.backends import make_rhs
from twistkit.solve.options import BuildPolicy
from twistkit.solve.solution import DIVERGED_BOUND, Solution, Status, diverged_message, grew
from twistkit.solve.solver import Integrable, Progress, Solver, SolverKind, equispaced, on_times

if TYPE_CHECKING:
    from twistkit.models.perturbations import Perturbations

__all__ = ["DDEOptions", "DDESolver", "solve_dde", "coupling_part", "dde_form",
           "DelayedFeedback", "check_delay_steps"]

# Dormand-Prince 5(4), as in scipy.integrate.RK45
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
_A = [
    [],
    [1 / 5],
    [3 / 40, 9 / 40],
    [44 / 45, -56 / 15, 32 / 9],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
]
_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
_E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
#: Dense output of the pair: ``y(t + x h) = y + h K^T P [x, x^2, x^3, x^4]``.
_P = np.array([
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408,
     701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
])
SAFETY, MIN_FACTOR, MAX_FACTOR, EXPONENT = 0.9, 0.2, 10.0, -1.0 / 5.0


def _num(obj, name: str, positive: bool, allow_inf: bool = False) -> float:
    v = getattr(obj, name)
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ParameterError(name, v, "a number", "not a number") from None
    ok = (math.isfinite(x) or (allow_inf and x == math.inf)) and (x > 0 if positive else x >= 0)
    if isinstance(v, bool) or not ok:
        raise ParameterError(name, v, f"a finite number {name} {'>' if positive else '>='} 0")
    object.__setattr__(obj, name, x)
    return x


#: An accepted step shorter than this fraction of the longest step (``min(max_step, tau)``),
#: taken while the deviation has grown (:func:`~twistkit.solve.solution.grew`), ends the run
#: as ``diverged``: the step-size control is chasing a blow-up.
COLLAPSED = 1e-3


def _collapse(y: np.ndarray, v0max: float, t: float, what: str) -> tuple[Status, str]:
    """The status of a collapsed step size at state ``y``: ``diverged`` when the deviation
    had grown (:func:`~twistkit.solve.solution.grew`), else ``solver_failed``."""
    vmax = float(np.abs(y).max())
    if np.isfinite(vmax) and grew(vmax, v0max):
        return Status.DIVERGED, diverged_message("dde-rk45", vmax, t,
                                                 f"{what}; up from {v0max:.3g} at the start")
    return Status.SOLVER_FAILED, what


@dataclass(frozen=True)
class DDEOptions:
    """Settings of :func:`solve_dde`.

    Parameters
    ----------
    tau : float
        Delay ``> 0`` (for ``tau = 0`` use the ODE solvers).
    t_end : float
        Final time ``> 0``.
    save_every : float
        Output interval, ``0 < save_every <= t_end``.
    rtol, atol : float
        Tolerances of the step-size control, in ``(0, 1)``.
    max_step : float
        Largest step (also capped at ``tau``).
    breakpoints : int
        Number of propagated discontinuities ``k tau`` hit exactly (``>= 0``).
    max_history_mb : float
        Memory bound of the stored history (the steps within one delay, ``5 n`` floats each);
        exceeding it stops the run: the step size collapsed, with ``Status.DIVERGED`` when
        the deviation had grown (delayed cubic feedback overshooting from large deviations,
        :func:`~twistkit.solve.solution.grew`), else ``Status.SOLVER_FAILED``.  A deviation
        past :data:`~twistkit.solve.solution.DIVERGED_BOUND`, or an accepted step shorter than
        :data:`COLLAPSED` ``min(max_step, tau)`` while the deviation has grown, stops it as
        ``DIVERGED`` at once.
    max_steps : int, optional
        Most step attempts (accepted and rejected) of the run (default
        :data:`~twistkit.guards.DEFAULT_MAX_STEPS`); reaching it stops the run with
        ``Status.MAX_STEPS``.  Steps are at most ``tau`` long, so a run needs at least
        ``t_end / min(tau, max_step)`` of them: a delay for which that exceeds ``max_steps``
        is refused.

    Examples
    --------
    >>> DDEOptions(tau=0.5, t_end=10.0).t_eval()[:3].tolist()
    [0.0, 1.0, 2.0]
    """

    tau: float
    t_end: float
    save_every: float = 1.0
    rtol: float = 1e-8
    atol: float = 1e-10
    max_step: float = math.inf
    breakpoints: int = 6
    max_history_mb: float = 256.0
    max_steps: int | None = None

    def __post_init__(self) -> None:
        _num(self, "tau", True)
        _num(self, "t_end", True)
        _num(self, "save_every", True)
        if self.save_every > self.t_end:
            raise ParameterError("save_every", self.save_every, "0 < save_every <= t_end")
        for name in ("rtol", "atol"):
            if not 0 < _num(self, name, True) < 1:
                raise ParameterError(name, getattr(self, name), f"0 < {name} < 1")
        _num(self, "max_step", True, allow_inf=True)
        _num(self, "max_history_mb", True)
        b = self.breakpoints
        if isinstance(b, bool) or not isinstance(b, int | np.integer) or b < 0:
            raise ParameterError("breakpoints", b, "an integer >= 0")
        m = self.max_steps
        if m is not None:
            if isinstance(m, bool) or not isinstance(m, int | np.integer) or m < 1:
                raise ParameterError("max_steps", m, "an integer max_steps >= 1")
            object.__setattr__(self, "max_steps", int(m))
        check_delay_steps("tau", self.tau, self.t_end, self.max_step, self.step_limit)

    @property
    def step_limit(self) -> int:
        """``max_steps``, or :data:`~twistkit.guards.DEFAULT_MAX_STEPS` when not given."""
        return DEFAULT_MAX_STEPS if self.max_steps is None else int(self.max_steps)

    def t_eval(self) -> np.ndarray:
        """Output times ``0, save_every, ...`` and ``t_end``."""
        m = int(math.floor(self.t_end / self.save_every * (1 + 1e-12)))
        t = np.arange(m + 1, dtype=float) * self.save_every
        if self.t_end - t[-1] > 1e-9 * self.t_end:
            t = np.append(t, self.t_end)
        else:
            t[-1] = self.t_end
        return t

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        if math.isinf(d["max_step"]):
            d["max_step"] = "inf"
        if d["max_steps"] is None:
            del d["max_steps"]
        return d


def check_delay_steps(name: str, tau: float, t_end: float, max_step: float,
                      max_steps: int) -> None:
    """Refuse a delay whose fewest steps ``t_end / min(tau, max_step)`` exceed ``max_steps``
    (the steps of :func:`solve_dde` are at most ``tau`` long).

    Raises
    ------
    ParameterError
        Naming ``name`` (``tau``, or ``delay`` for a run's perturbations).

    Examples
    --------
    >>> check_delay_steps("delay", 0.5, 100.0, math.inf, 1000)  # 200 steps: fine
    >>> check_delay_steps("delay", 1e-6, 1e6, math.inf, 1000)  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: delay = 1e-06 is out of range: ...
    """
    least = float(t_end) / min(float(tau), float(max_step))
    if least > max_steps:
        raise ParameterError(
            name, tau, f"{name} >= t_end / max_steps = {t_end / max_steps:.3g} (t_end = "
            f"{t_end:g} needs at least {least:.3g} steps of at most {name}; max_steps = "
            f"{max_steps})", "too small for the step limit")


@dataclass
class DelayedFeedback:
    """``dv/dt = coupling(t, v) - b1 v(t - tau) - b3 v(t - tau)^3`` as parts.

    ``b1`` and ``b3`` are numbers or per-node gain vectors (feedback on a node subset:
    ``b1 * mask``).  It can be passed to :func:`solve_dde` in place of a problem (the tests
    use a scalar linear DDE with a known solution).

    Examples
    --------
    >>> DelayedFeedback(lambda t, y: -y, 0.5, 0.0).b1
    0.5
    """

    coupling_rhs: Any
    b1: Any
    b3: Any


def _gain(g):
    """A scalar gain as a float, a per-node gain vector (partial control) as an array."""
    arr = np.asarray(g, dtype=float)
    return float(arr) if arr.ndim == 0 else arr


def dde_form(problem: Problem | DelayedFeedback) -> tuple[DelayedFeedback, np.ndarray | None]:
    """Split a problem into its coupling part and its gains, and its forcing (or ``None``).

    A model in one piece (``feedback_split()`` is ``None``) is rebuilt from
    ``params.replace(b1=0, b3=0)`` with the same graph (KM) or resolution (CL) and backend,
    so its target orbit ``Omega_D`` (which does not depend on the gains) and compiled kernel
    are the problem's own; a model in pieces gives its coupling, per-node gains and
    offsets.  A :class:`DelayedFeedback` is returned as it is.

    Raises
    ------
    TypeError
        For anything else.

    Examples
    --------
    >>> import twistkit as tk
    >>> parts, forcing = dde_form(tk.KuramotoProblem(tk.Params(n=20, kappa=0.2, b1=0.5)))
    >>> parts.b1, forcing
    (0.5, None)
    """
    if isinstance(problem, DelayedFeedback):
        return problem, None
    if not isinstance(problem, Problem):
        raise TypeError("problem must be a twistkit problem or a DelayedFeedback")
    split = problem.feedback_split()
    if split is not None:
        return DelayedFeedback(make_rhs(split.coupling), split.gain1, split.gain3), split.forcing
    params = problem.params
    base = problem.with_params(params.replace(b1=0.0, b3=0.0))
    return DelayedFeedback(make_rhs(base), float(params.b1), float(params.b3)), None


def coupling_part(problem: Problem | DelayedFeedback) -> DelayedFeedback:
    """The coupling part and the gains of ``problem`` (:func:`dde_form` without the forcing).

    Examples
    --------
    >>> import twistkit as tk
    >>> coupling_part(tk.KuramotoProblem(tk.Params(n=20, kappa=0.2, b1=0.5, b3=0.2))).b3
    0.2
    """
    return dde_form(problem)[0]


class _History:
    """The accepted steps' continuous extensions; the constant history before ``t0``.

    Step ``i`` covers ``[T_i, T_i + H_i]`` with ``y(T_i + x H_i) = Y_i + H_i Q_i [x, x^2, x^3,
    x^4]``, ``Q_i = K_i^T P`` (Dormand-Prince's 4th-order dense output, SciPy's ``RK45.P``).
    """

    def __init__(self, t0: float, y0: np.ndarray, keep: float, max_entries: int):
        n = y0.size
        self.max_entries = max(int(max_entries), 16)
        self.cap = 64
        self.T = np.empty(self.cap)
        self.H = np.empty(self.cap)
        self.Y = np.empty((self.cap, n))
        self.Q = np.empty((self.cap, n, 4))
        self.m = 0
        self.keep = keep
        self.t0 = t0
        self.y0 = y0.copy()

    def append(self, t, h, y, Q):
        if self.m == self.cap:
            end = self.T[: self.m] + self.H[: self.m]
            cut = int(np.searchsorted(end, t - self.keep, side="left"))
            cut = max(cut - 1, 0)
            m = self.m - cut
            for name in ("T", "H", "Y", "Q"):
                arr = getattr(self, name)
                arr[:m] = arr[cut: self.m]
            self.m = m
            if m > self.cap // 2:
                if 2 * self.cap > self.max_entries:
                    return False
                self.cap *= 2
                for name in ("T", "H", "Y", "Q"):
                    old = getattr(self, name)
                    new = np.empty((self.cap,) + old.shape[1:])
                    new[:m] = old[:m]
                    setattr(self, name, new)
        i = self.m
        self.T[i], self.H[i], self.Y[i], self.Q[i] = t, h, y, Q
        self.m += 1
        return True

    def __call__(self, s: float) -> np.ndarray:
        if s <= self.t0 or self.m == 0:
            return self.y0
        i = int(np.searchsorted(self.T[: self.m], s, side="right")) - 1
        i = min(max(i, 0), self.m - 1)
        h = self.H[i]
        x = (s - self.T[i]) / h
        return _dense(self.Y[i], h, self.Q[i], x)


def _dense(y, h, Q, x):
    return y + h * (Q @ np.array([x, x * x, x**3, x**4]))


def solve_dde(problem: Problem | DelayedFeedback, y0: np.ndarray, options: DDEOptions, *,
              forcing: np.ndarray | None = None, progress: Progress | None = None) -> Solution:
    """Integrate the delayed-feedback system from the constant history ``v = y0``.

    Parameters
    ----------
    problem : Problem or DelayedFeedback
        A twistkit problem (:func:`dde_form` splits off its feedback gains and its forcing)
        or a :class:`DelayedFeedback`.
    y0 : ndarray, shape (n,)
        Initial deviation, held for ``t <= 0``.
    options : DDEOptions
    forcing : ndarray, optional
        A constant drift added to the right-hand side (e.g. frequency offsets).
    progress : callable, optional
        Called now and then with the time reached.

    Returns
    -------
    Solution
        States at :meth:`DDEOptions.t_eval` (``method = "dde-rk45"``, ``extra``: ``tau``,
        ``nrejected``).  Never raises for a failed integration (``Status``).

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> prob = tk.KuramotoProblem(tk.Params(n=20, kappa=0.3, b1=0.5))
    >>> sol = solve_dde(prob, np.full(20, 0.01), DDEOptions(tau=0.5, t_end=5.0))
    >>> sol.success, sol.y.shape
    (True, (6, 20))
    """
    if not isinstance(options, DDEOptions):
        raise TypeError("options must be a DDEOptions")
    start = time.perf_counter()
    parts, own = dde_form(problem)
    fc, b1, b3 = parts.coupling_rhs, _gain(parts.b1), _gain(parts.b3)
    o = options
    tau = o.tau
    y = np.array(y0, dtype=float)
    if y.ndim != 1:
        raise ParameterError("y0", y.shape, "a 1-D initial state")
    n = y.size
    t_eval = o.t_eval()
    t_end = float(t_eval[-1])
    hmax = min(o.max_step, tau)

    def feedback(lag):
        out = b1 * lag
        if np.any(b3):
            out += b3 * lag * lag * lag
        return out

    if forcing is not None:
        forcing = np.asarray(forcing, dtype=float)
        if forcing.shape != (n,) or not np.all(np.isfinite(forcing)):
            raise ParameterError("forcing", forcing.shape, f"{n} finite values")
    if own is not None:
        forcing = own if forcing is None else own + forcing
    if forcing is not None:

        def f(t, yy, lag):
            return fc(t, yy) - feedback(lag) + forcing
    else:

        def f(t, yy, lag):
            return fc(t, yy) - feedback(lag)

    t = 0.0
    v0max = float(np.abs(y).max()) if n else 0.0
    f0 = f(t, y, y)
    nfev = 1
    hist = _History(0.0, y, keep=tau + 2 * hmax,
                    max_entries=int(o.max_history_mb * 1e6 / (8 * 5 * n + 16)))
    yout = np.empty((len(t_eval), n))
    yout[0] = y
    iout = 1
    # initial step (Hairer, Norsett & Wanner, II.4, as SciPy's select_initial_step)
    scale = o.atol + np.abs(y) * o.rtol
    d0, d1 = np.sqrt(np.mean((y / scale) ** 2)), np.sqrt(np.mean((f0 / scale) ** 2))
    h = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h = min(h, hmax, t_end)
    bps = [k * tau for k in range(1, o.breakpoints + 1) if k * tau < t_end]
    K = np.empty((7, n))
    K[0] = f0
    nsteps = nrej = 0
    limit = o.step_limit
    status, msg = Status.SUCCESS, Status.SUCCESS.message
    last_progress = time.monotonic()
    with np.errstate(over="ignore", invalid="ignore"):
        while t < t_end:
            h = min(h, hmax)
            t_stop = t_end
            while bps and bps[0] <= t * (1 + 1e-14):
                bps.pop(0)
            if bps:
                t_stop = bps[0]
            if t + h >= t_stop or (t + 1.01 * h > t_stop and t_stop - t <= hmax):
                h = t_stop - t
            if h <= 10 * np.spacing(max(abs(t), 1.0)):
                status, msg = _collapse(y, v0max, t, f"dde-rk45 stopped at t = {t:g} of "
                                        f"{t_end:g}: step size too small")
                break
            if nsteps + nrej >= limit:
                status = Status.MAX_STEPS
                msg = (f"dde-rk45 stopped at t = {t:g} of {t_end:g}: the step limit "
                       f"max_steps = {limit} was reached")
                break
            for i in range(1, 6):
                yi = y + h * (np.asarray(_A[i]) @ K[:i])
                ti = t + _C[i] * h
                K[i] = f(ti, yi, hist(ti - tau))
            y_new = y + h * (_B @ K[:6])
            t_new = t + h if t + h < t_stop else t_stop
            K[6] = f(t_new, y_new, hist(t_new - tau))
            nfev += 6
            sc = o.atol + np.maximum(np.abs(y), np.abs(y_new)) * o.rtol
            err = float(np.sqrt(np.mean((h * (_E @ K) / sc) ** 2)))
            if not np.isfinite(err):
                if not np.all(np.isfinite(y_new)):
                    status = Status.NONFINITE
                    msg = f"{Status.NONFINITE.message} at t = {t_new:g}"
                    break
                err = np.inf
            if err <= 1.0:
                fac = MAX_FACTOR if err == 0 else min(MAX_FACTOR, SAFETY * err**EXPONENT)
                Q = K.T @ _P
                # dense output at the requested times inside (t, t_new]
                while iout < len(t_eval) and t_eval[iout] <= t_new * (1 + 1e-13):
                    yout[iout] = _dense(y, h, Q, (t_eval[iout] - t) / h)
                    iout += 1
                if not hist.append(t, h, y, Q):
                    status, msg = _collapse(y, v0max, t, f"dde-rk45 stopped at t = {t:g} of "
                                            f"{t_end:g}: more than {hist.cap} steps within "
                                            "one delay (step size collapsed; max |v| = "
                                            f"{float(np.abs(y).max()):.3g})")
                    break
                t, y = t_new, y_new
                vmax = float(np.abs(y).max())
                if vmax > DIVERGED_BOUND or (h < COLLAPSED * hmax and grew(vmax, v0max)):
                    status = Status.DIVERGED
                    how = (f"past the bound {DIVERGED_BOUND:g}" if vmax > DIVERGED_BOUND else
                           f"the step size collapsed to {h:.2g} while max |v| grew from "
                           f"{v0max:.3g}")
                    msg = diverged_message("dde-rk45", vmax, t, how)
                    break
                K[0] = K[6]
                nsteps += 1
                h *= fac
                if progress is not None and time.monotonic() - last_progress > 0.1:
                    last_progress = time.monotonic()
                    progress(t)
            else:
                nrej += 1
                h *= max(MIN_FACTOR, SAFETY * err**EXPONENT)
    t_out, y_out = t_eval[:iout], yout[:iout]
    if status is Status.SUCCESS and not np.all(np.isfinite(y_out)):
        status = Status.NONFINITE
        good = np.all(np.isfinite(y_out), axis=1)
        first = int(np.argmin(good))
        msg = f"{Status.NONFINITE.message} at t = {float(t_out[first]):g}"
        t_out, y_out = t_out[:first], y_out[:first]
    return Solution(
        t=t_out, y=y_out, status=status, message=msg, nfev=nfev, nsteps=nsteps,
        wall_s=time.perf_counter() - start, method="dde-rk45",
        extra={"tau": tau, "nrejected": nrej},
    )


@dataclass(frozen=True)
class DDESolver(Solver):
    """The delayed-feedback solver behind the solver contract (see the module docstring).

    Attributes
    ----------
    delay : float
        The feedback delay ``tau``, from the run's perturbations (:meth:`configure`).

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> from twistkit.models.perturbations import Perturbations
    >>> prob = tk.KuramotoProblem(tk.Params(n=20, kappa=0.3, b1=0.5))
    >>> solver = DDESolver().configure(Perturbations(delay=0.5))
    >>> sol = solver(prob, np.full(20, 0.01), np.linspace(0.0, 5.0, 6), tk.RunSettings(t_end=5))
    >>> sol.method, sol.success
    ('dde-rk45', True)
    """

    delay: float = 0.0
    name: str = "dde-rk45"
    kind: ClassVar[SolverKind] = SolverKind.DDE

    def configure(self, perturbations: Perturbations | None = None,
                  build: BuildPolicy | None = None) -> Solver:
        """This solver with the delay of ``perturbations``."""
        if perturbations is None:
            return self
        return dataclasses.replace(self, delay=perturbations.delay)

    def options(self, t_eval: np.ndarray, settings: RunSettings) -> tuple[float, DDEOptions]:
        """The start time and the :class:`DDEOptions` of a run on the output times ``t_eval``
        with the run's tolerances and largest step."""
        t0, span, every = equispaced(t_eval)
        if self.delay > 0:
            check_delay_steps("delay", self.delay, span, settings.max_step, settings.step_limit)
        return t0, DDEOptions(tau=self.delay, t_end=span, save_every=every, rtol=settings.rtol,
                              atol=settings.atol, max_step=settings.max_step,
                              max_steps=settings.max_steps)

    def check(self, t_eval: np.ndarray, settings: RunSettings) -> None:
        """The options of :meth:`options` are valid."""
        self.options(t_eval, settings)

    def solve(self, problem: Integrable, y0: np.ndarray, t_eval: np.ndarray,
              settings: RunSettings, progress: Progress | None = None) -> Solution:
        """:func:`solve_dde` on the output times ``t_eval`` with the run's tolerances and
        largest step; the history is ``y0`` held constant."""
        if not isinstance(problem, Problem):
            raise TypeError("the DDE solver integrates a twistkit problem")
        t0, opts = self.options(t_eval, settings)
        sol = solve_dde(problem, np.asarray(y0, dtype=float), opts, progress=progress)
        return on_times(sol, t0, t_eval, "delay", self.delay)
