"""The simulations of a design: the measured decay rate, the noisy rms deviation, the
settled amplitude and the control effort, each at given gains and control set.

All run :func:`twistkit.experiments.simulate.simulate` on the design's model (KM on its
ring with the control set, or the CL), deterministic for a fixed seed.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from twistkit.design.requirements import DesignProblem
from twistkit.experiments.simulate import SimulationResult, simulate
from twistkit.models.initial import parse_initial
from twistkit.models.perturbations import Perturbations
from twistkit.models.spec import ModelSpec
from twistkit.params import RunSettings

__all__ = ["decay_rate", "noisy_rms", "settled_r", "control_effort"]


def _run_at(problem: DesignProblem, b1: float, b3: float, controlled: str, *, init: str,
           t_end: float, seed: int = 0, noise: float = 0.0, delay: float = 0.0,
           save_every: float | None = None) -> SimulationResult:
    """One simulation at ``(b1, b3)`` with the control set, noise and delay given."""
    params = dataclasses.replace(problem.params, b1=float(b1), b3=float(b3))
    pert = None
    if controlled.strip() != "all" or noise > 0 or delay > 0:
        pert = Perturbations(noise=noise, delay=delay, controlled=controlled)
    spec = ModelSpec("cl" if problem.cl else "km", graph=problem.graph, modes=problem.modes,
                     perturbations=pert, init=parse_initial(init))
    every = save_every if save_every is not None else t_end / 400
    quiet = noise == 0
    settings = RunSettings(t_end=t_end, save_every=every, seed=seed,
                           rtol=1e-10 if quiet else RunSettings().rtol,
                           atol=1e-16 if quiet else RunSettings().atol)
    return simulate(params, settings, spec)


def _norm(res: SimulationResult) -> np.ndarray:
    v = np.asarray(res.v, float)
    return np.sqrt(np.mean(v ** 2, axis=1))


def decay_rate(problem: DesignProblem, b1: float, b3: float, controlled: str,
               predicted: float, seed: int = 0, delay: float = 0.0) -> float:
    """The slowest decay rate measured: the slope of ``log ||v(t)||`` (of its local maxima
    when it oscillates) over the second half
    of a run from ``gaussian:1e-3`` long enough for ``||v||`` to fall by about ``e^25``
    at the ``predicted`` rate (the faster modes have died out by then)."""
    t_end = min(25.0 / max(predicted, 1e-3), 2e4)
    res = _run_at(problem, b1, b3, controlled, init="gaussian:1e-3", t_end=t_end, seed=seed,
                 delay=delay)
    t = np.asarray(res.t, float)
    y = np.log(np.maximum(_norm(res), 1e-300))
    sel = np.flatnonzero(t >= 0.5 * t_end)
    ts, ys = t[sel], y[sel]
    # an oscillating slowest mode makes ||v|| dip twice a period: fit its local maxima
    peaks = np.flatnonzero((ys[1:-1] > ys[:-2]) & (ys[1:-1] >= ys[2:])) + 1
    if peaks.size >= 3:
        ts, ys = ts[peaks], ys[peaks]
    slope = np.polyfit(ts, ys, 1)[0]
    return float(-slope)


def noisy_rms(problem: DesignProblem, b1: float, b3: float, controlled: str, noise: float,
              rate: float, seeds: int = 4) -> tuple[float, list[float]]:
    """Stationary rms deviation under noise: ``sqrt`` of the mean over ``seeds`` runs of the
    time-averaged mean square over ``[t_end/2, t_end]``, ``t_end = 400`` correlation times
    of the slowest mode (at least 200, at most 4000)."""
    t_end = float(10 * round(min(max(200.0, 400.0 / max(rate, 1e-3)), 4e3) / 10))
    per = []
    for s in range(seeds):
        res = _run_at(problem, b1, b3, controlled, init="gaussian:1e-9", t_end=t_end,
                     seed=s, noise=noise, save_every=0.1)
        per.append(float(res.summary()["rms_deviation"]))
    return float(math.sqrt(np.mean(np.square(per)))), per


def settled_r(problem: DesignProblem, b1: float, b3: float, rate: float, seed: int = 0
              ) -> float:
    """The amplitude ``r`` of the state reached from ``gaussian:1e-3`` (full control)."""
    t_end = float(min(max(400.0, 40.0 / max(rate, 1e-3)), 4e4))
    res = _run_at(problem, b1, b3, "all", init="gaussian:1e-3", t_end=t_end, seed=seed)
    return abs(float(res.summary()["r"]))


def control_effort(problem: DesignProblem, b1: float, b3: float, controlled: str,
                   init: str, t_end: float, seed: int = 0) -> float:
    """``(1/n) int_0^t_end sum_k c_k (b1 v_k + b3 v_k^3)^2 dt`` along the run from ``init``
    (``c`` the control mask; ``v`` wrapped to ``(-pi, pi]``), by the trapezoidal rule."""
    from twistkit.theory.robustness import control_mask

    res = _run_at(problem, b1, b3, controlled, init=init, t_end=t_end, seed=seed,
                 save_every=t_end / 2000)
    v = np.angle(np.exp(1j * np.asarray(res.v, float)))
    mask = (np.ones(v.shape[1]) if problem.cl or controlled.strip() == "all"
            else control_mask(controlled, v.shape[1]).astype(float))
    power = np.mean(mask * (b1 * v + b3 * v ** 3) ** 2, axis=1)
    t = np.asarray(res.t, float)
    return float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t)))
