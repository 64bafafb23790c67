"""One integration entry for runs with :class:`~twistkit.models.perturbations.Perturbations`.

:func:`integrate_perturbed` chooses the integrator from the perturbations of a run and
otherwise calls :func:`twistkit.solve.integrate.integrate` exactly as before:

* ``noise > 0``: :func:`twistkit.solve.sde.solve_sde` (SRA1, fixed step ``dt``);
* ``delay > 0``: :func:`twistkit.solve.dde.solve_dde` (method of steps; the run's
  ``rtol``, ``atol`` and ``max_step``), history the initial state held constant;
* otherwise the run's ODE method.

Frequency offsets and partial control are in the problem
(:class:`~twistkit.models.perturbations.PerturbedProblem`); they enter the SDE and DDE
solvers as their ``forcing`` and as per-node gains, and the ODE methods as a right-hand
side whose coupling part is the base problem's compiled kernel.

Runs over several segments (:func:`twistkit.experiments.steady.run_to_steady_state`) call
this once per segment: the noise of each segment has its own seed (derived from the run's
seed and the segment's first step), and a delayed run restarts each segment from its state
held constant (the equilibria and their stability are those of the DDE; the transient is
not continued exactly across segments).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.models.perturbations import Perturbations, PerturbedProblem
from twistkit.params import RunSettings
from twistkit.solve.dde import DDEOptions, DelayedFeedback, solve_dde
from twistkit.solve.integrate import FunctionProblem, integrate
from twistkit.solve.kernels import make_rhs
from twistkit.solve.sde import SDEOptions, solve_sde
from twistkit.solve.solution import Solution

__all__ = ["integrate_perturbed", "noise_seed"]

_NOISE_STREAM = 0x6E6F697365  # "noise": keeps the noise apart from the initial condition


def noise_seed(seed: int, step0: int = 0) -> int:
    """Seed of the noise of a run of ``seed`` from step ``step0`` on (a ``SeedSequence`` of
    both, so it is independent of the initial condition drawn with ``seed``)."""
    ss = np.random.SeedSequence([int(seed), _NOISE_STREAM, int(step0)])
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))


def _coupling_rhs(problem: PerturbedProblem):
    """``f_0`` with the base problem's kernel backend (compiled where it has a kernel)."""
    return make_rhs(problem.coupling)


def _masked(problem: PerturbedProblem, with_forcing: bool) -> FunctionProblem:
    fc = _coupling_rhs(problem)
    g1, g3 = problem.gain1, problem.gain3
    dom = problem.delta_omega if with_forcing else np.zeros(problem.n)
    cubic = bool(np.any(g3))

    def rhs(t, v):
        out = fc(t, v) + dom - g1 * v
        if cubic:
            out -= g3 * v * v * v
        return out

    return FunctionProblem(rhs, problem.n)


def _grid(t_eval: np.ndarray) -> tuple[float, float, float]:
    t_eval = np.asarray(t_eval, dtype=float)
    if t_eval.ndim != 1 or t_eval.size < 2:
        raise ParameterError("t_eval", t_eval.shape, "at least two output times")
    t0, span = float(t_eval[0]), float(t_eval[-1] - t_eval[0])
    return t0, span, float(t_eval[1] - t_eval[0])


def _shift(sol: Solution, t0: float, t_eval: np.ndarray, name: str, value: Any) -> Solution:
    t = sol.t + t0
    ref = np.asarray(t_eval, dtype=float)[: t.size]
    if t.size and np.max(np.abs(t - ref)) > 1e-9 * max(1.0, abs(float(ref[-1]))):
        raise ParameterError(name, value, "output times on the step grid (save_every and "
                             "t_end multiples of dt)", "inconsistent")
    return dataclasses.replace(sol, t=ref.copy() if t.size else t)


def integrate_perturbed(
    problem: Any,
    v0: np.ndarray,
    t_eval: np.ndarray,
    settings: RunSettings,
    perturbations: Perturbations | None,
    *,
    progress: Any = None,
) -> Solution:
    """Integrate ``problem`` from ``v0`` with the integrator ``perturbations`` call for.

    Parameters
    ----------
    problem : Problem
        From :meth:`twistkit.models.spec.ModelSpec.build` (a
        :class:`~twistkit.models.perturbations.PerturbedProblem` with frequency offsets or
        partial control).
    v0 : ndarray
        State at ``t_eval[0]``.
    t_eval : ndarray
        Output times (equispaced for noise: ``save_every`` and the span multiples of
        ``dt``).
    settings : RunSettings
        Method and tolerances of the ODE and DDE solvers; ``seed`` seeds the noise
        (:func:`noise_seed`).
    perturbations : Perturbations or None
        ``None`` (or defaults): exactly :func:`~twistkit.solve.integrate.integrate`.

    Returns
    -------
    Solution
        Never raises for a failed integration (``status``).

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> from twistkit.models.perturbations import Perturbations
    >>> prob = tk.KuramotoProblem(tk.Params(n=50, kappa=0.3, b1=0.5))
    >>> sol = integrate_perturbed(prob, np.full(50, 0.1), np.linspace(0, 20, 3),
    ...                           tk.RunSettings(t_end=20), Perturbations(delay=0.5))
    >>> sol.method, bool(np.abs(sol.y[-1]).max() < 1e-3)
    ('dde-rk45', True)
    """
    pert = perturbations
    perturbed = isinstance(problem, PerturbedProblem)
    if (pert is None or (pert.noise == 0 and pert.delay == 0)) and not perturbed:
        return integrate(problem, v0, t_eval, settings, progress=progress)
    v0 = np.asarray(v0, dtype=float)
    if pert is not None and pert.noise > 0:
        t0, span, every = _grid(t_eval)
        step0 = int(round(t0 / pert.dt))
        opts = SDEOptions(t_end=span, dt=pert.dt, D=pert.noise,
                          seed=noise_seed(settings.seed, step0), save_every=every)
        if perturbed and bool(problem.mask.all()):
            sol = solve_sde(problem.base, v0, opts, forcing=problem.delta_omega,
                            progress=progress)
        elif perturbed:
            sol = solve_sde(_masked(problem, True), v0, opts, progress=progress)
        else:
            sol = solve_sde(problem, v0, opts, progress=progress)
        return _shift(sol, t0, t_eval, "dt", pert.dt)
    if pert is not None and pert.delay > 0:
        t0, span, every = _grid(t_eval)
        opts_d = DDEOptions(tau=pert.delay, t_end=span, save_every=every, rtol=settings.rtol,
                            atol=settings.atol, max_step=settings.max_step)
        if perturbed:
            parts = DelayedFeedback(_coupling_rhs(problem), problem.gain1, problem.gain3)
            sol = solve_dde(parts, v0, opts_d, forcing=problem.delta_omega, progress=progress)
        else:
            sol = solve_dde(problem, v0, opts_d, progress=progress)
        return _shift(sol, t0, t_eval, "delay", pert.delay)
    return integrate(_masked(problem, True), v0, t_eval, settings, progress=progress)
