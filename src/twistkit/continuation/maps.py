"""Stability maps in two parameters, drawn from the curves of events.

``stability_map(problem, options)`` follows the curves that bound the regions of a map in
``(b1, y)`` (:mod:`.curves`), ``y`` one of ``b3``, ``sigma``, ``kappa`` (CL) or ``delay``:

* the twisted state's stability boundary ``b1_c(y)`` (pitchfork or Hopf curve, with its
  mode-interaction corners): the twisted state is stable for ``b1 > b1_c(y)``;
* the fold curve ``b1_f(y)`` of the bifurcating branch where it bifurcates subcritically
  (started at a degenerate pitchfork, or at the lower end of ``y`` when the bifurcation is
  subcritical there): the branch's stable (upper) part reaches up to ``b1_f``; where the
  bifurcation is supercritical it reaches up to ``b1_c``.  Between ``b1_c`` and ``b1_f``
  both are stable (hysteresis);
* with ``delay``, the twisted state's Hopf curve ``tau_c(b1)``: stable for ``tau < tau_c``
  (the bifurcating branches of the delayed loop are not followed).

The regions are then evaluated on a fine grid from those curves (:class:`StabilityMap`,
codes :data:`REGIONS`), never from a grid of simulations; :func:`brute_force_regions` gives
that grid of simulations for comparison.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from twistkit.continuation.base import finite_option, integer_option
from twistkit.continuation.codim2 import cubic_coefficient
from twistkit.continuation.crossing import TwistedCrossing, problem_at
from twistkit.continuation.curve_results import Curves
from twistkit.continuation.curves import CurveOptions, EventCurves
from twistkit.continuation.options import ContinuationOptions
from twistkit.errors import ParameterError
from twistkit.models.base import Problem

__all__ = ["MapOptions", "StabilityMap", "stability_map", "brute_force_regions",
           "sweep_agreement", "REGIONS", "MAP_Y"]

#: Region codes of a map: bit 1 the twisted state stable, bit 2 the bifurcating branch.
REGIONS = {0: "none", 1: "twisted", 2: "branch", 3: "both"}
#: Second axes of a map.
MAP_Y = ("b3", "sigma", "kappa", "delay")



#: The finest grid of regions per axis: the regions of a map are drawn from its curves, so a
#: grid finer than the figure's pixels adds memory (``resolution^2`` cells) and nothing else.
MAX_RESOLUTION = 4001

@dataclass(frozen=True)
class MapOptions:
    """The axes of a map (validated on construction).

    Parameters
    ----------
    x : tuple
        ``(name, start, stop)`` of the horizontal axis; ``name`` is ``b1``, ``0 <= start <
        stop``.
    y : tuple
        ``(name, start, stop)`` of the vertical axis, ``name`` one of :data:`MAP_Y`,
        ``start < stop`` within the parameter's range.
    resolution : int
        Grid points per axis the regions are evaluated on, ``>= 2``.

    Examples
    --------
    >>> MapOptions(("b1", 0.0, 0.6), ("b3", 0.0, 1.0)).resolution
    201
    """

    x: tuple[str, float, float] = ("b1", 0.0, 0.6)
    y: tuple[str, float, float] = ("b3", 0.0, 1.0)
    resolution: int = 201

    def __post_init__(self) -> None:
        xname, x0, x1 = self.x
        if xname != "b1":
            raise ParameterError("x", xname, "b1 (the horizontal axis of a map)")
        x0 = finite_option("x", x0, "b1=START:STOP with 0 <= START < STOP")
        x1 = finite_option("x", x1, "b1=START:STOP with 0 <= START < STOP")
        if not 0 <= x0 < x1 or x1 > 1e4:
            raise ParameterError("x", f"b1={x0:g}:{x1:g}", "b1=START:STOP with 0 <= START < "
                                 "STOP <= 1e4")
        yname, y0, y1 = self.y
        if yname not in MAP_Y:
            raise ParameterError("y", yname, "one of " + ", ".join(MAP_Y))
        y0 = finite_option("y", y0, "NAME=START:STOP with START < STOP")
        y1 = finite_option("y", y1, "NAME=START:STOP with START < STOP")
        if not y0 < y1:
            raise ParameterError("y", f"{yname}={y0:g}:{y1:g}", "NAME=START:STOP with "
                                 "START < STOP")
        try:
            CurveOptions("hopf" if yname == "delay" else "pitchfork", yname, y0, y1)
        except ParameterError as err:
            raise ParameterError("y", f"{yname}={y0:g}:{y1:g}", err.allowed) from None
        allowed = f"an integer 2 <= resolution <= {MAX_RESOLUTION}"
        if integer_option("resolution", self.resolution, 2, allowed) > MAX_RESOLUTION:
            raise ParameterError("resolution", self.resolution, allowed)
        object.__setattr__(self, "x", ("b1", x0, x1))
        object.__setattr__(self, "y", (yname, y0, y1))


@dataclass
class StabilityMap:
    """A map: the curves bounding its regions, and the regions on a grid.

    ``regions[j, i]`` is the code (:data:`REGIONS`) at ``(xs[i], ys[j])``.

    Attributes
    ----------
    x, y : str
        The names of the axes: ``b1`` and one of :data:`MAP_Y`.
    xs, ys : numpy.ndarray
        The grid of each axis (``resolution`` points from start to stop).
    regions : numpy.ndarray of int, shape ``(len(ys), len(xs))``
        Region codes: bit 1 the twisted state stable, bit 2 the bifurcating branch.
    curves : Curves
        The curves of events that bound the regions.
    messages : list of str
        Notes of the run (curves not found, extra families added).

    Examples
    --------
    >>> import numpy as np
    >>> from twistkit.continuation.curve_results import Curves
    >>> m = StabilityMap("b1", "b3", np.linspace(0, 1, 2), np.linspace(0, 1, 2),
    ...                  np.array([[2, 1], [0, 3]]), Curves("b1", "b3", "km"))
    >>> m.fractions()
    {'none': 0.25, 'twisted': 0.25, 'branch': 0.25, 'both': 0.25}
    >>> m.to_dict()["x_range"]
    [0.0, 1.0]
    """

    x: str
    y: str
    xs: np.ndarray
    ys: np.ndarray
    regions: np.ndarray
    curves: Curves
    messages: list[str] = field(default_factory=list)

    def fractions(self) -> dict[str, float]:
        """The share of the map each region covers."""
        return {name: float(np.mean(self.regions == code)) for code, name in REGIONS.items()}

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of ``twistkit map --json``."""
        return {"x": self.x, "y": self.y,
                "x_range": [float(self.xs[0]), float(self.xs[-1])],
                "y_range": [float(self.ys[0]), float(self.ys[-1])],
                **self.curves.to_dict(), "regions": self.fractions(),
                "messages": list(self.messages)}


