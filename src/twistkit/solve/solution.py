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

__all__ = ["Status", "Solution"]


class Status(enum.StrEnum):
    """Outcome of a run, with a readable :attr:`message`.

    One enum shared by solutions, steady states, ensemble members and sweep records; a
    ``str`` enum, so it compares equal to (and is stored as) its value.

    Attributes
    ----------
    SUCCESS, SOLVER_FAILED, NONFINITE, ERROR, MISSING, MAX_STEPS, STIFF
        The members; ``Status("nonfinite")`` looks one up by value.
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
