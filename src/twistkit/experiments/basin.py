"""Basins of attraction of twisted states: sample initial states, integrate, classify, count.

A basin experiment draws ``samples`` initial states of the KM on a ring (eq. (eqn:dsys), in
the frame of the q-twisted target, :class:`twistkit.KuramotoProblem`), integrates each one in
segments until its class stops changing (at most up to ``t_max``), classifies the final state
and reports the fraction of samples in every class with Wilson 95 % intervals.  With
``b1 = b3 = 0`` the model is the uncontrolled Kuramoto model and the target only fixes the
frame (the classical basin experiment of Wiley, Strogatz & Girvan, Chaos 16, 015103 (2006)).

Sampling (:func:`initial_deviation`)
    Sample ``i`` is drawn by ``numpy.random.default_rng([seed, i])``, so every sample is
    reproducible from ``(seed, i)`` alone, whatever the number of samples, threads or tasks.
    ``uniform``: independent uniform phases on the torus, represented by the deviation from
    the target nearest to zero, ``v in [-pi, pi)``; ``paper``: the paper's box ``v`` uniform on
    ``[-s pi, s pi]`` (section 5, ``s = spread``); ``gaussian``: ``v ~ N(0, s^2)``.  As
    distributions, ``uniform`` and ``paper`` with ``s = 1`` coincide (both are uniform on the
    torus); they use different random streams.

Classification (:func:`classify_state`)
    The winding number of the phases ``u`` on the ring (:func:`winding_number`), the
    deviation from the nearest twisted state of that winding, the leading-term amplitude
    ``r`` (eq. (eqn:ss1), projected on that winding) and its rates of change computed from the
    vector field.  Kinds: ``twisted`` (deviation below ``tol_twisted``), ``modulated``
    (stationary in a rotating frame: spread of the phase velocities below ``tol_steady``),
    ``oscillating`` (``r`` steady, ``psi`` rotating), ``other`` (none of these).  A sample is
    *settled* when two consecutive segment ends give the same class (and the kind is not
    ``other``); its time to classification is the first of these times.  A sample that never
    settles before ``t_max`` keeps the class of its last state and is counted as
    *unclassified* (``settled = False``); no sample is ever dropped.

    Certificate for the classical ring: on the uncontrolled nearest-neighbour ring with
    ``sigma = 0`` (``p = 1``, ``b1 = b3 = 0``) the neighbour differences ``d_k`` obey the
    discrete heat equation ``d'_k = (sin d_{k+1} - 2 sin d_k + sin d_{k-1}) / n``; by the
    maximum principle ``max_k |d_k|`` cannot grow while it is below ``pi/2``, so once
    ``max_k |d_k| < pi/2`` the winding number is fixed forever and the state converges to
    the twisted state of that winding (the only equilibria there).  Such samples are settled
    as ``twisted`` at that time (``certified = True``), which avoids integrating the slow
    diffusive tail (relaxation time ``~ n^3 / (4 pi^2)``).

Execution
    Samples run through the compiled DOP853 of :mod:`twistkit.kernels.integrator` (the
    kernel of :mod:`twistkit.ensemble`; it releases the GIL), ``workers`` threads sharing
    the samples.  Grids (:func:`run_basin_grid`) are Dask tasks, one per grid point, in a
    durable store (one JSON file per finished point, a configuration hash refusing a
    mismatched store), resumable after a kill like :mod:`twistkit.sweep`.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.experiments.cluster import Execution, dask_client
from twistkit.experiments.sweep.grid import parse_values
from twistkit.experiments.sweep.store import (
    SweepStoreError,
    open_store,
    read_point,
    read_store_config,
    write_point,
)
from twistkit.graphs import ring_radius
from twistkit.guards import MIN_S_PER_OSC_EVAL, RUNAWAY_S, require_memory, require_time
from twistkit.io import provenance, to_json, write_netcdf
from twistkit.models.network import KuramotoProblem
from twistkit.params import Params
from twistkit.solve.kernels._numba import rhs_into
from twistkit.solve.kernels.integrator import integrate_spec
from twistkit.solve.kernels.numba_backend import Workspace

__all__ = [
    "check_basin",
    "INIT_KINDS",
    "KINDS",
    "GRID_NAMES",
    "BasinOptions",
    "StateClass",
    "BasinResult",
    "BasinGridResult",
    "initial_deviation",
    "winding_number",
    "classify_state",
    "wilson_interval",
    "run_basin",
    "run_basin_grid",
    "open_basin_store",
]

#: Initial-state distributions.
INIT_KINDS = ("uniform", "paper", "gaussian")
#: Kinds of final states.
KINDS = ("twisted", "modulated", "oscillating", "other")
#: Parameters a basin grid may sweep.
GRID_NAMES = ("b1", "b3", "kappa", "sigma", "spread", "n", "q")
STORE_FORMAT = "twistkit-basin/1"
#: Two-sided 95 % standard normal quantile, ``Phi^{-1}(0.975)``.
Z95 = 1.959963984540054


def _positive(name: str, value: Any, allowed: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, allowed, "not a number") from None
    if not (math.isfinite(x) and x > 0):
        raise ParameterError(name, value, allowed)
    return x


# --------------------------------------------------------------------------- options
@dataclass(frozen=True)
class BasinOptions:
    """Validated options of a basin experiment.

    Parameters
    ----------
    samples : int
        Number of initial states (>= 1).
    init : {"uniform", "paper", "gaussian"}
        Initial-state distribution (module docstring).
    spread : float
        Half-width scale of ``paper`` (``v in [-spread pi, spread pi]``) or the standard
        deviation of ``gaussian``; must be ``> 0`` (ignored by ``uniform``).
    t_max : float
        Longest integration of a sample (> 0).
    t_segment : float
        Length of the first segment between classifications (> 0); segment ``j`` has length
        ``min(t_segment * growth**j, segment_max)``.
    growth : float
        Growth factor of the segments (>= 1).
    segment_max : float
        Longest segment (>= ``t_segment``): classifications at least this often.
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
    rtol, atol : float
        Tolerances of the integrator (DOP853).
    seed : int
        Seed; sample ``i`` uses ``numpy.random.default_rng([seed, i])``.

    Examples
    --------
    >>> BasinOptions(samples=100, init="paper", spread=0.5).spread
    0.5
    """

    samples: int = 1000
    init: str = "uniform"
    spread: float = 1.0
    t_max: float = 1e5
    t_segment: float = 50.0
    growth: float = 2.0
    segment_max: float = 1000.0
    tol_twisted: float = 1e-2
    tol_steady: float = 1e-6
    tol_rate: float = 1e-3
    tol_wave: float = 0.1
    rate_min: float = 1e-4
    rtol: float = 1e-8
    atol: float = 1e-10
    seed: int = 0

    def __post_init__(self) -> None:
        s = self.samples
        if isinstance(s, bool) or not isinstance(s, int | np.integer) or s < 1:
            raise ParameterError("samples", s, "an integer samples >= 1")
        if self.init not in INIT_KINDS:
            raise ParameterError("init", self.init, "one of " + ", ".join(INIT_KINDS), "unknown")
        _positive("spread", self.spread, "spread > 0")
        _positive("t_max", self.t_max, "t_max > 0")
        _positive("t_segment", self.t_segment, "t_segment > 0")
        g = _positive("growth", self.growth, "growth >= 1")
        if g < 1:
            raise ParameterError("growth", self.growth, "growth >= 1")
        smax = _positive("segment_max", self.segment_max, "segment_max >= t_segment")
        if smax < float(self.t_segment):
            raise ParameterError("segment_max", self.segment_max,
                                 f"segment_max >= t_segment = {float(self.t_segment):g}")
        for name in ("tol_twisted", "tol_steady", "tol_rate", "tol_wave", "rate_min", "rtol",
                     "atol"):
            _positive(name, getattr(self, name), f"{name} > 0")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer) or (
                self.seed < 0):
            raise ParameterError("seed", self.seed, "an integer seed >= 0")
        for name in ("spread", "t_max", "t_segment", "growth", "segment_max", "tol_twisted",
                     "tol_steady", "tol_rate", "tol_wave", "rate_min", "rtol", "atol"):
            object.__setattr__(self, name, float(getattr(self, name)))
        object.__setattr__(self, "samples", int(self.samples))
        object.__setattr__(self, "seed", int(self.seed))

    def replace(self, **changes: Any) -> BasinOptions:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


# --------------------------------------------------------------------------- sampling
def initial_deviation(options: BasinOptions, theta: np.ndarray, index: int) -> np.ndarray:
    """Initial deviation ``v(0)`` of sample ``index`` (reproducible from ``(seed, index)``).

    Parameters
    ----------
    options : BasinOptions
    theta : ndarray, shape (n,)
        The target's phases ``2 pi q k / n`` (used by ``uniform``).
    index : int
        Sample index ``>= 0``.

    Examples
    --------
    >>> th = 2 * np.pi * np.arange(1, 5) / 4
    >>> v = initial_deviation(BasinOptions(samples=1, init="paper", spread=0.5), th, 3)
    >>> bool(np.all(np.abs(v) <= 0.5 * np.pi))
    True
    """
    rng = np.random.default_rng([options.seed, int(index)])
    n = len(theta)
    if options.init == "uniform":
        u = rng.uniform(0.0, 2 * np.pi, n)
        return np.mod(u - theta + np.pi, 2 * np.pi) - np.pi
    if options.init == "paper":
        return options.spread * rng.uniform(-np.pi, np.pi, n)
    return options.spread * rng.standard_normal(n)


# --------------------------------------------------------------------------- classification
def _wrap_pi(x: np.ndarray) -> np.ndarray:
    return np.mod(np.asarray(x) + np.pi, 2 * np.pi) - np.pi


def winding_number(u: np.ndarray) -> int:
    """Winding number of phases on a ring: ``sum_k wrap(u_{k+1} - u_k) / (2 pi)``.

    The differences run over consecutive nodes including ``u_1 - u_n`` and are wrapped into
    ``[-pi, pi)``, so the sum is an integer multiple of ``2 pi`` (rounded).  The q-twisted
    state ``2 pi q k / n`` has winding ``q`` for ``|q| < n / 2``.

    Examples
    --------
    >>> winding_number(2 * np.pi * 3 * np.arange(1, 101) / 100)
    3
    """
    u = np.asarray(u, dtype=float)
    d = _wrap_pi(np.diff(u, append=u[:1]))
    return int(round(float(d.sum()) / (2 * np.pi)))


@dataclass(frozen=True)
class StateClass:
    """Class of one state (:func:`classify_state`)."""

    winding: int
    kind: str
    r: float
    deviation: float
    velocity_spread: float
    r_rate: float
    psi_rate: float
    wave_residual: float


def classify_state(u: np.ndarray, du: np.ndarray, options: BasinOptions) -> StateClass:
    """Classify phases ``u`` with phase velocities ``du`` on a ring.

    With ``w`` the winding number (:func:`winding_number`) and ``phi_k = u_k - 2 pi w k/n``:
    the deviation is ``max_k |wrap(phi_k - c)|`` with ``c`` the circular mean of ``phi``;
    ``r = 2 sqrt(cm^2 + sm^2)`` and ``psi = atan2(cm, sm)`` are the leading-term fit of
    eq. (eqn:ss1) on mode ``m = max(|w|, 1)`` (``cm, sm`` the mean of ``wrap(phi - c)`` times
    ``cos``/``sin`` of ``2 pi m k/n``), and their rates follow from ``du`` by the chain rule.

    Kinds: ``twisted`` if the deviation is below ``options.tol_twisted``; else ``modulated``
    if the velocity spread ``max_k |du_k - mean du|`` is below ``options.tol_steady``; else
    ``oscillating`` if ``|dr/dt| / r < options.tol_rate``, ``|dpsi/dt| > options.rate_min``
    and the velocities are those of a rotating wave (``du - mean du`` parallel to the centred
    slope ``g - mean g``, relative residual below ``options.tol_wave``); else ``other``.

    Examples
    --------
    >>> n = 50; u = 2 * np.pi * 2 * np.arange(1, n + 1) / n
    >>> classify_state(u, np.zeros(n), BasinOptions()).kind
    'twisted'
    """
    u = np.asarray(u, dtype=float)
    du = np.asarray(du, dtype=float)
    n = u.shape[-1]
    k = np.arange(1, n + 1)
    w = winding_number(u)
    phi = u - 2 * np.pi * w * k / n
    c = float(np.angle(np.mean(np.exp(1j * phi))))
    dev_v = _wrap_pi(phi - c)
    deviation = float(np.max(np.abs(dev_v)))
    m = max(abs(w), 1)
    th = 2 * np.pi * m * k / n
    cos_t, sin_t = np.cos(th), np.sin(th)
    cm, sm = float(np.mean(dev_v * cos_t)), float(np.mean(dev_v * sin_t))
    r = 2 * math.hypot(cm, sm)
    mean_du = float(np.mean(du))
    ddv = du - mean_du
    spread = float(np.max(np.abs(ddv)))
    dc, ds = float(np.mean(ddv * cos_t)), float(np.mean(ddv * sin_t))
    if r > 0:
        r_rate = 4 * (cm * dc + sm * ds) / r
        psi_rate = (sm * dc - cm * ds) / (cm * cm + sm * sm)
    else:
        r_rate, psi_rate = 0.0, 0.0
    # rotating wave: du - mean du proportional to the spatial slope g - mean g
    d = _wrap_pi(np.roll(u, -1) - u)  # d_k = wrap(u_{k+1} - u_k)
    g = 0.5 * (d + np.roll(d, 1))
    gc = g - np.mean(g)
    gg = float(gc @ gc)
    dd = float(ddv @ ddv)
    wave = float(np.sqrt(max(dd - (ddv @ gc) ** 2 / gg, 0.0) / dd)) if gg > 0 and dd > 0 else 1.0
    if deviation < options.tol_twisted:
        kind = "twisted"
    elif spread < options.tol_steady:
        kind = "modulated"
    elif (r > 0 and abs(r_rate) / r < options.tol_rate and abs(psi_rate) > options.rate_min
          and wave < options.tol_wave):
        kind = "oscillating"
    else:
        kind = "other"
    return StateClass(w, kind, r, deviation, spread, float(r_rate), float(psi_rate), wave)


# --------------------------------------------------------------------------- statistics
def wilson_interval(count: int | np.ndarray, total: int, z: float = Z95):
    """Wilson score interval of a binomial proportion (Wilson, J. Am. Stat. Assoc. 22, 209
    (1927); Brown, Cai & DasGupta, Stat. Sci. 16, 101 (2001), eq. (4)).

    With ``p = count / total`` and ``z`` the normal quantile (95 %: ``z = 1.95996``)::

        centre = (p + z^2 / (2 N)) / (1 + z^2 / N)
        half   = z / (1 + z^2 / N) * sqrt(p (1 - p) / N + z^2 / (4 N^2))

    Returns
    -------
    (lo, hi) : floats or arrays
        ``centre -/+ half``, clipped to ``[0, 1]``.

    Examples
    --------
    >>> lo, hi = wilson_interval(0, 100)
    >>> round(float(lo), 6), round(float(hi), 4)
    (0.0, 0.037)
    """
    if total < 1:
        raise ParameterError("total", total, "total >= 1")
    k = np.asarray(count, dtype=float)
    nn = float(total)
    p = k / nn
    z2 = z * z
    denom = 1 + z2 / nn
    centre = (p + z2 / (2 * nn)) / denom
    half = z / denom * np.sqrt(p * (1 - p) / nn + z2 / (4 * nn * nn))
    lo, hi = np.clip(centre - half, 0.0, 1.0), np.clip(centre + half, 0.0, 1.0)
    # the formula gives exactly 0 at k = 0 and 1 at k = N; remove the rounding there
    lo, hi = np.where(k == 0, 0.0, lo), np.where(k == nn, 1.0, hi)
    if np.ndim(count) == 0:
        return float(lo), float(hi)
    return lo, hi


# --------------------------------------------------------------------------- results
@dataclass
class BasinResult:
    """Outcome of :func:`run_basin`: one record per sample, in sample order.

    Attributes
    ----------
    params : Params
    options : BasinOptions
    winding, kind, settled, certified : ndarray, shape (samples,)
        Final class; whether it settled before ``t_max``; whether settled by the certificate
        of the classical ring (module docstring).
    t_class : ndarray
        Time at which the final class was first observed (``t_final`` when unsettled).
    t_final, r, deviation : ndarray
        Time reached, leading-term amplitude and deviation from the nearest twisted state.
    status : ndarray of str
        ``success`` or the integrator's failure (the sample is then ``other``, unsettled).
    wall_s : float
    messages : list of str
    """

    params: Params
    options: BasinOptions
    winding: np.ndarray
    kind: np.ndarray
    settled: np.ndarray
    certified: np.ndarray
    t_class: np.ndarray
    t_final: np.ndarray
    r: np.ndarray
    deviation: np.ndarray
    status: np.ndarray
    wall_s: float = 0.0
    messages: list[str] = field(default_factory=list)

    @property
    def samples(self) -> int:
        return len(self.winding)

    @property
    def unclassified(self) -> int:
        """Samples that did not settle (counted, never dropped)."""
        return int(np.sum(~self.settled))

    @property
    def ok(self) -> bool:
        """Whether every sample settled."""
        return self.unclassified == 0

    def fractions(self) -> list[dict[str, Any]]:
        """Counts and fractions (of all samples) per settled class with Wilson 95 % intervals.

        Sorted by winding, then kind.  Unsettled samples are reported by :attr:`unclassified`.
        """
        out = []
        settled = self.settled
        keys = sorted({(int(w), str(k)) for w, k, s in
                       zip(self.winding, self.kind, settled, strict=True) if s},
                      key=lambda x: (x[0], KINDS.index(x[1])))
        for w, k in keys:
            c = int(np.sum(settled & (self.winding == w) & (self.kind == k)))
            lo, hi = wilson_interval(c, self.samples)
            out.append({"winding": w, "kind": k, "count": c, "fraction": c / self.samples,
                        "ci": [lo, hi]})
        return out

    def fraction(self, winding: int, kind: str | None = "twisted") -> dict[str, Any]:
        """Count, fraction and Wilson interval of settled samples of one class (``kind=None``:
        every kind of that winding)."""
        sel = self.settled & (self.winding == int(winding))
        if kind is not None:
            sel &= self.kind == kind
        c = int(np.sum(sel))
        lo, hi = wilson_interval(c, self.samples)
        return {"winding": int(winding), "kind": kind, "count": c,
                "fraction": c / self.samples, "ci": [lo, hi]}

    def target(self) -> dict[str, Any]:
        """The target's basin: settled at the q-twisted state."""
        return self.fraction(self.params.q, "twisted")

    def summary(self) -> dict[str, Any]:
        """The ``--json`` object."""
        done = self.t_class[self.settled]
        return {
            "samples": self.samples,
            "fractions": self.fractions(),
            "unclassified": self.unclassified,
            "target": self.target(),
            "t_class_median": float(np.median(done)) if len(done) else None,
            "t_class_max": float(np.max(done)) if len(done) else None,
            "certified": int(np.sum(self.certified)),
            "failed": int(np.sum(self.status != "success")),
            "wall_s": round(self.wall_s, 3),
        }

    def to_dataset(self):
        """Per-sample records as an ``xarray.Dataset`` over ``sample`` (with provenance)."""
        import xarray as xr

        data = {
            "winding": ("sample", self.winding.astype(np.int64)),
            "kind": ("sample", self.kind.astype(str)),
            "settled": ("sample", self.settled.astype(bool)),
            "certified": ("sample", self.certified.astype(bool)),
            "t_class": ("sample", self.t_class),
            "t_final": ("sample", self.t_final),
            "r": ("sample", self.r),
            "deviation": ("sample", self.deviation),
            "status": ("sample", self.status.astype(str)),
        }
        attrs = provenance(kind="basin", params=json.dumps(self.params.to_dict()),
                           options=json.dumps(self.options.to_dict()),
                           wall_s=self.wall_s)
        return xr.Dataset(data, coords={"sample": np.arange(self.samples)}, attrs=attrs)

    def save(self, path: str | os.PathLike) -> Path:
        """Write :meth:`to_dataset` atomically as NetCDF."""
        return write_netcdf(self.to_dataset(), path)

    def to_record(self) -> dict[str, Any]:
        """Plain-JSON form (the grid store's point file); :meth:`from_record` inverts it."""
        return {
            "params": self.params.to_dict(),
            "options": self.options.to_dict(),
            "winding": self.winding.tolist(),
            "kind": self.kind.tolist(),
            "settled": self.settled.tolist(),
            "certified": self.certified.tolist(),
            "t_class": self.t_class.tolist(),
            "t_final": self.t_final.tolist(),
            "r": self.r.tolist(),
            "deviation": self.deviation.tolist(),
            "status": self.status.tolist(),
            "wall_s": self.wall_s,
            "messages": list(self.messages),
        }

    @classmethod
    def from_record(cls, rec: Mapping[str, Any]) -> BasinResult:
        return cls(
            params=Params(**rec["params"]),
            options=BasinOptions(**rec["options"]),
            winding=np.array(rec["winding"], dtype=np.int64),
            kind=np.array(rec["kind"], dtype=object),
            settled=np.array(rec["settled"], dtype=bool),
            certified=np.array(rec["certified"], dtype=bool),
            t_class=np.array(rec["t_class"], dtype=float),
            t_final=np.array(rec["t_final"], dtype=float),
            r=np.array(rec["r"], dtype=float),
            deviation=np.array(rec["deviation"], dtype=float),
            status=np.array(rec["status"], dtype=object),
            wall_s=float(rec.get("wall_s", 0.0)),
            messages=list(rec.get("messages", [])),
        )