def _boundary(curves: Curves, kinds: tuple[str, ...], ys: np.ndarray) -> np.ndarray:
    """``b1`` of the curves of ``kinds`` at each ``y`` (nan where none; the largest where
    several)."""
    out = np.full(ys.size, np.nan)
    for cv in curves.curves:
        if cv.kind not in kinds or len(cv) < 2:
            continue
        v2, v = np.asarray(cv.values2), np.asarray(cv.values)
        order = np.argsort(v2)
        v2, v = v2[order], v[order]
        inside = (ys >= v2[0]) & (ys <= v2[-1])
        got = np.interp(ys[inside], v2, v)
        cur = out[inside]
        out[inside] = np.where(np.isnan(cur), got, np.fmax(cur, got))
    return out


def _delay_regions(curves: Curves, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    tau = np.full(xs.size, np.inf)
    for cv in curves.curves:
        v, v2 = np.asarray(cv.values), np.asarray(cv.values2)
        inside = (xs >= v.min()) & (xs <= v.max())
        tau[inside] = np.interp(xs[inside], v, v2)
    b1c = _critical_without_delay(curves)
    stable = (ys[:, None] < tau[None, :]) & (xs[None, :] > b1c)
    return stable.astype(int)


def _critical_without_delay(curves: Curves) -> float:
    return float(curves.params.get("b1c", -math.inf))


def stability_map(problem: Problem, options: MapOptions) -> StabilityMap:
    """The stability map of ``problem`` over ``options``' axes (module docstring).

    Parameters
    ----------
    problem : Problem
        The model (a network or its continuum limit); its ``b1`` and its value of the
        second axis are replaced by the lower ends of the axes.
    options : MapOptions
        The axes ``x = ("b1", start, stop)`` and ``y = (name, start, stop)`` and the
        resolution of the grid of regions.

    Returns
    -------
    StabilityMap
        The curves that bound the regions (stability boundary, fold curves, or the Hopf
        curve in ``delay``) and the region codes on the ``resolution x resolution`` grid.

    Examples
    --------
    >>> import twistkit as tk
    >>> prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4), modes=16)
    >>> m = stability_map(prob, MapOptions(("b1", 0.0, 0.5), ("b3", 0.0, 1.0), 21))
    >>> sorted(p.kind for p in m.curves.codim2)
    ['degenerate-pitchfork']
    >>> int(m.regions[0, -1]), int(m.regions[0, 0])  # b3 = 0: twisted at b1 = 0.5
    (1, 2)
    """
    (_, x0, x1), (yname, y0, y1) = options.x, options.y
    xs = np.linspace(x0, x1, options.resolution)
    ys = np.linspace(y0, y1, options.resolution)
    start = problem_at(problem.with_params(problem.params.replace(b1=x0)), yname, y0)
    copts = ContinuationOptions(start=x0, stop=x1) if x0 != x1 else ContinuationOptions()
    algo = EventCurves()
    kind = _boundary_kind(start, yname, y0)
    curves = algo.follow(start, copts, CurveOptions(kind, yname, y0, y1))
    messages = curves.messages
    if yname == "delay":
        from twistkit.continuation.twisted import twisted_spectrum

        lam, _ = twisted_spectrum(start, "b1", 0.0)
        curves.params["b1c"] = float(np.max(lam.real[1:]))
        return StabilityMap("b1", yname, xs, ys, _delay_regions(curves, xs, ys), curves,
                            messages)
    has_fold = any(c.kind == "fold" for c in curves.curves)
    mode = curves.curves[0].mode or 1
    if not has_fold and kind == "pitchfork":
        gain = TwistedCrossing(start, yname, mode).critical(y0)
        if cubic_coefficient(start, mode, gain) > 0:
            try:
                folds = algo.follow(start, copts, CurveOptions("fold", yname, y0, y1))
                curves.curves.extend(folds.curves)
                n0 = len(curves.curves) - len(folds.curves)
                curves.codim2.extend(dataclasses.replace(p, curve=p.curve + n0)
                                     for p in folds.codim2)
            except ParameterError as err:
                messages.append(f"no fold curve: {err}")
    if kind == "pitchfork":
        _other_family_folds(start, algo, copts, CurveOptions(kind, yname, y0, y1), curves)
    b1c = _boundary(curves, ("pitchfork", "hopf"), ys)
    b1f = _boundary(curves, ("fold",), ys)
    top = np.where(np.isnan(b1f), b1c, np.fmax(b1f, b1c))
    twisted = xs[None, :] > b1c[:, None]
    branch = xs[None, :] < top[:, None]
    regions = twisted.astype(int) + 2 * branch.astype(int)
    return StabilityMap("b1", yname, xs, ys, regions, curves, messages)


def _other_family_folds(problem: Problem, algo: EventCurves, copts: ContinuationOptions,
                        curve: CurveOptions, curves: Curves) -> None:
    """Add the fold curves of the midpoint lattice family (:class:`~.options.SwitchOptions`):
    on a discrete ring or grid the two families fold at different gains, and the one pinned
    stably is the one whose fold lies further out (the regions take the outermost fold)."""
    fold_kinds = [c for c in curves.curves if c.kind == "fold"]
    if not fold_kinds:
        return
    mid = dataclasses.replace(copts, switching=dataclasses.replace(copts.switching,
                                                                   lattice="midpoint"))
    try:
        if any(p.kind == "degenerate-pitchfork" for p in curves.codim2):
            other = algo.follow(problem, mid, curve)
        else:
            other = algo.follow(problem, mid, dataclasses.replace(curve, kind="fold"))
    except ParameterError as err:
        curves.messages.append(f"midpoint family: {err}")
        return
    n0 = len(curves.curves)
    new = [c for c in other.curves if c.kind == "fold"]
    curves.curves.extend(new)
    curves.messages.append(f"curves {n0}..{n0 + len(new) - 1}: fold curves of the midpoint "
                           "lattice family")


def _boundary_kind(problem: Problem, yname: str, y0: float) -> str:
    if yname == "delay":
        return "hopf"
    from twistkit.continuation.twisted import twisted_spectrum

    lam, modes = twisted_spectrum(problem, "b1", 0.0)
    lam = np.where(modes == 0, -np.inf, lam.real) + 1j * lam.imag
    i = int(np.argmax(lam.real))
    return "hopf" if abs(lam[i].imag) > 1e-12 else "pitchfork"


def brute_force_regions(problem: Problem, xs: np.ndarray, yname: str, ys: np.ndarray,
                        t_end: float = 800.0, threshold: float = 0.05) -> np.ndarray:
    """Region codes from simulations at every grid point (for comparison with a map).

    At each ``(b1, y)`` runs of ``problem.rhs`` (SciPy's ``LSODA``, ``rtol = 1e-8``) to
    ``t_end``: one from the twisted state with a small perturbation (``1e-2`` times the
    modes 1 to 4), and from the bifurcating branch: the states of a one-parameter
    continuation at that ``y`` (both lattice families, up to ``r = 3``) at ``b1``
    (interpolated between its two points round ``b1``, or extrapolated from a branch's end
    within one grid step), the stable ones first, else a mode-``q`` sine of amplitude 1.
    The twisted state counts as stable if the first run ends with ``max |v| < threshold``;
    the branch if a run from it ends with a mode-``q`` amplitude
    ``a = 2 |<v, e^{2 pi i q x}>|`` of at least ``threshold`` that it also had a quarter of
    the run before, and that equals the amplitude of the branch's state it started from to
    ``0.02 + 0.05 a`` (it stayed on the branch, up to the ring's translations and
    reflection); from the sine, if the phases ``theta + v`` still wind ``q`` times round
    the ring.  The branch's state is compared, not a bound on ``v``: at large amplitude the
    branch deforms continuously into states that wind differently (at ``b1 = b3 = 0``,
    ``q = 1``, ``kappa = 0.4`` its stable state has ``max |v| = 3.04`` and winds 0 times).
    ``delay`` is not supported.
    """
    import scipy.integrate as sint

    from twistkit.continuation.driver import continuation
    from twistkit.continuation.options import SwitchOptions
    from twistkit.continuation.palc import PseudoArclength

    if yname == "delay":
        raise ParameterError("y", yname, "b3, sigma or kappa for a brute-force map")
    out = np.zeros((ys.size, xs.size), int)
    q = problem.params.q
    x = np.asarray(problem.x, float)
    theta = np.asarray(problem.theta, float)
    small = 1e-2 * np.sum([np.sin(2 * np.pi * k * x + k) for k in range(1, 5)], axis=0)
    wave = np.exp(-2j * np.pi * q * x)

    def amp(v: np.ndarray) -> float:
        return float(2 * abs(np.mean(v * wave)))

    reach = float(xs[1] - xs[0]) if xs.size > 1 else 0.0
    copts = ContinuationOptions(start=float(xs[0]), stop=float(xs[-1]), r_max=3.0,
                                switching=SwitchOptions(lattice="both"))
    for j, y in enumerate(ys):
        base = problem_at(problem.with_params(problem.params.replace(b1=float(xs[0]))),
                          yname, float(y))
        res = continuation(base, PseudoArclength(), copts)
        for i, b1 in enumerate(xs):
            prob = base.with_params(base.params.replace(b1=float(b1)))
            starts, fallback = _branch_starts(res, float(b1), q, x, reach)
            code = 0
            for bit, v0 in [(1, small)] + [(2, v) for v in starts]:
                if bit == 2 and code & 2:
                    break
                sol = sint.solve_ivp(prob.rhs, (0.0, t_end), v0, method="LSODA",
                                     rtol=1e-8, atol=1e-10, t_eval=[0.75 * t_end, t_end])
                late, last = sol.y[:, 0], sol.y[:, -1]
                a = amp(last)
                if bit == 1 and float(np.max(np.abs(last))) < threshold:
                    code |= 1
                elif bit == 2 and min(a, amp(late)) >= threshold:
                    if fallback:
                        on = _winding(theta + last) == q
                    else:
                        on = abs(a - amp(v0)) <= 0.02 + 0.05 * a
                    code |= 2 if on else 0
            out[j, i] = code
    return out


def _winding(u: np.ndarray) -> int:
    """The winding number of the phases ``u`` round the ring (consecutive differences
    wrapped into ``[-pi, pi)``)."""
    d = np.mod(np.diff(u, append=u[:1]) + np.pi, 2 * np.pi) - np.pi
    return int(round(float(d.sum()) / (2 * np.pi)))


def _branch_starts(res, b1: float, q: int, x: np.ndarray, reach: float
                   ) -> tuple[list[np.ndarray], bool]:
    """States of the bifurcating branches of ``res`` at ``b1``, interpolated between the
    two points round it, or extrapolated linearly from a branch's end within ``reach`` (the
    stable ones first, the largest amplitude first), or a mode-``q`` sine of amplitude 1
    if none reaches ``b1`` (then ``True`` second)."""
    cands = []
    for br in res.branches[1:]:
        vals = np.asarray(br.values)
        if len(vals) < 2:
            continue
        pairs = [(k, k + 1) for k in range(len(vals) - 1)
                 if (vals[k] - b1) * (vals[k + 1] - b1) <= 0 and vals[k] != vals[k + 1]]
        if not pairs and abs(vals[-1] - b1) <= reach and vals[-1] != vals[-2]:
            pairs = [(len(vals) - 2, len(vals) - 1)]
        for k, k1 in pairs:
            t = (b1 - vals[k]) / (vals[k1] - vals[k])
            m = k if t < 0.5 else k1
            state = (1 - t) * np.asarray(br.states[k]) + t * np.asarray(br.states[k1])
            cands.append((not bool(br.stable[m]), -float(br.r[m]), state))
    cands.sort(key=lambda c: (c[0], c[1]))
    if not cands:
        return [np.sin(2 * np.pi * q * x)], True
    return [c[2] for c in cands[:2]], False


def curve_distance(m: StabilityMap, x: float, y: float) -> float:
    """The distance from ``(x, y)`` to the nearest curve of ``m``, in grid cells of its
    axes: ``max(|dx| / cell_x, |dy| / cell_y)`` (at most 1: the curve passes through one
    of the eight cells round the point, or the point's own); ``inf`` without curves.

    Examples
    --------
    >>> from twistkit.continuation.curve_results import Curve, Curves
    >>> cv = Curves("b1", "b3", "cl", curves=[Curve("fold", "b1", "b3",
    ...     np.array([0.2, 0.4]), np.array([0.0, 1.0]), 1)])
    >>> xs = ys = np.linspace(0.0, 1.0, 11)
    >>> m = StabilityMap("b1", "b3", xs, ys, np.zeros((11, 11), int), cv)
    >>> round(curve_distance(m, 0.0, 0.0), 12), round(curve_distance(m, 0.3, 0.5), 12)
    (2.0, 0.0)
    """
    cx, cy = m.xs[1] - m.xs[0], m.ys[1] - m.ys[0]
    best = math.inf
    for cv in m.curves.curves:
        v, v2 = np.asarray(cv.values, float), np.asarray(cv.values2, float)
        px, py = (v - x) / cx, (v2 - y) / cy
        if px.size == 1:
            best = min(best, float(max(abs(px[0]), abs(py[0]))))
            continue
        # the polyline, sampled at a twentieth of a cell
        seg = np.maximum(np.abs(np.diff(px)), np.abs(np.diff(py)))
        for k in range(px.size - 1):
            t = np.linspace(0.0, 1.0, max(2, int(math.ceil(20 * seg[k])) + 1))
            sx = px[k] + t * (px[k + 1] - px[k])
            sy = py[k] + t * (py[k + 1] - py[k])
            best = min(best, float(np.min(np.maximum(np.abs(sx), np.abs(sy)))))
    return best


def sweep_agreement(m: StabilityMap, regions: np.ndarray) -> dict[str, Any]:
    """Compare a map with region codes from simulations on the map's own grid
    (:func:`brute_force_regions` at ``m.xs``, ``m.ys``).

    Parameters
    ----------
    m : StabilityMap
        The map (its curves and its regions).
    regions : numpy.ndarray of int, shape ``m.regions.shape``
        The region codes of the simulations.

    Returns
    -------
    dict
        ``agreement`` (the share of grid points with equal codes), ``cells`` (their
        number) and ``mismatches``: for each point that differs, its ``x`` and ``y``, the
        ``map`` and ``sweep`` codes and ``distance``, the distance to the nearest curve
        in grid cells (:func:`curve_distance`).

    Examples
    --------
    >>> import numpy as np
    >>> from twistkit.continuation.curve_results import Curve, Curves
    >>> cv = Curves("b1", "b3", "cl", curves=[Curve("pitchfork", "b1", "b3",
    ...     np.array([0.5, 0.5]), np.array([0.0, 1.0]), 1)])
    >>> xs = ys = np.linspace(0.0, 1.0, 5)
    >>> m = StabilityMap("b1", "b3", xs, ys, np.where(xs > 0.5, 1, 2)[None, :].repeat(5, 0),
    ...                  cv)
    >>> sweep = m.regions.copy(); sweep[2, 2] = 3
    >>> out = sweep_agreement(m, sweep)
    >>> out["agreement"], out["mismatches"][0]["distance"]
    (0.96, 0.0)
    """
    regions = np.asarray(regions)
    if regions.shape != m.regions.shape:
        raise ParameterError("regions", f"shape {regions.shape}",
                             f"the map's grid, shape {m.regions.shape}")
    bad = np.argwhere(regions != m.regions)
    out = [{"x": float(m.xs[i]), "y": float(m.ys[j]), "map": int(m.regions[j, i]),
            "sweep": int(regions[j, i]),
            "distance": curve_distance(m, float(m.xs[i]), float(m.ys[j]))}
           for j, i in bad]
    return {"agreement": 1.0 - len(bad) / regions.size, "cells": int(regions.size),
            "mismatches": out}
