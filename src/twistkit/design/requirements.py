"""What a control design is asked for: the system, the requirements, the objective.

Each is a frozen dataclass validated in its constructor (:class:`~twistkit.errors.ParameterError`
naming the field): :class:`DesignProblem` (the twisted state and its network),
:class:`Requirements` (any combination of margin, amplitude, delay, noise, control set,
actuator limits and basin), with :class:`NoiseBound` and :class:`BasinBound`, and
:class:`Objective` (``b1 + w b3`` or the control effort along a transient).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from twistkit.errors import ParameterError
from twistkit.models.initial import parse_initial
from twistkit.params import Params

__all__ = ["DesignProblem", "Requirements", "NoiseBound", "BasinBound", "Objective",
           "OBJECTIVES", "REQUIREMENT_NAMES"]

#: Kinds of :class:`Objective`.
OBJECTIVES = ("gains", "effort")
#: The names of the requirements, in the order results list them.
REQUIREMENT_NAMES = ("margin", "r_max", "delay_max", "rms_max", "basin_min", "b1_max",
                     "b3_max")


def _number(value: Any, name: str, allowed: str, *, positive: bool = False,
            upper: float | None = None) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, allowed, "not a number") from None
    ok = math.isfinite(x) and (x > 0 if positive else x >= 0)
    if upper is not None:
        ok = ok and x <= upper
    if not ok:
        raise ParameterError(name, value, allowed)
    return x


def _optional(obj: Any, name: str, allowed: str, *, positive: bool = True) -> None:
    value = getattr(obj, name)
    if value is not None:
        object.__setattr__(obj, name, _number(value, name, allowed, positive=positive))


#: The largest network a design accepts: every candidate gain costs exact spectra, and the
#: requirements on a modulated state, a basin or ``--verify`` cost continuations and
#: simulations of the whole network.
MAX_DESIGN_N = 100_000


@dataclass(frozen=True)
class DesignProblem:
    """The twisted state to be controlled.

    Parameters
    ----------
    params : Params
        ``n``, ``q``, ``kappa``, ``sigma`` (the gains are what the design chooses; theirs
        are ignored).
    cl : bool
        The continuum limit instead of ``n`` nodes.
    graph : {"ring", "complete"}
        The circulant graph of the nodes.
    modes : int
        CL collocation points of the continued branches, ``>= 8``.

    Examples
    --------
    >>> DesignProblem(Params(n=20, q=1, kappa=0.3)).label
    'km n=20 q=1 kappa=0.3 sigma=0'
    """

    params: Params
    cl: bool = False
    graph: str = "ring"
    modes: int = 64

    def __post_init__(self) -> None:
        if not isinstance(self.params, Params):
            raise ParameterError("params", type(self.params).__name__, "a Params")
        if self.graph not in ("ring", "complete"):
            raise ParameterError("graph", self.graph, "ring or complete")
        m = self.modes
        if isinstance(m, bool) or not isinstance(m, int) or m < 8 or m <= 2 * self.params.q:
            raise ParameterError("modes", m, "an integer modes >= 8 and > 2 q")
        object.__setattr__(self, "cl", bool(self.cl))
        if not self.cl and self.params.n > MAX_DESIGN_N:
            raise ParameterError("n", self.params.n, f"n <= {MAX_DESIGN_N} (a design solves "
                                 "the exact spectrum, continues branches and simulates at "
                                 "every candidate gain), or --model cl")

    @property
    def label(self) -> str:
        p = self.params
        size = "cl" if self.cl else f"km n={p.n}"
        return f"{size} q={p.q} kappa={p.kappa:g} sigma={p.sigma:g}"


@dataclass(frozen=True)
class NoiseBound:
    """Noise of intensity ``noise`` (``sqrt(2 D) dW`` per node) and the largest stationary
    rms deviation allowed, ``rms_max``.

    Parameters
    ----------
    noise : float
        Noise intensity ``D > 0`` of each node.
    rms_max : float
        Largest predicted stationary rms deviation from the twisted state, ``> 0``.

    Examples
    --------
    >>> NoiseBound(1e-4, 0.02).rms_max
    0.02
    """

    noise: float
    rms_max: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "noise", _number(self.noise, "noise", "noise > 0",
                                                  positive=True))
        object.__setattr__(self, "rms_max", _number(self.rms_max, "rms_max", "rms_max > 0",
                                                    positive=True))


@dataclass(frozen=True)
class BasinBound:
    """At least a fraction ``p_min`` of the initial states drawn from ``init`` reach the
    chosen state, decided at the confidence level ``confidence`` by sequential Wilson
    intervals over at most ``max_samples`` samples in batches of ``batch``.

    Parameters
    ----------
    p_min : float
        Smallest basin fraction accepted, ``0 < p_min < 1``.
    init : str
        The distribution of initial states (an ``--init`` value: ``paper``, ``uniform``,
        ``gaussian:EPS``, ...).
    confidence : float
        Confidence level of the decision, ``0.5 < confidence < 1``.
    max_samples : int
        Most initial states simulated, ``>= 1``.
    batch : int
        Samples simulated between two decisions, ``>= 1``.
    seed : int
        Seed of the samples, ``>= 0``.
    t_max : float
        Longest run of one sample, ``> 0``.

    Examples
    --------
    >>> BasinBound(0.9, "paper").confidence
    0.95
    """

    p_min: float
    init: str = "paper"
    confidence: float = 0.95
    max_samples: int = 400
    batch: int = 20
    seed: int = 0
    t_max: float = 2000.0

    def __post_init__(self) -> None:
        p = _number(self.p_min, "basin_min", "0 < basin_min < 1", positive=True)
        if not p < 1:
            raise ParameterError("basin_min", self.p_min, "0 < basin_min < 1")
        c = _number(self.confidence, "confidence", "0.5 < confidence < 1", positive=True)
        if not 0.5 < c < 1:
            raise ParameterError("confidence", self.confidence, "0.5 < confidence < 1")
        parse_initial(self.init)
        for name, low in (("max_samples", 1), ("batch", 1), ("seed", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise ParameterError(name, v, f"an integer {name} >= {low}")
        object.__setattr__(self, "p_min", p)
        object.__setattr__(self, "confidence", c)
        object.__setattr__(self, "t_max", _number(self.t_max, "t_max", "t_max > 0",
                                                  positive=True))


@dataclass(frozen=True)
class Requirements:
    """Any combination of requirements on the controlled twisted state.

    Parameters
    ----------
    margin : float, optional
        Slowest linear decay rate of the chosen state at least this (``> 0``).  Without it
        the chosen state must still be linearly stable.
    r_max : float, optional
        Accept a stable modulated or oscillating state with amplitude ``r <= r_max`` below
        the critical gain (from the continued branches).
    delay_max : float, optional
        Stable for every feedback delay up to this.
    noise : NoiseBound, optional
        The predicted stationary rms deviation under noise at most ``noise.rms_max``.
    controlled : str
        ``all``, ``every:m``, ``fraction:p`` or ``file:PATH``.
    min_controlled : {None, "every", "fraction"}
        Find the fewest controlled nodes (largest ``m`` of ``every:m`` or smallest ``p`` of
        ``fraction:p``) that meet the rest.
    b1_max, b3_max : float, optional
        Actuator limits.
    basin : BasinBound, optional

    Examples
    --------
    >>> Requirements(margin=0.1, delay_max=2.0).names
    ['margin', 'delay_max']
    """

    margin: float | None = None
    r_max: float | None = None
    delay_max: float | None = None
    noise: NoiseBound | None = None
    controlled: str = "all"
    min_controlled: str | None = None
    b1_max: float | None = None
    b3_max: float | None = None
    basin: BasinBound | None = None

    def __post_init__(self) -> None:
        _optional(self, "margin", "margin > 0")
        _optional(self, "r_max", "r_max > 0")
        _optional(self, "delay_max", "delay_max > 0")
        _optional(self, "b1_max", "b1_max > 0")
        _optional(self, "b3_max", "b3_max >= 0", positive=False)
        if self.noise is not None and not isinstance(self.noise, NoiseBound):
            raise ParameterError("noise", self.noise, "a NoiseBound")
        if self.basin is not None and not isinstance(self.basin, BasinBound):
            raise ParameterError("basin_min", self.basin, "a BasinBound")
        if self.min_controlled not in (None, "every", "fraction"):
            raise ParameterError("min_controlled", self.min_controlled, "every or fraction")
        if not isinstance(self.controlled, str):
            raise ParameterError("controlled", self.controlled,
                                 "all, every:m, fraction:p or file:PATH")
        if self.r_max is not None and (self.min_controlled is not None
                                       or self.controlled.strip() != "all"):
            bad = ("min_controlled", self.min_controlled) if self.min_controlled else \
                ("controlled", self.controlled)
            raise ParameterError(bad[0], bad[1], "every node controlled with r_max (its "
                                 "branches are continued under full control)")
        if self.min_controlled is not None and self.controlled.strip() != "all":
            raise ParameterError("controlled", self.controlled,
                                 "all when the fewest controlled nodes are searched for")

    @property
    def names(self) -> list[str]:
        """The requirements given, in :data:`REQUIREMENT_NAMES` order."""
        given = {"margin": self.margin, "r_max": self.r_max, "delay_max": self.delay_max,
                 "rms_max": self.noise, "basin_min": self.basin, "b1_max": self.b1_max,
                 "b3_max": self.b3_max}
        return [k for k in REQUIREMENT_NAMES if given[k] is not None]


@dataclass(frozen=True)
class Objective:
    """What the design minimises: ``b1 + w b3`` (``kind="gains"``) or the control effort
    ``(1/n) int_0^t_end sum_k (b1 v_k + b3 v_k^3)^2 dt`` along the transient from ``init``
    (``kind="effort"``, measured by simulation).

    Parameters
    ----------
    kind : {"gains", "effort"}
        Minimise the weighted gains or the control effort.
    w : float
        Weight of ``b3`` in ``b1 + w b3``, ``>= 0``.
    init : str
        Initial condition of the effort's transient (an ``--init`` value).
    t_end : float
        Length of the effort's transient, ``> 0``.

    Examples
    --------
    >>> Objective().value(0.5, 0.25)
    0.75
    """

    kind: str = "gains"
    w: float = 1.0
    init: str = "paper"
    t_end: float = 200.0

    def __post_init__(self) -> None:
        if self.kind not in OBJECTIVES:
            raise ParameterError("objective", self.kind, "b1+w*b3 or effort")
        object.__setattr__(self, "w", _number(self.w, "objective", "b1+w*b3 with w >= 0"))
        parse_initial(self.init)
        object.__setattr__(self, "t_end", _number(self.t_end, "t_end", "t_end > 0",
                                                  positive=True))

    def value(self, b1: float, b3: float) -> float:
        """``b1 + w b3`` (the effort is evaluated by the design's solver)."""
        return float(b1 + self.w * b3)
