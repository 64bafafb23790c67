"""A batched stepper: advance several states of one problem from segment to segment.

In the spirit of diffrax's ``init``/``step``: :meth:`BatchStepper.init` makes a
:class:`StepperState` from initial states, :meth:`BatchStepper.advance` integrates its
members over one segment and returns the new state, :meth:`BatchStepper.derivative`
evaluates the right-hand side at the members' states.  Each member is integrated by the
compiled DOP853 (:func:`twistkit.solve.kernels.integrator.integrate_spec`) exactly as a
call of ``dop853-numba`` over the same segment would, so the states are bitwise those of
the plain integrator run segment by segment.  A member whose integration fails keeps the
last state it reached and its status, and is not advanced again.

Samplers that follow many independent states (basins of attraction) use it instead of
the compiled kernels themselves.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from twistkit.errors import ParameterError
from twistkit.models.base import KernelSpec
from twistkit.solve.kernels.integrator import integrate_spec
from twistkit.solve.options import BuildPolicy, StepControl
from twistkit.solve.solution import Status
from twistkit.solve.solver import Integrable

__all__ = ["StepperState", "BatchStepper"]


@dataclass(frozen=True)
class StepperState:
    """The members of a batch: times reached, states and statuses.

    Attributes
    ----------
    t : ndarray, shape (m,)
        Time each member has reached.
    y : ndarray, shape (m, n)
        The members' states at ``t`` (the last finite state of a failed member).
    status : tuple of Status
        ``SUCCESS`` while a member integrates, else why its last segment failed.

    Examples
    --------
    >>> s = StepperState(np.zeros(2), np.zeros((2, 3)), (Status.SUCCESS, Status.STIFF))
    >>> s.active.tolist(), s.size
    ([True, False], 2)
    """

    t: np.ndarray
    y: np.ndarray
    status: tuple[Status, ...] = field(default=())

    @property
    def size(self) -> int:
        """Number of members."""
        return int(self.y.shape[0])

    @property
    def active(self) -> np.ndarray:
        """Which members are still integrated (their last segment succeeded)."""
        return np.array([s is Status.SUCCESS for s in self.status], dtype=bool)


class BatchStepper:
    """Advance a batch of states of ``problem`` with the compiled DOP853, segment by segment.

    Parameters
    ----------
    problem : Integrable
        A problem with a compiled kernel (``kernel_spec()`` is not ``None``).
    step : StepControl, optional
        Tolerances and step limits of every segment.
    threads : int
        Threads sharing the members of one :meth:`advance` (the compiled code releases the
        GIL); 1 runs them one after the other.
    build : BuildPolicy, optional
        Build policy of the compiled DOP853.

    Examples
    --------
    >>> import twistkit as tk
    >>> prob = tk.KuramotoProblem(tk.Params(n=16, q=1, kappa=0.25, b1=0.5), backend="numpy")
    >>> stepper = BatchStepper(prob, StepControl(rtol=1e-8, atol=1e-10))
    >>> state = stepper.init(np.full((2, 16), 0.1))
    >>> state = stepper.advance(stepper.advance(state, 5.0), 10.0)
    >>> state.t.tolist(), bool(np.abs(state.y).max() < 0.01)
    ([10.0, 10.0], True)
    """

    def __init__(self, problem: Integrable, step: StepControl | None = None, *,
                 threads: int = 1, build: BuildPolicy | None = None):
        spec = problem.kernel_spec()
        if spec is None:
            raise ParameterError("problem", type(problem).__name__,
                                 "a problem with a compiled kernel", "no kernel_spec()")
        if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
            raise ParameterError("threads", threads, "an integer threads >= 1")
        self.spec: KernelSpec = spec
        self.n = spec.n
        self.step = step or StepControl()
        self.threads = threads
        self.build = build or BuildPolicy()
        self._local = threading.local()  # one compiled rhs (with its work rows) per thread

    def init(self, y0: np.ndarray, t0: float = 0.0) -> StepperState:
        """The batch of the initial states ``y0`` (shape ``(m, n)``, or ``(n,)`` for one)
        at time ``t0``."""
        y = np.array(y0, dtype=float, ndmin=2)
        if y.ndim != 2 or y.shape[1] != self.n:
            raise ParameterError("y0", y.shape, f"states of shape (m, {self.n})")
        m = y.shape[0]
        return StepperState(np.full(m, float(t0)), y, (Status.SUCCESS,) * m)

    def advance(self, state: StepperState, t_next: float,
                members: Sequence[int] | None = None) -> StepperState:
        """Integrate the active members (of ``members``, default all) from their times to
        ``t_next``; the new state (``state`` itself is not changed)."""
        todo = [i for i in (range(state.size) if members is None else members)
                if state.status[i] is Status.SUCCESS and state.t[i] < t_next]
        t, y, status = state.t.copy(), state.y.copy(), list(state.status)

        def one(i: int) -> None:
            sol = integrate_spec(self.spec, y[i], np.array([t[i], t_next]), self.step,
                                 build=self.build)
            if sol.status is not Status.SUCCESS:
                status[i] = sol.status
                return
            y[i] = sol.y[-1]
            t[i] = t_next

        if self.threads > 1 and len(todo) > 1:
            from concurrent.futures import ThreadPoolExecutor  # only for batches of runs

            with ThreadPoolExecutor(max_workers=min(self.threads, len(todo))) as pool:
                list(pool.map(one, todo))
        else:
            for i in todo:
                one(i)
        return replace(state, t=t, y=y, status=tuple(status))

    def derivative(self, state: StepperState) -> np.ndarray:
        """``f(y)`` of every member (shape ``(m, n)``), by the compiled right-hand side."""
        rhs = self._local.__dict__.get("rhs")
        if rhs is None:
            from twistkit.solve.kernels.numba_backend import NumbaRHS

            rhs = self._local.rhs = NumbaRHS(self.spec, parallel=False)
        out = np.empty_like(state.y)
        for i in range(state.size):
            rhs.into(np.ascontiguousarray(state.y[i]), out[i])
        return out