# --------------------------------------------------------------------------- integration
def _make_spec(params: Params):
    problem = KuramotoProblem(params, "ring", backend="numpy")
    spec = problem.kernel_spec()
    assert spec is not None  # the ring has a compiled kernel
    return problem, spec


def _certifiable(params: Params, spec) -> bool:
    """The classical case of the certificate: uncontrolled 1-nearest-neighbour ring, sigma 0."""
    return (int(spec.ipar[0]) == 0 and int(spec.ipar[1]) == 1 and params.n >= 3
            and params.b1 == 0 and params.b3 == 0 and params.sigma == 0)


def _run_sample(params: Params, options: BasinOptions, problem, spec, index: int,
                certify: bool) -> tuple:
    theta = problem.theta
    n = params.n
    omega_d = problem.Omega_D
    y = initial_deviation(options, theta, index)
    work = Workspace(n)
    f = np.empty(n)
    t = 0.0
    seg = options.t_segment
    prev = None
    first_t = 0.0
    status = "success"
    cls = None
    while True:
        u = theta + y
        if certify:
            if np.max(np.abs(_wrap_pi(np.diff(u, append=u[:1])))) < 0.5 * np.pi:
                cls = classify_state(u, np.full(n, omega_d), options)
                return (cls.winding, "twisted", True, True, t, t, cls.r, cls.deviation,
                        status)
            # not locked yet: every attractor here is a locked twisted state, so the
            # general rule cannot settle the sample (its class is computed only at t_max)
            key = None
        if not certify or t >= options.t_max:
            rhs_into(*spec.args(), y, f, *work.args())
            cls = classify_state(u, f + omega_d, options)
            key = (cls.winding, cls.kind)
        if prev is not None and key == prev and cls is not None and cls.kind != "other":
            return (cls.winding, cls.kind, True, False, first_t, t, cls.r, cls.deviation,
                    status)
        if key != prev:
            first_t = t
        prev = key
        if t >= options.t_max:
            break
        t_next = min(t + seg, options.t_max)
        sol = integrate_spec(spec, y, np.array([t, t_next]), options.rtol, options.atol)
        if sol.status.name != "SUCCESS" or len(sol.t) < 2:
            status = sol.status.name.lower()
            break
        y = np.array(sol.y[-1])
        t = t_next
        seg = min(seg * options.growth, options.segment_max)
    if cls is None or status != "success":  # the last finite state y (at time t)
        rhs_into(*spec.args(), y, f, *work.args())
        cls = classify_state(theta + y, f + omega_d, options)
    kind = cls.kind if status == "success" else "other"
    return (cls.winding, kind, False, False, t, t, cls.r, cls.deviation, status)


