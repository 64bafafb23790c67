"""Integrate until the leading-term summary is stationary: the steady states of a sweep.

Near the bifurcation point ``b1q`` of eq. (14) the approach to the steady state slows
down like ``1 / |b1 - b1q|`` (the rate of eq. (18) / (21) linearised about its
equilibrium is ``|mu|`` at ``r = 0`` and ``2 |mu|`` at ``r = sqrt(-mu / beta)``), so a fixed
final time is either wasteful far from ``b1q`` or too short near it.
:func:`run_to_steady_state` integrates chunk by chunk, each chunk continuing from the last
state of the previous one (the vector field of the deviation ``v`` is autonomous, so this is
the same trajectory; nothing restarts from ``t = 0``), and stops when

* the amplitude ``r`` of eq. (27) is stationary: from ``r`` at ``T - 2h``, ``T - h`` and
  ``T`` (``h = chunk / 2``) the remaining change of an exponential approach,
  ``|d2| / (1 - rho)`` with ``d1 = r(T-h) - r(T-2h)``, ``d2 = r(T) - r(T-h)``,
  ``rho = d2 / d1``, is below ``rtol_r * r + atol_r``; and
* for an oscillating state (Theorem thm:4b), the rotation rate of ``psi`` fitted on
  ``[T - h, T]`` agrees with the one on ``[T - 2h, T - h]`` to ``rtol_r``;

or when ``t_max`` is reached.  :class:`SteadyState` says which (``converged``) and the time
reached.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from twistkit import estimators as est
from twistkit.errors import ParameterError
from twistkit.experiments.perturbed import integrate_perturbed
from twistkit.guards import MAX_PHASE, check_phase_range, require_memory
from twistkit.models.spec import ModelSpec
from twistkit.params import Params, RunSettings
from twistkit.solve.integrate import integrate, solver_for
from twistkit.solve.solution import Status
from twistkit.theory.robustness import rms_deviation

__all__ = [
    "check_steady_memory", "check_steady_run", "SteadyState", "SteadyOptions",
    "run_to_steady_state", "SUMMARY_FIELDS"]

#: Scalar fields of :class:`SteadyState` (the per-point variables of a sweep).
SUMMARY_FIELDS = (
    "r",
    "psi",
    "Omega_t",
    "max_deviation",
    "rms_deviation",
    "oscillating",
    "rotation_rate",
    "rotation_period",
    "converged",
    "t_reached",
    "nfev",
    "wall_s",
    "status",
    "message",
)


@dataclass
class SteadyState:
    """The state reached by :func:`run_to_steady_state` and its leading-term summary.

    Attributes
    ----------
    r, psi, Omega_t : float
        Leading term (eq. (27) of the paper) at ``t_reached``, fitted on mode ``q``.
    max_deviation : float
        ``max_k |u_k - hat u_k|`` at ``t_reached``.
    rms_deviation : float
        :func:`twistkit.theory.robustness.rms_deviation` of the whole run: the root of the
        time average over the saved times in ``[t_reached/2, t_reached]`` of
        ``(1/n) sum_k v_k^2`` (the noise and heterogeneity observable).
    oscillating : bool
        ``psi`` turns at a steady rate over the last half chunk (oscillating twisted state).
    rotation_rate, rotation_period : float
        Rate of ``psi`` and ``2 pi / |rate|`` (``nan`` when not oscillating).
    converged : bool
        The stationarity test passed (otherwise ``t_max`` was reached or the run failed).
    t_reached : float
        Final time.
    nfev : int
        Right-hand-side evaluations over all chunks.
    wall_s : float
        Wall-clock seconds.
    status : Status
        ``SUCCESS``, ``SOLVER_FAILED`` or ``NONFINITE`` (of the last integration).
    message : str
        Readable outcome.
    v : ndarray
        Final deviation from the target orbit (the last finite state on failure).
    t_history, r_history, psi_history : ndarray
        The leading-term fit at every output time.

    Examples
    --------
    >>> import twistkit as tk
    >>> p = tk.Params(n=64, q=1, kappa=0.5, b1=0.3, b3=0.5)     # below b1c = 1/2
    >>> ss = tk.run_to_steady_state(p, tk.RunSettings(t_end=100), model=tk.ModelSpec("cl",
    ...                             modes=32))
    >>> ss.status, ss.converged, round(ss.r, 3)   # leading order: 0.730
    (<Status.SUCCESS: 'success'>, True, 0.716)
    """

    r: float
    psi: float
    Omega_t: float
    max_deviation: float
    oscillating: bool
    rotation_rate: float
    rotation_period: float
    converged: bool
    t_reached: float
    nfev: int
    wall_s: float
    status: Status
    message: str
    v: np.ndarray = field(repr=False)
    t_history: np.ndarray = field(repr=False)
    r_history: np.ndarray = field(repr=False)
    psi_history: np.ndarray = field(repr=False)
    rms_deviation: float = float("nan")

    @property
    def success(self) -> bool:
        return self.status is Status.SUCCESS

    def summary(self) -> dict[str, Any]:
        """The scalar fields as a plain ``dict`` (``status`` as its string value)."""
        out = {k: getattr(self, k) for k in SUMMARY_FIELDS}
        out["status"] = self.status.value
        return out


def _segment_times(t0: float, t1: float, step: float) -> np.ndarray:
    m = int(math.floor((t1 - t0) / step * (1 + 1e-12)))
    t = t0 + np.arange(m + 1, dtype=float) * step
    if t1 - t[-1] > 1e-9 * max(1.0, abs(t1)):
        t = np.append(t, t1)
    else:
        t[-1] = t1
    return t


def _window(t: np.ndarray, lo: float, hi: float) -> np.ndarray:
    return (t >= lo - 1e-9) & (t <= hi + 1e-9)


def _rotation(t, r, psi, sel) -> est.Rotation:
    fit = est.LeadingTerm(np.zeros(sel.sum()), r[sel], psi[sel], r[sel], r[sel])
    return est.rotation(t[sel], fit)


def _stationary(
    t: np.ndarray, r: np.ndarray, psi: np.ndarray, h: float, rtol_r: float, atol_r: float
) -> bool:
    """The stationarity test of the module docstring on the history up to ``t[-1]``."""
    big_t = t[-1]
    if t[0] > big_t - 2 * h + 1e-9:
        return False
    r0, r1, r2 = np.interp([big_t - 2 * h, big_t - h, big_t], t, r)
    tol = rtol_r * abs(r2) + atol_r
    d1, d2 = r1 - r0, r2 - r1
    if abs(d1) + abs(d2) <= 1e-2 * tol:
        err = 0.0
    elif d1 != 0 and 0 <= d2 / d1 < 1:
        err = abs(d2) / (1 - d2 / d1)
    elif d1 != 0 and d2 / d1 < 0:
        err = max(abs(d1), abs(d2))
    else:
        err = math.inf
    if not err <= tol:
        return False
    late = _rotation(t, r, psi, _window(t, big_t - h, big_t))
    early = _rotation(t, r, psi, _window(t, big_t - 2 * h, big_t - h))
    if late.oscillating != early.oscillating:
        return False
    if late.oscillating:
        return abs(late.rate - early.rate) <= rtol_r * abs(late.rate)
    return True



@dataclass(frozen=True)
class SteadyOptions:
    """When a run counts as stationary (see the module docstring).

    Parameters
    ----------
    t_max : float, optional
        Longest run, ``>= settings.t_end`` (default ``10 * settings.t_end``).
    chunk : float, optional
        Length of each continuation after ``t_end`` (default ``settings.t_end / 2``); the
        test compares the summary over the last two half chunks; at least four outputs and
        at most ``2 t_end``.
    rtol_r, atol_r : float
        Tolerances of the stationarity test on ``r`` (and, relative, on the rotation rate),
        finite and ``> 0``.

    Examples
    --------
    >>> import twistkit as tk
    >>> SteadyOptions(t_max=2000).resolve(tk.RunSettings(t_end=100))
    (2000.0, 50.0)
    """

    t_max: float | None = None
    chunk: float | None = None
    rtol_r: float = 1e-3
    atol_r: float = 1e-6

    def __post_init__(self) -> None:
        for name in ("t_max", "chunk"):
            val = getattr(self, name)
            if val is None:
                continue
            try:
                val = float(val)
            except (TypeError, ValueError):
                raise ParameterError(name, val, f"a finite number {name} > 0",
                                     "not a number") from None
            if not (math.isfinite(val) and val > 0):
                raise ParameterError(name, val, f"a finite number {name} > 0")
            object.__setattr__(self, name, val)
        for name in ("rtol_r", "atol_r"):
            val = getattr(self, name)
            try:
                val = float(val)
            except (TypeError, ValueError):
                raise ParameterError(name, val, f"a finite {name} > 0", "not a number") from None
            if not (math.isfinite(val) and val > 0):
                raise ParameterError(name, val, f"a finite {name} > 0")
            object.__setattr__(self, name, val)

    def resolve(self, settings: RunSettings) -> tuple[float, float]:
        """``(t_max, chunk)`` for runs of ``settings``, checked against its ``t_end`` and
        ``save_every``."""
        t_min = settings.t_end
        t_max = 10.0 * t_min if self.t_max is None else self.t_max
        if not t_max >= t_min:
            raise ParameterError("t_max", t_max, f"a finite t_max >= t_end (t_end = {t_min:g})")
        if self.chunk is None:
            chunk = t_min / 2
            if chunk < 4 * settings.save_every:
                raise ParameterError(
                    "t_end", t_min, f"t_end >= 8 save_every (save_every = "
                    f"{settings.save_every:g}) for the default chunk t_end / 2, or give chunk"
                )
            return t_max, chunk
        chunk = self.chunk
        if chunk < 4 * settings.save_every:
            raise ParameterError(
                "chunk", chunk, f"chunk >= 4 save_every (save_every = {settings.save_every:g})"
            )
        if chunk > 2 * t_min:
            raise ParameterError("chunk", chunk, f"chunk <= 2 t_end (t_end = {t_min:g})")
        return t_max, chunk

    def to_dict(self) -> dict[str, Any]:
        return {"t_max": self.t_max, "chunk": self.chunk, "rtol_r": self.rtol_r,
                "atol_r": self.atol_r}


def check_steady_memory(params: Params, settings: RunSettings, model: ModelSpec,
                        options: SteadyOptions) -> None:
    """Refuse a steady-state run whose longest segment's stored states cannot fit in memory.

    The first segment keeps a state every ``save_every`` up to ``t_end`` and later ones up
    to ``chunk`` (:meth:`SteadyOptions.resolve`), as :func:`twistkit.simulate` keeps its
    outputs; one :class:`~twistkit.errors.ParameterError` line naming ``save_every``, before
    anything is allocated.  :func:`run_to_steady_state` and every point of a sweep's plan
    call it.

    Examples
    --------
    >>> import twistkit as tk
    >>> check_steady_memory(tk.Params(n=1000), tk.RunSettings(), tk.ModelSpec(),
    ...                     SteadyOptions())
    """
    _, chunk = options.resolve(settings)
    nout = int(max(settings.t_end, chunk) / settings.save_every) + 2
    require_memory("save_every", settings.save_every, model.memory_bytes(params, outputs=nout),
                   f"storing {nout} states of {model.size(params)} unknowns per segment")


#: Segments traced one by one by :func:`_segments` (beyond, the rest in closed form).
_TRACED_SEGMENTS = 10_000


@functools.lru_cache(maxsize=256)
def _segments(t_end: float, chunk: float, t_max: float) -> tuple[tuple[float, float], ...]:
    """``(t0, t1)`` of one segment of each length that :func:`run_to_steady_state` can
    integrate: ``[0, t_end]``, then chunks up to ``t_max`` (``t`` advances exactly as there)."""
    seen: dict[float, tuple[float, float]] = {t_end: (0.0, t_end)}
    t = t_end
    for _ in range(_TRACED_SEGMENTS):
        if t >= t_max:
            break
        t_next = min(t + chunk, t_max)
        seen.setdefault(t_next - t, (t, t_next))
        t = t_next
    else:
        last = t + math.floor((t_max - t) / chunk) * chunk
        seen.setdefault(chunk, (t, t + chunk))
        if last < t_max:
            seen.setdefault(t_max - last, (last, t_max))
    return tuple(seen.values())


def _check_segments(settings: RunSettings, model: ModelSpec, chunk: float,
                    t_max: float) -> None:
    """The solver of the run checks the output times of every segment before the run
    (:meth:`twistkit.solve.solver.Solver.check`: with noise, ``dt`` must divide every
    segment and ``save_every``, and the output times must lie on the step grid)."""
    pert = model.perturbations
    if pert is None or (pert.noise == 0 and pert.delay == 0):
        return
    solver = solver_for(settings, pert)
    for t0, t1 in _segments(settings.t_end, chunk, t_max):
        times = _segment_times(t0, t1, settings.save_every)
        if times.size < 2:
            raise ParameterError("chunk", chunk, "a chunk that leaves no segment shorter than "
                                 f"the step (t_max = {t_max:g})", "inconsistent")
        solver.check(times, settings)


def check_steady_run(params: Params, settings: RunSettings, model: ModelSpec,
                     options: SteadyOptions, rotation: float | None = None) -> None:
    """Every check a steady-state run makes before and while it integrates, made up front.

    :meth:`SteadyOptions.resolve` (``t_max``, ``chunk``), the memory of the stored states
    (:func:`check_steady_memory`), the options of the noise and delay integrators on every
    segment (``dt`` dividing each segment, the DDE's tolerances), and, with ``rotation``
    (the target's ``Omega_D``), the phase range over ``t_max``
    (:func:`twistkit.guards.check_phase_range`), and that of the frequency offsets.
    :func:`run_to_steady_state` calls it, and a sweep's plan calls it for every point, so
    that a bad point is refused before the store is created.

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.models.perturbations import Perturbations
    >>> noisy = tk.ModelSpec(perturbations=Perturbations(noise=1e-4, dt=0.03))
    >>> check_steady_run(tk.Params(n=50), tk.RunSettings(t_end=20), noisy,
    ...                  SteadyOptions())  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: dt = 0.03 is out of range; allowed: t_end/dt an integer (t_end = 20)
    """
    t_max, chunk = options.resolve(settings)
    check_steady_memory(params, settings, model, options)
    _check_segments(settings, model, chunk, t_max)
    if rotation is not None:
        check_phase_range(params.omega, float(rotation), t_max)
    pert = model.perturbations
    if pert is not None and pert.heterogeneous and model.is_network:
        offsets = pert.offsets(params.n)
        top = 0.0 if offsets is None else float(np.max(np.abs(offsets)))
        if not top * t_max <= MAX_PHASE:
            name = "omegas" if pert.omegas is not None else "omega_spread"
            raise ParameterError(name, pert.omega_spread if name == "omega_spread" else
                                 f"max {top:.3g}", f"offsets with max |delta_omega| t_max <= "
                                 f"{MAX_PHASE:.0e} (the phases resolvable in double precision; "
                                 f"t_max = {t_max:g})", "too large for t_max")


def run_to_steady_state(
    params: Params,
    settings: RunSettings | None = None,
    options: SteadyOptions | None = None,
    model: ModelSpec | None = None,
    *,
    v0: np.ndarray | None = None,
    progress: Any = None,
) -> SteadyState:
    """Integrate the KM (eq. (1) of the paper) or the CL (eq. (6) of the paper) to a steady state.

    Parameters
    ----------
    params : Params
    settings : RunSettings, optional
        ``t_end`` is the first time at which stationarity is tested (the minimum run
        length); ``save_every`` the output interval of the fit history; ``seed``, tolerances
        and method as for :func:`twistkit.simulate`.
    options : SteadyOptions, optional
        ``t_max``, ``chunk`` and the tolerances of the stationarity test.
    model : ModelSpec, optional
        The model (default: the KM on the ring).
    v0 : ndarray, optional
        Initial deviation (default: the model's initial condition ``model.init``, the
        paper's random one unless given, drawn with ``seed``).
    progress : callable, optional
        Receives the time reached now and then.

    Returns
    -------
    SteadyState
        Never raises for a failed integration: ``status`` and ``message`` say what happened.

    Examples
    --------
    >>> import twistkit as tk
    >>> p = tk.Params(n=64, q=1, kappa=0.5, b1=0.6, b3=0.5)
    >>> cl = tk.ModelSpec("cl", modes=32)
    >>> ss = tk.run_to_steady_state(p, tk.RunSettings(t_end=100), model=cl)
    >>> ss.converged, ss.r < 1e-6
    (True, True)
    """
    settings = settings or RunSettings()
    options = options or SteadyOptions()
    model = model or ModelSpec()
    t_min = settings.t_end
    t_max, chunk = options.resolve(settings)
    rtol_r, atol_r = options.rtol_r, options.atol_r
    check_steady_run(params, settings, model, options)
    problem = model.build(params)
    offset = problem.node_offset
    check_phase_range(params.omega, float(problem.Omega_D), t_max)
    v = (model.initial.deviation(problem, settings.seed) if v0 is None
         else np.asarray(v0, float))
    if v.shape != (problem.n,) or not np.all(np.isfinite(v)):
        raise ParameterError(
            "v0", f"shape {v.shape}", f"a finite vector of length {problem.n}", "invalid"
        )
    h = chunk / 2
    t_start = time.perf_counter()
    ts: list[np.ndarray] = []
    rs: list[np.ndarray] = []
    psis: list[np.ndarray] = []
    oms: list[np.ndarray] = []
    msds: list[np.ndarray] = []
    nfev = 0
    t = 0.0
    status, message, converged = Status.SUCCESS, "", False
    while True:
        t_next = min(t_min if t == 0.0 else t + chunk, t_max)
        times = _segment_times(t, t_next, settings.save_every)
        if model.perturbations is None:
            sol = integrate(problem, v, times, settings, progress=progress)
        else:
            sol = integrate_perturbed(problem, v, times, settings, model.perturbations,
                                      progress=progress)
        nfev += sol.nfev
        first = 0 if not ts else 1
        if len(sol.t) > first:
            fit = est.leading_term(problem.to_phase(sol.t, sol.y), params.q, offset=offset)
            ts.append(sol.t[first:])
            rs.append(fit.r[first:])
            psis.append(fit.psi[first:])
            oms.append(fit.Omega_t[first:])
            msds.append(np.mean(sol.y[first:] ** 2, axis=1))
            v = sol.y[-1]
            t = float(sol.t[-1])
        if not sol.success:
            status, message = sol.status, sol.message
            break
        th, rh, ph = np.concatenate(ts), np.concatenate(rs), np.concatenate(psis)
        if progress is not None:
            progress(t)
        if _stationary(th, rh, ph, h, rtol_r, atol_r):
            converged = True
            message = f"stationary at t = {t:g} (rtol_r = {rtol_r:g}, atol_r = {atol_r:g})"
            break
        if t >= t_max:
            message = f"t_max = {t_max:g} reached before the summary became stationary"
            break
    th = np.concatenate(ts) if ts else np.zeros(0)
    rh = np.concatenate(rs) if rs else np.zeros(0)
    ph = np.concatenate(psis) if psis else np.zeros(0)
    om = np.concatenate(oms) if oms else np.zeros(0)
    msd = np.concatenate(msds) if msds else np.zeros(0)
    # rms_deviation from the per-time (1/n) sum_k v_k^2 (a one-column state whose square is
    # that mean)
    rms = rms_deviation(th, np.sqrt(msd)[:, None]) if len(th) else float("nan")
    nan = float("nan")
    if len(th):
        sel = _window(th, th[-1] - h, th[-1])
        if sel.sum() < 4:
            sel = np.zeros(len(th), bool)
            sel[-min(4, len(th)) :] = True
        rot = _rotation(th, rh, ph, sel)
        r_f, psi_f, om_f = float(rh[-1]), float(ph[-1]), float(om[-1])
    else:
        rot = est.Rotation(False, nan, nan, nan, nan, nan)
        r_f = psi_f = om_f = nan
    return SteadyState(
        r=r_f,
        psi=psi_f,
        Omega_t=om_f,
        max_deviation=float(np.max(np.abs(v))),
        oscillating=bool(rot.oscillating),
        rotation_rate=float(rot.rate) if rot.oscillating else 0.0,
        rotation_period=float(rot.period) if rot.oscillating else nan,
        converged=converged,
        t_reached=t,
        nfev=int(nfev),
        wall_s=time.perf_counter() - t_start,
        status=status,
        message=message,
        v=np.array(v, dtype=float),
        t_history=th,
        r_history=rh,
        psi_history=ph,
        rms_deviation=rms,
    )
