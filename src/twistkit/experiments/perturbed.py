"""One integration entry for runs with :class:`~twistkit.models.perturbations.Perturbations`.

:func:`integrate_perturbed` asks the solver door (:func:`twistkit.solve.integrate.select_solver`)
for the solver of the run and calls it:

* ``noise > 0``: the SDE solver (SRA1, fixed step ``dt``);
* ``delay > 0``: the DDE solver (method of steps; the run's ``rtol``, ``atol`` and
  ``max_step``), history the initial state held constant;
* otherwise the run's ODE method.

Frequency offsets and partial control are in the problem
(:class:`~twistkit.models.perturbations.PerturbedProblem`); every solver integrates them
through the problem's ``feedback_split()``: the coupling part is the base problem's
compiled kernel, the offsets a forcing and the feedback per node.

Runs over several segments (:func:`twistkit.experiments.steady.run_to_steady_state`) call
this once per segment: the noise of each segment has its own seed (derived from the run's
seed and the segment's first step, :func:`noise_seed`), and a delayed run restarts each
segment from its state held constant (the equilibria and their stability are those of the
DDE; the transient is not continued exactly across segments).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from twistkit.models.base import Problem
from twistkit.models.perturbations import Perturbations
from twistkit.params import RunSettings
from twistkit.solve.integrate import select_solver
from twistkit.solve.options import BuildPolicy
from twistkit.solve.sde import noise_seed
from twistkit.solve.solution import Solution, mark_divergence

__all__ = ["integrate_perturbed", "noise_seed"]


def integrate_perturbed(
    problem: Problem,
    v0: np.ndarray,
    t_eval: np.ndarray,
    settings: RunSettings,
    perturbations: Perturbations | None,
    *,
    progress: Any = None,
    build: BuildPolicy | None = None,
) -> Solution:
    """Integrate ``problem`` from ``v0`` with the solver ``perturbations`` call for.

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
    progress : callable, optional
        Receives the time reached now and then.
    build : BuildPolicy, optional
        Build policy of the compiled DOP853 (ODE runs).

    Returns
    -------
    Solution
        Never raises for a failed integration (``status``).

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> prob = tk.KuramotoProblem(tk.Params(n=50, kappa=0.3, b1=0.5))
    >>> sol = integrate_perturbed(prob, np.full(50, 0.1), np.linspace(0, 20, 3),
    ...                           tk.RunSettings(t_end=20), Perturbations(delay=0.5))
    >>> sol.method, bool(np.abs(sol.y[-1]).max() < 1e-3)
    ('dde-rk45', True)
    """
    solver = select_solver(problem, settings, perturbations, build=build)
    v0 = np.asarray(v0, dtype=float)
    return mark_divergence(solver.solve(problem, v0, np.asarray(t_eval, dtype=float),
                                        settings, progress), v0)