def _check_ring(params: Params) -> None:
    if ring_radius(params.n, params.kappa) < 1:
        raise ParameterError("kappa", params.kappa,
                             f"kappa >= 1/n (at least one neighbour per side; n = {params.n})")


#: Bytes a sample's record takes in memory until the result is built (a tuple of nine
#: Python objects, measured about 0.4 kB) and a thread's rows (state, stages, work rows).
SAMPLE_BYTES = 500.0
THREAD_ROWS = 24


def check_basin(params: Params, options: BasinOptions, workers: int = 1) -> None:
    """Refuse a basin run that cannot fit in memory or whose time is out of all proportion.

    Raises :class:`~twistkit.errors.ParameterError` (one line naming ``kappa`` or
    ``samples``): a ring without neighbours (``kappa < 1/n``), records of all samples
    beyond the memory (:data:`SAMPLE_BYTES` each), or a run that would take more than
    :data:`~twistkit.guards.RUNAWAY_S` even if every sample settled after its first segment
    at :data:`~twistkit.guards.MIN_S_PER_OSC_EVAL` per unit time (real runs take 10 to 100
    times that bound).

    Examples
    --------
    >>> import twistkit as tk
    >>> check_basin(tk.Params(n=100, kappa=0.4), BasinOptions())  # the default: fine
    >>> check_basin(tk.Params(n=10**7, kappa=0.4), BasinOptions(samples=10**6)
    ...             )  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: samples = 1000000 is too large: ...
    """
    _check_ring(params)
    w = max(1, int(workers))
    n, s = int(params.n), int(options.samples)
    require_memory("samples", s, SAMPLE_BYTES * s + THREAD_ROWS * 8.0 * n * w,
                   f"the basin run ({s} samples of n = {n})")
    require_time("samples", s, s * n * options.t_segment * MIN_S_PER_OSC_EVAL / w,
                 f"{s} samples of n = {n} on {w} worker(s), even if each settled after its "
                 f"first segment (t = {options.t_segment:g}),",
                 f"samples * n * t_segment / workers <= {RUNAWAY_S / MIN_S_PER_OSC_EVAL:.3g}")


