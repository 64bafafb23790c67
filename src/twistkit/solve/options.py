"""Option objects of the solvers: step control, outputs, compute and build policy.

Frozen dataclasses validated in their constructors (:class:`~twistkit.errors.ParameterError`
naming the field).  :class:`StepControl` is what every adaptive ODE solver reads;
:class:`OutputOptions` and :class:`ComputeOptions` shape a compiled run's memory and
threads; :class:`BuildPolicy` says which compiled code a run may use and whether its first
serial numba run builds the ahead-of-time library (:mod:`twistkit.solve.kernels._native`):
compilation happens only there, in :func:`twistkit.solve.kernels.warm_up`, and when numba
first compiles a kernel a run needs.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any

from twistkit.errors import ParameterError
from twistkit.guards import DEFAULT_MAX_STEPS

__all__ = ["StepControl", "OutputOptions", "ComputeOptions", "BuildPolicy"]


def _positive(obj: Any, name: str, *, allow_inf: bool = False) -> None:
    value = getattr(obj, name)
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, f"a number {name} > 0", "not a number") from None
    finite = math.isfinite(x) or (allow_inf and x == math.inf)
    if isinstance(value, bool) or not (x > 0 and finite):
        raise ParameterError(name, value, f"{name} > 0" + ("" if allow_inf else ", finite"))
    object.__setattr__(obj, name, x)


def _flag(obj: Any, name: str) -> None:
    value = getattr(obj, name)
    if not isinstance(value, bool):
        raise ParameterError(name, value, "True or False")


@dataclass(frozen=True)
class StepControl:
    """Step-size control of an adaptive solver, as for SciPy's ``solve_ivp``.

    Parameters
    ----------
    rtol, atol : float
        Relative and absolute tolerances, ``> 0``.
    max_step : float
        Largest step, ``> 0`` (``inf``: no limit).
    max_steps : int, optional
        Most steps of one integration (default :data:`~twistkit.guards.DEFAULT_MAX_STEPS`);
        a run that reaches it stops with ``Status.MAX_STEPS``.

    Examples
    --------
    >>> StepControl(rtol=1e-8, atol=1e-10).limit
    1000000
    """

    rtol: float = 1e-10
    atol: float = 1e-12
    max_step: float = math.inf
    max_steps: int | None = None

    def __post_init__(self) -> None:
        _positive(self, "rtol")
        _positive(self, "atol")
        _positive(self, "max_step", allow_inf=True)
        m = self.max_steps
        if m is not None:
            if isinstance(m, bool) or not isinstance(m, numbers.Integral) or m < 1:
                raise ParameterError("max_steps", m, "an integer max_steps >= 1")
            object.__setattr__(self, "max_steps", int(m))

    @property
    def limit(self) -> int:
        """``max_steps``, or :data:`~twistkit.guards.DEFAULT_MAX_STEPS` when not given."""
        return DEFAULT_MAX_STEPS if self.max_steps is None else int(self.max_steps)

    @classmethod
    def of(cls, settings: Any) -> StepControl:
        """The step control of a :class:`~twistkit.params.RunSettings`."""
        return cls(settings.rtol, settings.atol, settings.max_step, settings.max_steps)


@dataclass(frozen=True)
class OutputOptions:
    """What a compiled run keeps of its states.

    Parameters
    ----------
    save_initial : bool
        False: ``t_eval[0]`` is only the initial time, not an output time, and the solution
        holds the states at ``t_eval[1:]`` (a large run that asks for its final state alone
        keeps no copy of the initial one: ``8 n`` bytes less).
    overwrite_y0 : bool
        Use ``y0`` (float64, contiguous) as the state array instead of a copy (``8 n``
        bytes less; ``y0`` then holds the final state).

    Examples
    --------
    >>> OutputOptions(save_initial=False).overwrite_y0
    False
    """

    save_initial: bool = True
    overwrite_y0: bool = False

    def __post_init__(self) -> None:
        _flag(self, "save_initial")
        _flag(self, "overwrite_y0")


@dataclass(frozen=True)
class ComputeOptions:
    """How a compiled run uses the machine.

    Parameters
    ----------
    parallel : bool, optional
        Use the threaded kernels (default: :func:`twistkit.solve.kernels.use_parallel`
        ``(n)``).  Serial and threaded runs do the same arithmetic in the same order:
        bitwise the same results, whatever the number of threads.
    chunk_work : float
        Steps per chunk are ``max(1, chunk_work / n)``; progress is reported and Ctrl-C is
        honoured between chunks.

    Examples
    --------
    >>> ComputeOptions(parallel=False).chunk_work
    400000.0
    """

    parallel: bool | None = None
    chunk_work: float = 4e5

    def __post_init__(self) -> None:
        if self.parallel is not None:
            _flag(self, "parallel")
        _positive(self, "chunk_work")


@dataclass(frozen=True)
class BuildPolicy:
    """Which compiled code a run may use, and what its first use may build.

    Parameters
    ----------
    native : bool
        A serial run uses the ahead-of-time library (:mod:`twistkit.solve.kernels._native`)
        when it has been built (same compiled code, bitwise the same results, no numba
        start-up); False keeps numba.
    build_native : bool
        After a serial run that used numba, build that library (once per process, several
        seconds) so that later processes skip numba's start-up.  A caller on a critical
        path (the first run of a reproduction with an empty cache, which the other workers
        wait for) passes False and leaves it to a later run or to ``twistkit warmup``.

    Examples
    --------
    >>> BuildPolicy(build_native=False).native
    True
    """

    native: bool = True
    build_native: bool = True

    def __post_init__(self) -> None:
        _flag(self, "native")
        _flag(self, "build_native")
