"""The outcome of every run: one :class:`Status` enum and the :class:`Solution` of an
integration.

:class:`Status` is shared by integrations, steady states, ensemble members and sweep
records; its members are strings (``Status.SUCCESS == "success"``), so records stay plain
JSON and datasets hold the same words.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Status", "Solution", "DIVERGED_BOUND", "GROWTH_FACTOR", "diverged_message",
           "grew", "mark_divergence"]

#: Deviation from the target orbit (radians, ``max_k |v_k|``) beyond which a run is
#: ``diverged``: the coupling is bounded by ``1`` per unit time and the feedback restores, so
#: a resolved run of the controlled model never comes near it, while a blow-up (delayed cubic
#: feedback overshooting, an explicit step outside its stability region) grows through it.
DIVERGED_BOUND = 1e6
#: A run whose integrator fails (its step size collapses) while ``max_k |v_k|`` has grown
#: past this many times its start (and past ``pi``) is ``diverged``, not ``solver_failed``.
GROWTH_FACTOR = 10.0


class Status(enum.StrEnum):
    """Outcome of a run, with a readable :attr:`message`.

    One enum shared by solutions, steady states, ensemble members and sweep records; a
    ``str`` enum, so it compares equal to (and is stored as) its value.

    Attributes
    ----------
    SUCCESS, SOLVER_FAILED, DIVERGED, NONFINITE, ERROR, MISSING, MAX_STEPS, STIFF
        The members; ``Status("nonfinite")`` looks one up by value.  ``DIVERGED``: the
        deviation from the target grew past :data:`DIVERGED_BOUND`, or the step size
        collapsed while it grew (:data:`GROWTH_FACTOR`): the dynamics, not the numerics,
        left the target.  ``SOLVER_FAILED``: a numerical failure of a bounded solution.
    message : str
        Readable explanation of the outcome.
    ok : bool
        ``True`` for ``SUCCESS``.

    Examples
    --------
    >>> Status.SUCCESS == "success", Status("nonfinite").message
    (True, 'the state became non-finite (inf or nan)')
    """

    SUCCESS = "success"
    SOLVER_FAILED = "solver_failed"
    DIVERGED = "diverged"
    NONFINITE = "nonfinite"
    ERROR = "error"
    MISSING = "missing"
    MAX_STEPS = "max_steps"
    STIFF = "stiff"

    @property
    def message(self) -> str:
        return _MESSAGES[self]

    @property
    def ok(self) -> bool:
        return self is Status.SUCCESS


_MESSAGES = {
    Status.SUCCESS: "integration finished",
    Status.SOLVER_FAILED: "the integrator failed",
    Status.DIVERGED: "the deviation from the target grew without bound; start closer to the "
    "target (--init gaussian:1e-3), or lower b3 or the delay tau",
    Status.NONFINITE: "the state became non-finite (inf or nan)",
    Status.ERROR: "the run raised an error",
    Status.MISSING: "not computed yet",
    Status.MAX_STEPS: "the step limit was reached before the final time (raise max_steps, "
    "or shorten the run)",
    Status.STIFF: "the problem appears stiff; try method Radau",
}


@dataclass
class Solution:
    """Result of :func:`twistkit.solve.integrate.integrate`.

    Attributes
    ----------
    t : ndarray, shape (m,)
        Output times reached (all requested ones on success).
    y : ndarray, shape (m, n)
        States at ``t``.
    status : Status
    message : str
        Readable explanation (solver message on failure).
    nfev, njev, nlu, nsteps : int
        Right-hand-side evaluations, Jacobian evaluations, LU decompositions, steps taken.
    wall_s : float
        Wall-clock seconds spent in the integrator.
    method : str
        The integrator that ran.
    extra : dict
        Method-specific counters (``nrejected``, ``kernel``, ``fallback``).

    Examples
    --------
    >>> import twistkit as tk
    >>> p = tk.Params(n=50, q=1, kappa=0.2, b1=0.5, b3=0.5)
    >>> sol = tk.simulate(p, tk.RunSettings(t_end=10, save_every=5)).solution
    >>> sol.status, sol.t.tolist(), sol.y.shape
    (<Status.SUCCESS: 'success'>, [0.0, 5.0, 10.0], (3, 50))
    """

    t: np.ndarray
    y: np.ndarray
    status: Status
    message: str
    nfev: int = 0
    njev: int = 0
    nlu: int = 0
    nsteps: int = 0
    wall_s: float = 0.0
    method: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status is Status.SUCCESS

    def last(self) -> Solution:
        """The same solution holding only its last output (for ``keep="final"``)."""
        return Solution(self.t[-1:], self.y[-1:].copy(), self.status, self.message, self.nfev,
                        self.njev, self.nlu, self.nsteps, self.wall_s, self.method, self.extra)


def grew(vmax: float, v0max: float) -> bool:
    """Whether ``max |v| = vmax`` at a failure means the solution was growing: past
    :data:`DIVERGED_BOUND`, or past :data:`GROWTH_FACTOR` times ``max(v0max, pi)``.

    Examples
    --------
    >>> grew(50.0, 1.0), grew(2.0, 1.0), grew(2e6, 1e6)
    (True, False, True)
    """
    return bool(vmax > DIVERGED_BOUND or vmax > GROWTH_FACTOR * max(float(v0max), np.pi))


def diverged_message(method: str, vmax: float, t: float, how: str) -> str:
    """The message of a ``diverged`` run: what happened physically and what to try.

    Examples
    --------
    >>> diverged_message("dde-rk45", 3e6, 2.5, "past the bound 1e+06")[:40]
    'dde-rk45: the deviation from the target '
    """
    return (f"{method}: the deviation from the target grew to max |v| = {vmax:.3g} by "
            f"t = {t:g} ({how}): the solution diverges from this start; start closer to the "
            "target (--init gaussian:1e-3), or lower b3 or the delay tau")


def mark_divergence(sol: Solution, y0: np.ndarray) -> Solution:
    """``sol`` with a divergence reported as :attr:`Status.DIVERGED`.

    A finished run whose deviation left :data:`DIVERGED_BOUND`, and a ``solver_failed``
    run whose last state had grown (:func:`grew`), become ``diverged`` (the outputs kept
    are those within the bound); every other solution is returned as it is.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.array([0.0, 1.0]); y = np.array([[1.0], [5e6]])
    >>> mark_divergence(Solution(t, y, Status.SUCCESS, "ok", method="m"), y[0]).status
    <Status.DIVERGED: 'diverged'>
    """
    if sol.status not in (Status.SUCCESS, Status.SOLVER_FAILED) or not len(sol.t):
        return sol
    with np.errstate(invalid="ignore"):
        norms = np.max(np.abs(sol.y), axis=1)
    if not np.all(np.isfinite(norms)):
        return sol
    v0max = float(np.max(np.abs(y0))) if np.size(y0) else 0.0
    vmax = float(norms[-1])
    if np.any(norms > DIVERGED_BOUND):
        first = int(np.argmax(norms > DIVERGED_BOUND))
        msg = diverged_message(sol.method, float(norms[first]), float(sol.t[first]),
                               f"past the bound {DIVERGED_BOUND:g}")
        keep = slice(0, max(first, 1))
    elif sol.status is Status.SOLVER_FAILED and grew(vmax, v0max):
        msg = diverged_message(sol.method, vmax, float(sol.t[-1]),
                               f"{sol.message}; up from {v0max:.3g} at the start")
        keep = slice(None)
    else:
        return sol
    return Solution(sol.t[keep], sol.y[keep], Status.DIVERGED, msg, sol.nfev, sol.njev,
                    sol.nlu, sol.nsteps, sol.wall_s, sol.method, sol.extra)