def run_basin(
    params: Params,
    options: BasinOptions | None = None,
    *,
    workers: int = 1,
    indices: Sequence[int] | None = None,
    progress: Callable[[int], None] | None = None,
) -> BasinResult:
    """Run a basin experiment on the ``floor(n kappa)``-nearest-neighbour ring.

    Parameters
    ----------
    params : Params
        The model (``b1 = b3 = 0``: the uncontrolled KM, the target ``q`` only fixes the
        frame).  For exactly ``p`` neighbours per side use ``kappa = p / n``
        (:func:`twistkit.graphs.ring_radius` counts ``p / n * n`` as ``p``).
    options : BasinOptions, optional
    workers : int
        Threads sharing the samples (the compiled integrator releases the GIL).
    indices : sequence of int, optional
        Sample indices to run (default ``range(options.samples)``); for splitting a run.
    progress : callable, optional
        Called with the number of finished samples.

    Returns
    -------
    BasinResult

    Examples
    --------
    >>> import twistkit as tk
    >>> p = tk.Params(n=20, q=1, kappa=1 / 20, sigma=0.0, b1=0.0, b3=0.0)
    >>> res = run_basin(p, BasinOptions(samples=8, seed=1))
    >>> res.samples, res.unclassified
    (8, 0)
    """
    options = options or BasinOptions()
    if isinstance(workers, bool) or int(workers) < 1:
        raise ParameterError("workers", workers, "an integer workers >= 1")
    check_basin(params, options, int(workers))
    idx = list(range(options.samples)) if indices is None else [int(i) for i in indices]
    t0 = time.perf_counter()
    problem, spec = _make_spec(params)
    certify = _certifiable(params, spec)

    def one(i: int):
        return _run_sample(params, options, problem, spec, i, certify)

    outs = []
    if int(workers) == 1 or len(idx) <= 1:
        for j, i in enumerate(idx):
            outs.append(one(i))
            if progress is not None:
                progress(j + 1)
    else:
        with ThreadPoolExecutor(max_workers=min(int(workers), len(idx))) as pool:
            for j, out in enumerate(pool.map(one, idx)):
                outs.append(out)
                if progress is not None:
                    progress(j + 1)
    cols = list(zip(*outs, strict=True))
    res = BasinResult(
        params=params,
        options=options,
        winding=np.array(cols[0], dtype=np.int64),
        kind=np.array(cols[1], dtype=object),
        settled=np.array(cols[2], dtype=bool),
        certified=np.array(cols[3], dtype=bool),
        t_class=np.array(cols[4], dtype=float),
        t_final=np.array(cols[5], dtype=float),
        r=np.array(cols[6], dtype=float),
        deviation=np.array(cols[7], dtype=float),
        status=np.array(cols[8], dtype=object),
        wall_s=time.perf_counter() - t0,
    )
    if res.unclassified:
        res.messages.append(f"{res.unclassified} of {res.samples} samples did not settle "
                            f"before t_max = {options.t_max:g}")
    return res


