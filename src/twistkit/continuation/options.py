"""Validated options of :func:`twistkit.continuation.continuation`.

:class:`ContinuationOptions` holds the parameter and its range, where a bifurcating branch
ends (``r_max``), the BLAS threads, and four groups: the arclength step
(:class:`~twistkit.continuation.base.StepControl`), Newton
(:class:`~twistkit.continuation.base.NewtonOptions`), events (:class:`EventOptions`: user
points and the event detectors) and branch switching (:class:`SwitchOptions`).  Each is a
frozen dataclass validated in its constructor (:class:`~twistkit.errors.ParameterError`
naming the field); the range checks that need several groups are made by
:class:`ContinuationOptions`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from twistkit.continuation.base import (
    DS_MAX,
    PARAMETERS,
    NewtonOptions,
    StepControl,
    finite_option,
)
from twistkit.continuation.detectors import (
    DEFAULT_DETECTORS,
    Detector,
    UserPointDetector,
)
from twistkit.continuation.linalg import check_linear_algebra
from twistkit.errors import ParameterError
from twistkit.params import Params

__all__ = ["ContinuationOptions", "EventOptions", "SwitchOptions", "StepControl",
           "NewtonOptions", "PARAMETERS", "LATTICE_CHOICES", "MAX_GAIN", "parameter_value"]

#: Choices of :attr:`SwitchOptions.lattice`.
LATTICE_CHOICES = ("node", "midpoint", "both")
#: Largest gain ``b1`` / ``b3`` of a range.  Every crossing of the twisted state lies below
#: the coupling's norm (at most 2), and a bifurcating branch is evaluated as
#: ``F(v; start) - (p - start) v``, whose rounding ``eps |p - start| |v|^3`` stays below
#: Newton's tolerance (1e-10) over such a span; far beyond it the branches are rounding.
MAX_GAIN = 1e4


def _check_parameter_name(param: str) -> None:
    if param not in PARAMETERS:
        raise ParameterError("param", param, "one of " + ", ".join(PARAMETERS), "unknown")


def parameter_value(params: Params, param: str) -> float:
    """The value of the continuation parameter ``param`` in ``params`` (the natural start of a
    branch), after checking that ``param`` is one of :data:`PARAMETERS`.

    Examples
    --------
    >>> parameter_value(Params(b1=0.3), "b1")
    0.3
    """
    _check_parameter_name(param)
    return float(params.to_dict()[param])


@dataclass(frozen=True)
class EventOptions:
    """User points and event detectors (validated on construction).

    Parameters
    ----------
    at : tuple of float
        User points (AUTO's UZR): every branch is solved exactly at these parameter values
        (the same as a :class:`~.detectors.UserPointDetector` of them in ``detectors``);
        each must lie in the closed range of the parameter (checked by
        :class:`ContinuationOptions`).  Stored sorted.
    locate_tol : float
        Tolerance in the parameter of located events, ``> 0``.
    detectors : tuple of Detector
        The detectors run along every followed branch, in this order (default
        :data:`~.detectors.DEFAULT_DETECTORS`: folds, period doubling, and the branch
        points, Hopf and torus bifurcations of the rightmost eigenvalue).

    Examples
    --------
    >>> EventOptions(at=(0.5, 0.4)).at
    (0.4, 0.5)
    """

    at: tuple[float, ...] = field(default_factory=tuple)
    locate_tol: float = 1e-8
    detectors: tuple[Detector, ...] = DEFAULT_DETECTORS

    def __post_init__(self) -> None:
        at = tuple(sorted(finite_option("at", a, "finite values") for a in self.at))
        lt = finite_option("locate_tol", self.locate_tol, "locate_tol > 0")
        if lt <= 0:
            raise ParameterError("locate_tol", self.locate_tol, "locate_tol > 0")
        object.__setattr__(self, "at", at)
        object.__setattr__(self, "locate_tol", lt)
        object.__setattr__(self, "detectors", tuple(self.detectors))

    @property
    def user_values(self) -> tuple[float, ...]:
        """Every user value: ``at`` and those of the user-point detectors, sorted, once each."""
        vals = set(self.at)
        for d in self.detectors:
            if isinstance(d, UserPointDetector):
                vals.update(d.values)
        return tuple(sorted(vals))

    @property
    def scanning(self) -> tuple[Detector, ...]:
        """The detectors run along a branch: ``detectors``, and one for ``at`` if given."""
        extra = (UserPointDetector(self.at),) if self.at else ()
        return self.detectors + extra


@dataclass(frozen=True)
class SwitchOptions:
    """Branch switching at the twisted state's first instability (validated on construction).

    Parameters
    ----------
    switch : bool
        Switch onto the branch bifurcating at the twisted state's first instability.
    secondary : bool
        At the first branch point of the switched branch, switch again and trace the
        secondary branch (Keller's perpendicular switch).  Experimental, off by default:
        see the continuation tutorial (the secondary instability of the modulated branch
        interacts with the broken translation symmetry of the grid / ring).
    amplitude0 : float
        Amplitude ``r`` of the first point of a bifurcating branch, ``0 < amplitude0 <
        r_max`` (``r_max`` checked by :class:`ContinuationOptions`).
    lattice : {"node", "midpoint", "both"}
        The representative of a modulated state (sigma = 0) on a discrete ring or grid:
        odd about a node (default) or about the midpoint between two nodes.  The two are
        distinct families there, pinned oppositely by the lattice (one can be unstable
        where the other is stable; see the continuation tutorial);
        ``"both"`` follows the node family as branch 1 (kind ``"modulated"``) and the
        midpoint family as branch 2 (kind ``"modulated-midpoint"``).  For rotating waves
        (sigma != 0) the choice only fixes the phase of the profile, and ``"both"``
        follows one.

    Examples
    --------
    >>> SwitchOptions(lattice="both").families
    ('node', 'midpoint')
    """

    switch: bool = True
    secondary: bool = False
    amplitude0: float = 0.02
    lattice: str = "node"

    def __post_init__(self) -> None:
        a0 = finite_option("amplitude0", self.amplitude0, "amplitude0 > 0")
        if a0 <= 0:
            raise ParameterError("amplitude0", self.amplitude0, "0 < amplitude0 < r_max")
        if self.lattice not in LATTICE_CHOICES:
            raise ParameterError("lattice", self.lattice, "node, midpoint or both")
        object.__setattr__(self, "amplitude0", a0)
        object.__setattr__(self, "switch", bool(self.switch))
        object.__setattr__(self, "secondary", bool(self.secondary))

    @property
    def families(self) -> tuple[str, ...]:
        """The lattice families followed, in branch order."""
        return ("node", "midpoint") if self.lattice == "both" else (self.lattice,)


@dataclass(frozen=True)
class ContinuationOptions:
    """Options of a continuation run (validated on construction).

    Parameters
    ----------
    param : {"b1", "b3", "sigma", "kappa"}
        Continuation parameter.
    start, stop : float
        Range of the parameter; ``start`` is where the twisted branch starts.  Gains
        ``b1``, ``b3`` in ``[0, MAX_GAIN]`` (1e4), ``kappa`` in ``(0, 1/2]``, ``sigma`` in
        ``(-pi/2, pi/2)``.
    r_max : float
        A bifurcating branch ends when the mode-q amplitude ``r`` exceeds this, ``> 0``.
    blas_threads : int or None
        BLAS threads during the run (``threadpoolctl``), default 1: the dense LU and
        eigenvalue problems here are small (N <= a few thousand), where threaded BLAS costs
        more in synchronisation than it gains; ``None`` leaves BLAS alone.
    step : StepControl
        Arclength step control; ``step.ds`` and ``step.ds_max`` at most ``|stop - start|``
        (or ``DS_MAX`` = 0.05 when the range is shorter).
    newton : NewtonOptions
        Newton's tolerance and iterations at every point.
    events : EventOptions
        User points and event detectors; ``events.at`` must lie in ``[min(start, stop),
        max(start, stop)]``.
    switching : SwitchOptions
        Branch switching; ``switching.amplitude0`` must be below ``r_max`` (the error names
        ``amplitude0`` and says the ``r_max`` it must stay below).
    linear_algebra : {"auto", "dense", "matrix-free"}
        Linear algebra of the bifurcating branches (:mod:`~twistkit.continuation.linalg`):
        dense LU and LAPACK eigenvalues, or Newton-Krylov and Lanczos / Arnoldi on
        Jacobian-vector products; ``auto`` is dense up to
        :data:`~twistkit.continuation.linalg.CROSSOVER_N` unknowns.

    Examples
    --------
    >>> ContinuationOptions(param="b1", start=0.6, stop=0.3).step.ds
    0.01
    >>> ContinuationOptions(events=EventOptions(at=(0.4,))).events.at
    (0.4,)
    """

    param: str = "b1"
    start: float = 0.6
    stop: float = 0.3
    r_max: float = 1.5
    blas_threads: int | None = 1
    step: StepControl = field(default_factory=StepControl)
    newton: NewtonOptions = field(default_factory=NewtonOptions)
    events: EventOptions = field(default_factory=EventOptions)
    switching: SwitchOptions = field(default_factory=SwitchOptions)
    linear_algebra: str = "auto"

    def __post_init__(self) -> None:
        _check_parameter_name(self.param)
        check_linear_algebra(self.linear_algebra)
        start = finite_option("start", self.start, "a finite number")
        stop = finite_option("stop", self.stop, f"a finite number != start ({start:g})")
        if stop == start:
            raise ParameterError("stop", self.stop, f"a finite number != start ({start:g})",
                                 "equal to start")
        if self.param in ("b1", "b3") and min(start, stop) < 0:
            bad = ("start", start) if start < 0 else ("stop", stop)
            raise ParameterError(bad[0], bad[1], f"a value of {self.param} >= 0")
        if self.param in ("b1", "b3") and max(start, stop) > MAX_GAIN:
            bad = ("start", start) if start > MAX_GAIN else ("stop", stop)
            raise ParameterError(bad[0], bad[1], f"values of {self.param} in [0, {MAX_GAIN:g}]")
        if self.param == "kappa" and not (0 < min(start, stop) and max(start, stop) <= 0.5):
            raise ParameterError("stop", stop, "values of kappa in (0, 1/2]")
        if self.param == "sigma" and max(abs(start), abs(stop)) >= math.pi / 2:
            raise ParameterError("stop", stop, "values of sigma in (-pi/2, pi/2)")
        groups = (("step", self.step, StepControl), ("newton", self.newton, NewtonOptions),
                  ("events", self.events, EventOptions),
                  ("switching", self.switching, SwitchOptions))
        for name, value, kind in groups:
            if not isinstance(value, kind):
                raise ParameterError(name, type(value).__name__, f"a {kind.__name__}",
                                     "not an option object")
        r_max = finite_option("r_max", self.r_max, "r_max > 0")
        if r_max <= 0:
            raise ParameterError("r_max", self.r_max, "r_max > 0")
        if not self.switching.amplitude0 < r_max:
            # both are named: the message says which r_max the amplitude must stay below
            raise ParameterError("amplitude0", self.switching.amplitude0,
                                 f"0 < amplitude0 < r_max ({r_max:g})",
                                 f"not below r_max = {r_max:g}")
        self._check_steps(stop - start)
        bt = self.blas_threads
        if bt is not None and (isinstance(bt, bool) or not isinstance(bt, int) or bt < 1):
            raise ParameterError("blas_threads", bt, "an integer >= 1 or None")
        lo, hi = min(start, stop), max(start, stop)
        for a in self.events.user_values:
            if not lo <= a <= hi:
                raise ParameterError("at", a, f"values in [{lo:g}, {hi:g}]")
        for k, v in dict(start=start, stop=stop, r_max=r_max).items():
            object.__setattr__(self, k, v)

    def _check_steps(self, length: float) -> None:
        """``ds`` and ``ds_max`` at most the range's length (or ``DS_MAX`` if the range is
        shorter): a longer step leaves the range at once, and an unbounded one overflows."""
        bound = max(abs(length), DS_MAX)
        allowed = (f"at most |stop - start| = {abs(length):g}"
                   if abs(length) >= DS_MAX else f"at most {DS_MAX:g}")
        for name, value in (("ds", self.step.ds), ("ds_max", self.step.ds_max)):
            if value > bound:
                raise ParameterError(name, value, f"{name} {allowed} (the parameter's range)",
                                     "too large: one step would leave the range")

    @property
    def bounds(self) -> tuple[float, float]:
        """``(min(start, stop), max(start, stop))``."""
        return min(self.start, self.stop), max(self.start, self.stop)
