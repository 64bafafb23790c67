"""The option objects of a basin experiment: sampling, segment schedule, classification.

:class:`BasinOptions` groups :class:`Sampling` (how many initial states, drawn how),
:class:`Schedule` (how long and in which segments each sample is integrated),
:class:`Classification` (the tolerances of :func:`~twistkit.experiments.basin.classify_state`)
and the integrator's :class:`~twistkit.solve.options.StepControl`.  Each is a frozen
dataclass validated in its constructor (:class:`~twistkit.errors.ParameterError` naming the
field).  The flat form (``BasinOptions(samples=100, t_max=5000)``, :meth:`BasinOptions.to_dict`)
is what stores and records hold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.guards import check_rtol
from twistkit.models.initial import InitialCondition, parse_initial
from twistkit.solve.options import StepControl

__all__ = ["INIT_KINDS", "KINDS", "Sampling", "Schedule", "Classification", "BasinOptions"]

#: The basin's names of its initial-state distributions (each also an ``--init`` value, bare
#: ``gaussian`` meaning ``N(0, spread^2)``); every other ``--init`` value is accepted too.
INIT_KINDS = ("uniform", "paper", "gaussian")
#: Kinds of final states.
KINDS = ("twisted", "modulated", "oscillating", "other")


def _positive(obj: Any, name: str, allowed: str) -> float:
    value = getattr(obj, name)
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, allowed, "not a number") from None
    if not (math.isfinite(x) and x > 0):
        raise ParameterError(name, value, allowed)
    object.__setattr__(obj, name, x)
    return x


def _count(obj: Any, name: str, minimum: int) -> None:
    value = getattr(obj, name)
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise ParameterError(name, value, f"an integer {name} >= {minimum}")
    object.__setattr__(obj, name, int(value))


@dataclass(frozen=True)
class Sampling:
    """The initial states of a basin experiment.

    Parameters
    ----------
    samples : int
        Number of initial states (>= 1).
    init : str or InitialCondition
        Initial-state distribution (:func:`~twistkit.experiments.basin.initial_deviation`):
        an ``--init`` value of :mod:`twistkit.models.initial` (``uniform``, the default,
        ``paper``, ``gaussian:EPS``, ``twisted:Q``, ``file:PATH``, ``profile:EXPR``), or bare
        ``gaussian`` for ``gaussian:1``.  Held as its text (a file's with its SHA-256).
    spread : float
        Factor on the deviations of ``paper`` (``v in [-spread pi, spread pi]``) and
        ``gaussian`` (standard deviation ``spread EPS``); must be ``> 0`` (ignored by the
        other kinds).
    seed : int
        Seed; sample ``i`` uses ``numpy.random.default_rng([seed, i])``.

    Examples
    --------
    >>> Sampling(samples=10, init="paper").spread
    1.0
    """

    samples: int = 1000
    init: str = "uniform"
    spread: float = 1.0
    seed: int = 0

    def __post_init__(self) -> None:
        _count(self, "samples", 1)
        if self.init == "gaussian":
            initial = InitialCondition("gaussian", eps=1.0)
        else:
            initial = parse_initial(self.init)
            object.__setattr__(self, "init", initial.pinned_text)
        object.__setattr__(self, "_initial", initial)
        _positive(self, "spread", "spread > 0")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer) or (
                self.seed < 0):
            raise ParameterError("seed", self.seed, "an integer seed >= 0")
        object.__setattr__(self, "seed", int(self.seed))

    @property
    def initial(self) -> InitialCondition:
        """The initial condition of :attr:`init` (bare ``gaussian``: ``gaussian:1``)."""
        return object.__getattribute__(self, "_initial")


#: The default longest segment between two classifications.
SEGMENT_MAX = 1000.0


@dataclass(frozen=True)
class Schedule:
    """How long, and in which segments, each sample is integrated.

    Parameters
    ----------
    t_max : float
        Longest integration of a sample (> 0).
    t_segment : float
        Length of the first segment between classifications (> 0); segment ``j`` has length
        ``min(t_segment * growth**j, segment_max)``.
    growth : float
        Growth factor of the segments (>= 1).
    segment_max : float
        Longest segment (>= ``t_segment``): classifications at least this often.

    Examples
    --------
    >>> Schedule(t_segment=10.0).segment_max
    1000.0
    """

    t_max: float = 1e5
    t_segment: float = 50.0
    growth: float = 2.0
    segment_max: float = SEGMENT_MAX

    def __post_init__(self) -> None:
        _positive(self, "t_max", "t_max > 0")
        _positive(self, "t_segment", "t_segment > 0")
        if _positive(self, "growth", "growth >= 1") < 1:
            raise ParameterError("growth", self.growth, "growth >= 1")
        if _positive(self, "segment_max", "segment_max >= t_segment") < self.t_segment:
            if self.segment_max == SEGMENT_MAX:  # the default: the first segment is too long
                raise ParameterError("t_segment", self.t_segment,
                                     f"t_segment <= segment_max = {self.segment_max:g}")
            raise ParameterError("segment_max", self.segment_max,
                                 f"segment_max >= t_segment = {self.t_segment:g}")


@dataclass(frozen=True)
class Classification:
    """The tolerances of the classification of a state.

    Parameters
    ----------
    tol_twisted : float
        Twisted: ``max_k |u_k - 2 pi w k/n - c|`` (mod 2 pi) below this.
    tol_steady : float
        Modulated: spread ``max_k |du_k/dt - mean du/dt|`` below this.
    tol_rate : float
        Oscillating: ``|dr/dt| / r`` below this and ``|dpsi/dt| > rate_min``.
    tol_wave : float
        Oscillating: relative residual of the velocities ``du - mean du`` after removing
        their projection on the spatial slope ``g_k = (d_k + d_{k-1}) / 2`` with
        ``d_k = wrap(u_{k+1} - u_k)`` (a rotating wave moves along its own slope) below this.
    rate_min : float
        Smallest rotation rate of ``psi`` counted as rotating.

    Examples
    --------
    >>> Classification(tol_twisted=0.05).tol_wave
    0.1
    """

    tol_twisted: float = 1e-2
    tol_steady: float = 1e-6
    tol_rate: float = 1e-3
    tol_wave: float = 0.1
    rate_min: float = 1e-4

    def __post_init__(self) -> None:
        for f in fields(self):
            _positive(self, f.name, f"{f.name} > 0")


#: The default step control of the basin's integrations.
BASIN_STEP = StepControl(rtol=1e-8, atol=1e-10)
_GROUPS: dict[str, type] = {"sampling": Sampling, "schedule": Schedule,
                            "classification": Classification, "step": StepControl}
#: Flat field name -> the group holding it.
_FIELD_GROUP = {f.name: g for g, cls in _GROUPS.items() for f in fields(cls)}
#: The flat form's keys, in the order records and stores hold them.
_FLAT_ORDER = ("samples", "init", "spread", "t_max", "t_segment", "growth", "segment_max",
               "tol_twisted", "tol_steady", "tol_rate", "tol_wave", "rate_min", "rtol", "atol",
               "seed")


@dataclass(frozen=True, init=False)
class BasinOptions:
    """Validated options of a basin experiment, in four groups.

    Parameters
    ----------
    sampling : Sampling, optional
    schedule : Schedule, optional
    classification : Classification, optional
    step : StepControl, optional
        Tolerances of the integrator (DOP853; default ``rtol = 1e-8``, ``atol = 1e-10``;
        ``rtol >=`` :data:`twistkit.guards.MIN_RTOL`).
    **fields
        Any field of the groups by its own name (``samples=100``, ``t_max=5000``,
        ``rtol=1e-9``), applied on top of the groups given: the flat form of
        :meth:`to_dict`.  Read access by these names works too (``options.samples``).

    Raises
    ------
    ParameterError
        A value out of range (naming the field).
    TypeError
        An unknown field name.

    Examples
    --------
    >>> BasinOptions(samples=100, init="paper", spread=0.5).sampling.spread
    0.5
    >>> BasinOptions(schedule=Schedule(t_max=500.0)).to_dict()["t_max"]
    500.0
    """

    sampling: Sampling
    schedule: Schedule
    classification: Classification
    step: StepControl

    def __init__(self, sampling: Sampling | None = None, schedule: Schedule | None = None,
                 classification: Classification | None = None, step: StepControl | None = None,
                 **fields: Any):
        groups: dict[str, Any] = {"sampling": sampling or Sampling(),
                                  "schedule": schedule or Schedule(),
                                  "classification": classification or Classification(),
                                  "step": step or BASIN_STEP}
        for name, group in groups.items():
            if not isinstance(group, _GROUPS[name]):
                raise ParameterError(name, type(group).__name__, f"a {_GROUPS[name].__name__}")
        changes: dict[str, dict[str, Any]] = {}
        for key, value in fields.items():
            if key not in _FIELD_GROUP:
                raise TypeError(f"BasinOptions got an unexpected field {key!r}")
            changes.setdefault(_FIELD_GROUP[key], {})[key] = value
        for name, change in changes.items():
            groups[name] = replace(groups[name], **change)
        check_rtol(groups["step"].rtol)
        for name, group in groups.items():
            object.__setattr__(self, name, group)

    def __getattr__(self, name: str) -> Any:
        """A field by its own name (``options.samples`` is ``options.sampling.samples``)."""
        group = _FIELD_GROUP.get(name)
        if group is None:
            raise AttributeError(f"'BasinOptions' object has no attribute {name!r}")
        return getattr(object.__getattribute__(self, group), name)

    def replace(self, **changes: Any) -> BasinOptions:
        """A copy with some groups or fields changed (validated again)."""
        kw: dict[str, Any] = {name: getattr(self, name) for name in _GROUPS}
        kw.update(changes)
        return BasinOptions(**kw)

    def to_dict(self) -> dict[str, Any]:
        """The flat form (``BasinOptions(**d)`` inverts it); ``max_step`` and ``max_steps``
        only when they differ from the defaults."""
        flat = {f.name: getattr(getattr(self, g), f.name)
                for g in _GROUPS for f in fields(_GROUPS[g])}
        out = {k: flat[k] for k in _FLAT_ORDER}
        if flat["max_step"] != math.inf:
            out["max_step"] = flat["max_step"]
        if flat["max_steps"] is not None:
            out["max_steps"] = flat["max_steps"]
        return out