# --------------------------------------------------------------------------- grids
@dataclass
class BasinGridResult:
    """Results of :func:`run_basin_grid`: one :class:`BasinResult` per grid point.

    ``names`` are the swept parameters (product grid in this order), ``points`` the
    parameter values of each point, ``results`` in the same (C) order.
    """

    names: tuple[str, ...]
    values: dict[str, np.ndarray]
    points: list[dict[str, Any]]
    results: list[BasinResult]
    config_hash: str = ""
    stats: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> list[dict[str, Any]]:
        """One ``--json`` object per point, with the point's parameter values."""
        return [{**pt, **res.summary()} for pt, res in
                zip(self.points, self.results, strict=True)]

    def target_fraction(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The target's basin fraction and its Wilson interval at every point (flat)."""
        tg = [r.target() for r in self.results]
        return (np.array([t["fraction"] for t in tg]), np.array([t["ci"][0] for t in tg]),
                np.array([t["ci"][1] for t in tg]))

    def to_dataset(self):
        """Per-point fractions over the grid dimensions (xarray), with provenance."""
        import xarray as xr

        shape = tuple(len(self.values[k]) for k in self.names)
        f, lo, hi = self.target_fraction()
        data = {
            "target_fraction": (self.names, f.reshape(shape)),
            "target_ci_lo": (self.names, lo.reshape(shape)),
            "target_ci_hi": (self.names, hi.reshape(shape)),
            "unclassified": (self.names, np.array([r.unclassified for r in self.results])
                             .reshape(shape)),
            "samples": (self.names, np.array([r.samples for r in self.results])
                        .reshape(shape)),
        }
        return xr.Dataset(data, coords={k: self.values[k] for k in self.names},
                          attrs=provenance(kind="basin-grid", config_hash=self.config_hash))


@dataclass
class _Plan:
    config: dict[str, Any]
    config_hash: str


def _grid_points(params: Params, options: BasinOptions, grid: Mapping[str, Any]):
    values: dict[str, np.ndarray] = {}
    for name, vals in grid.items():
        if name not in GRID_NAMES:
            raise ParameterError("grid", name, "one of " + ", ".join(GRID_NAMES),
                                 "an unknown parameter")
        arr = parse_values(name, vals) if isinstance(vals, str) else np.asarray(vals)
        if name in ("n", "q"):
            if not np.all(arr == np.round(arr)):
                raise ParameterError(f"grid {name}", list(arr), "integers", "not integral")
            arr = np.round(arr).astype(np.int64)
        else:
            arr = arr.astype(float)
        if arr.ndim != 1 or len(arr) < 1:
            raise ParameterError(f"grid {name}", vals, "at least one value", "empty")
        values[name] = arr
    if not values:
        raise ParameterError("grid", "{}", "at least one swept parameter", "empty")
    names = tuple(values)
    points, plist, olist = [], [], []
    for combo in itertools.product(*(values[k] for k in names)):
        pt = {k: (int(v) if k in ("n", "q") else float(v))
              for k, v in zip(names, combo, strict=True)}
        pch = {k: v for k, v in pt.items() if k != "spread"}
        p = params.replace(**pch) if pch else params
        o = options.replace(spread=pt["spread"]) if "spread" in pt else options
        _check_ring(p)
        points.append(pt)
        plist.append(p)
        olist.append(o)
    return names, values, points, plist, olist


def _basin_task(index: int, params: Params, options: BasinOptions, threads: int):
    res = run_basin(params, options, workers=threads)
    rec = res.to_record()
    rec["index"] = index
    return rec


def open_basin_store(path: str | os.PathLike) -> BasinGridResult:
    """Read a basin grid store (finished points only) as a :class:`BasinGridResult`."""
    store = Path(path)
    meta = read_store_config(store)
    if meta is None or meta.get("config", {}).get("format") != STORE_FORMAT:
        raise SweepStoreError(f"{str(store)!r} is not a twistkit basin store")
    cfg = meta["config"]
    params = Params(**cfg["base_params"])
    options = BasinOptions(**cfg["options"])
    names, values, points, _, _ = _grid_points(params, options, cfg["grid"])
    results, done_points = [], []
    for i, pt in enumerate(points):
        rec = read_point(store, i, BasinResult.from_record)
        if rec is not None:
            results.append(BasinResult.from_record(rec))
            done_points.append(pt)
    return BasinGridResult(names, values, done_points, results, meta["config_hash"])


def run_basin_grid(
    params: Params,
    options: BasinOptions,
    grid: Mapping[str, Any],
    *,
    out: str | os.PathLike,
    execution: Execution | None = None,
) -> BasinGridResult:
    """Basin experiments over a product grid, one Dask task per point, durable and resumable.

    Parameters
    ----------
    params, options
        The base point; ``grid`` varies ``b1 b3 kappa sigma n q`` (model) and ``spread``.
    grid : mapping
        ``{name: values}`` (a sequence or a ``"START:STOP:COUNT"`` / ``"V1,V2"`` string).
    out : path
        The store: ``sweep.json`` (configuration and its SHA-256; a store of another
        configuration is refused with :class:`twistkit.sweep.SweepStoreError`) and
        ``points/p<index>.json``, one per finished point, written atomically.  A rerun of
        the same grid computes only the missing points.
    execution : Execution, optional
        As for :func:`twistkit.experiments.sweep.run_sweep` (embedded ``LocalCluster`` by
        default); ``threads`` are the threads per task sharing the point's samples, and a
        callable ``progress`` receives ``{"done", "total"}``.

    Returns
    -------
    BasinGridResult

    Examples
    --------
    >>> import twistkit as tk, tempfile
    >>> p = tk.Params(n=20, q=1, kappa=0.1, b1=0.5, b3=0.5)
    >>> g = run_basin_grid(p, BasinOptions(samples=4, init="paper"), {"spread": [0.5, 1.0]},
    ...                    out=tempfile.mkdtemp() + "/s",
    ...                    execution=Execution(processes=False, workers=1))
    >>> [r.samples for r in g.results]
    [4, 4]
    """
    execution = execution or Execution()
    progress = execution.progress if callable(execution.progress) else None
    t_start = time.perf_counter()
    names, values, points, plist, olist = _grid_points(params, options, grid)
    for pp, oo in zip(plist, olist, strict=True):  # every point, before anything runs
        check_basin(pp, oo, execution.threads or 1)
    config = {
        "format": STORE_FORMAT,
        "base_params": params.to_dict(),
        "options": options.to_dict(),
        "grid": {k: values[k].tolist() for k in names},
        "graph": "ring",
    }
    config = json.loads(to_json(config))
    digest = hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()
    store = Path(out)
    open_store(store, _Plan(config, digest))
    records: dict[int, dict[str, Any]] = {}
    for i in range(len(points)):
        rec = read_point(store, i, BasinResult.from_record)
        if rec is not None:
            records[i] = rec
    reused = len(records)
    todo = [i for i in range(len(points)) if i not in records]
    if todo:
        with dask_client(execution, len(todo)) as client:
            from distributed import as_completed

            futures = [
                client.submit(_basin_task, i, plist[i], olist[i], execution.threads,
                              key=f"twistkit-basin-{digest[:16]}-{i}",
                              retries=execution.retries, pure=False)
                for i in todo
            ]
            try:
                for done, fut in enumerate(as_completed(futures), start=1):
                    rec = fut.result()
                    write_point(store, rec, None)
                    records[int(rec["index"])] = rec
                    fut.release()
                    if progress is not None:
                        progress({"done": done, "total": len(todo)})
            finally:
                for f in futures:
                    f.cancel()
    results = [BasinResult.from_record(records[i]) for i in range(len(points))]
    stats = {"points": len(points), "computed": len(todo), "reused": reused,
             "path": str(store), "config_hash": digest,
             "wall_s": round(time.perf_counter() - t_start, 3)}
    return BasinGridResult(names, values, points, results, digest, stats)
