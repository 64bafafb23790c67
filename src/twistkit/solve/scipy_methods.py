"""SciPy's ``solve_ivp`` methods behind the :class:`~twistkit.solve.solution.Solution` contract.

``DOP853`` is the paper's solver and twistkit's reference; a failed integration is returned
with its :class:`~twistkit.solve.solution.Status` and message, never raised.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from twistkit.params import RunSettings
from twistkit.solve.solution import Solution, Status

__all__ = ["scipy_method", "EVALS_PER_STEP", "JACOBIAN_BYTES", "implicit_memory_bytes"]

#: Right-hand-side evaluations per step that count against ``max_steps`` for SciPy's
#: methods (the step limit is enforced by counting evaluations in the rhs wrapper): the
#: stages of the explicit methods; implicit methods also pay ``n`` evaluations per
#: finite-difference Jacobian, added per step as an upper bound.
EVALS_PER_STEP = {"DOP853": 13, "RK45": 7, "RK23": 4}


#: Bytes per squared unknown that SciPy's implicit methods hold: the dense finite-difference
#: Jacobian (8 n^2) and its LU factors (Radau: a real and a complex factorisation, 8 + 16 n^2;
#: BDF and LSODA: one real factorisation, 8 n^2).
JACOBIAN_BYTES = {"Radau": 32.0, "BDF": 16.0, "LSODA": 16.0}


def implicit_memory_bytes(name: str, size: int) -> float:
    """Memory of method ``name``'s dense Jacobian and factors for ``size`` unknowns (0 for an
    explicit method).

    Examples
    --------
    >>> implicit_memory_bytes("Radau", 1000), implicit_memory_bytes("DOP853", 10**6)
    (32000000.0, 0.0)
    """
    return JACOBIAN_BYTES.get(name, 0.0) * float(size) ** 2


#: Stability boundary ``h |lambda|`` of the explicit methods on the negative real axis for
#: the stiffness test (Hairer's 6.1 for DOP853 and 3.25 for DOPRI5 = RK45).
STABILITY_BOUNDARY = {"DOP853": 6.1, "RK45": 3.25, "RK23": 2.5}


class _StepLimit(Exception):
    """Raised inside the rhs wrapper when the evaluation budget is spent (or, ``stiff``,
    when the stiffness test says the run cannot finish within it)."""

    def __init__(self, t: float, stiff: bool = False):
        super().__init__(t)
        self.t, self.stiff = t, stiff


class _StiffnessTest:
    """Hairer's stiffness test from the outside of an explicit Runge-Kutta method.

    The last stage of SciPy's DOP853 and RK45 (and RK23) is evaluated at ``t + h`` (``c = 1``)
    and the next call is ``f(t + h, y_new)`` (FSAL): two consecutive evaluations at the same
    time give ``h lambda ~ h |f(y_new) - f(Y_s)| / |y_new - Y_s|``, Hairer's estimate
    (:mod:`twistkit.solve.kernels._dop853`).  15 values above the stability boundary
    without 6 below in between, at a step too small to finish within the step budget, mean
    the problem is stiff.
    """

    def __init__(self, boundary: float, t_end: float):
        self.boundary, self.t_end = boundary, t_end
        self.t: float | None = None
        self.y: np.ndarray = np.empty(0)
        self.f: np.ndarray = np.empty(0)
        self.step_start: float | None = None
        self.pending: tuple[float, float] | None = None  # (t + h, h lambda) of the last step
        self.positive = self.negative = 0

    def check(self, t: float, y: np.ndarray, f: np.ndarray, steps_left: int) -> bool:
        stiff = False
        if self.pending is not None and t != self.pending[0]:
            t_new, hlamb = self.pending
            self.pending = None
            if t > t_new:  # the step was accepted (a rejected one restarts before t_new)
                h = t_new - (self.step_start or 0.0)
                self.step_start = t_new
                if hlamb > self.boundary:
                    self.positive += 1
                    self.negative = 0
                    if self.positive >= 15:
                        self.positive = 0
                        stiff = (self.t_end - t_new) > steps_left * h
                else:
                    self.negative += 1
                    if self.negative >= 6:
                        self.positive = 0
        if self.step_start is None:
            self.step_start = t
        elif self.t is not None and t == self.t and t > self.step_start:
            dy = float(np.linalg.norm(y - self.y))
            if dy > 0:
                h = t - self.step_start
                self.pending = (t, h * float(np.linalg.norm(f - self.f)) / dy)
        self.t, self.y, self.f = t, np.array(y, copy=True), np.array(f, copy=True)
        return stiff


def _counting(name: str, accepted: list[int]) -> type | str:
    """SciPy's solver class ``name`` counting its accepted steps in ``accepted[0]`` (``name``
    itself when SciPy has no such class: ``solve_ivp`` then reports the unknown method)."""
    import scipy.integrate as si

    base = getattr(si, name, None)
    if not (isinstance(base, type) and issubclass(base, si.OdeSolver)):
        return name

    class Counted(base):  # type: ignore[misc, valid-type]
        def _step_impl(self):  # one accepted step (rejected ones retry inside)
            ok, message = super()._step_impl()
            if ok:
                accepted[0] += 1
            return ok, message

    Counted.__name__ = name
    return Counted


def scipy_method(name: str) -> Callable[..., Solution]:
    """SciPy's ``solve_ivp`` method ``name`` as ``run(rhs, y0, t_eval, settings, progress)``
    over a right-hand-side callable (``settings`` gives ``rtol``, ``atol``, ``max_step``)."""

    def run(
        rhs: Callable[[float, np.ndarray], np.ndarray],
        y0: np.ndarray,
        t_eval: np.ndarray,
        settings: RunSettings,
        progress: Callable[[float], None] | None = None,
    ) -> Solution:
        rtol, atol, max_step = settings.rtol, settings.atol, settings.max_step
        steps = settings.step_limit
        per_step = EVALS_PER_STEP.get(name, 13 + np.size(y0))
        budget = steps * per_step + 2
        last = [float(t_eval[0]), time.monotonic()]
        count = [0]
        accepted = [0]
        boundary = STABILITY_BOUNDARY.get(name)
        test = None if boundary is None else _StiffnessTest(boundary, float(t_eval[-1]))

        def f(t, y):
            count[0] += 1
            if count[0] > budget:
                raise _StepLimit(last[0])
            if t > last[0]:
                last[0] = t
                now = time.monotonic()
                if progress is not None and now - last[1] > 0.1:
                    last[1] = now
                    progress(t)
            out = rhs(t, y)
            if test is not None and test.check(t, y, out, (budget - count[0]) // per_step):
                raise _StepLimit(t, stiff=True)
            return out

        from scipy.integrate import solve_ivp  # SciPy's integrators load with the first run

        t0 = time.perf_counter()
        try:
            with np.errstate(over="ignore", invalid="ignore"):
                res = solve_ivp(
                    f,
                    (float(t_eval[0]), float(t_eval[-1])),
                    np.asarray(y0, dtype=float),
                    method=_counting(name, accepted),
                    t_eval=t_eval,
                    rtol=rtol,
                    atol=atol,
                    max_step=max_step,
                )
        except _StepLimit as stop:
            # solve_ivp keeps nothing of an interrupted run: the initial state is returned.
            y0 = np.asarray(y0, dtype=float)
            what = (f"the problem appears stiff (Hairer's test; at its stable step the run "
                    f"needs more than max_steps = {steps} steps); try method Radau"
                    if stop.stiff else f"the step limit max_steps = {steps} was reached "
                    f"({count[0] - 1} rhs evaluations)")
            return Solution(
                t=np.asarray(t_eval[:1], dtype=float), y=y0.reshape(1, -1).copy(),
                status=Status.STIFF if stop.stiff else Status.MAX_STEPS,
                message=f"{name} stopped near t = {stop.t:g} of {float(t_eval[-1]):g}: {what}",
                nfev=count[0], wall_s=time.perf_counter() - t0, method=name,
            )
        wall = time.perf_counter() - t0
        y0 = np.asarray(y0, dtype=float)
        y = np.asarray(res.y, dtype=float).T.reshape(-1, y0.size).copy()
        t = np.asarray(res.t, dtype=float)
        if res.status == 0 and np.all(np.isfinite(y)):
            status, msg = Status.SUCCESS, Status.SUCCESS.message
        elif y.size and not np.all(np.isfinite(y)):
            good = np.all(np.isfinite(y), axis=1)
            first_bad = int(np.argmin(good)) if not good.all() else len(t)
            tb = float(t[first_bad]) if first_bad < len(t) else float("nan")
            status = Status.NONFINITE
            msg = f"{Status.NONFINITE.message} at t = {tb:g}"
            t, y = t[:first_bad], y[:first_bad]
        else:
            reached = float(t[-1]) if len(t) else float(t_eval[0])
            last_state = y[-1] if len(y) else y0
            with np.errstate(all="ignore"):
                finite_rhs = bool(np.all(np.isfinite(rhs(reached, last_state))))
            status = Status.SOLVER_FAILED if finite_rhs else Status.NONFINITE
            why = "no step size met the tolerances" if finite_rhs else (
                "nan or inf in the right-hand side"
            )
            msg = (
                f"{name} stopped at t = {reached:g} of {float(t_eval[-1]):g}: "
                f"{res.message} ({why})"
            )
        return Solution(
            t=t,
            y=y,
            status=status,
            message=msg,
            nfev=int(res.nfev),
            njev=int(res.njev),
            nlu=int(res.nlu),
            nsteps=accepted[0],
            wall_s=wall,
            method=name,
        )

    run.__name__ = f"scipy_{name}"
    return run
