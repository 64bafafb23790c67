"""The set of gains ``b1`` each linear requirement of the twisted state admits, by exact
root-finding on the exact formulas of :class:`~twistkit.design.linear.TwistedLinear`.

A requirement is a function ``g(b1)``, admissible where ``g >= 0``.  Its sign is scanned on
``SCAN + 1`` equispaced gains in ``[0, B]`` and every sign change is solved by Brent's method
to ``XTOL``: the admitted set is a union of intervals (:class:`GainSet`).  The decay rate and
the noise variance are monotone in ``b1`` with every node controlled, so their set is one
interval ``[b1_low, B]``; the critical delay falls like ``pi/(2 b1)`` at large gains, so
``delay_max`` admits an interval ``[b1_low, b1_high]``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from twistkit.design.linear import TwistedLinear
from twistkit.design.requirements import Requirements

__all__ = ["GainSet", "linear_sets", "intersect", "conflicts", "SCAN", "XTOL", "STABLE_EPS"]

#: Intervals of the sign scan of each requirement on ``[0, B]``.
SCAN = 12
#: Tolerance of Brent's method on each boundary.
XTOL = 1e-12
#: The smallest decay rate counted as stable when no margin is asked for.
STABLE_EPS = 1e-9

_BIG = 1e12


@dataclass(frozen=True)
class GainSet:
    """The gains ``b1`` in ``[0, top]`` that a requirement admits, as sorted intervals.

    ``label`` names the requirement as the command line does (``"margin 0.1"``); ``best``
    is ``(b1, g)`` with the largest ``g`` scanned (how close an unmet requirement comes).
    """

    name: str
    label: str
    intervals: tuple[tuple[float, float], ...]
    top: float
    best: tuple[float, float]

    @property
    def empty(self) -> bool:
        return not self.intervals

    def describe(self) -> str:
        """``"margin 0.1 needs b1 >= 0.631"``, ``"... needs 0.2 <= b1 <= 0.574"``."""
        if self.empty:
            return (f"{self.label} cannot be met for 0 <= b1 <= {self.top:.4g} (closest at "
                    f"b1 = {self.best[0]:.4g})")
        parts = []
        for lo, hi in self.intervals:
            if hi >= self.top and lo > 0:
                parts.append(f"b1 >= {lo:.4g}")
            elif lo <= 10 * STABLE_EPS and hi < self.top:
                parts.append(f"b1 <= {hi:.4g}")
            elif lo <= 10 * STABLE_EPS:
                parts.append(f"any b1 <= {self.top:.4g}")
            else:
                parts.append(f"{lo:.4g} <= b1 <= {hi:.4g}")
        return f"{self.label} needs " + " or ".join(parts)


def _gain_set(name: str, label: str, g: Callable[[float], float], top: float,
              scan: tuple[float, float] | None = None) -> GainSet:
    """The set of ``g >= 0`` in ``[0, top]``, scanned on ``scan`` (default ``[0, top]``;
    outside it ``g < 0`` is known), densest near its lower end."""
    a, b = scan if scan is not None else (0.0, top)
    x = a + (b - a) * (np.arange(SCAN + 1) / SCAN) ** (2 if scan is not None else 1)
    vals = np.array([g(float(v)) for v in x])
    ok = vals >= 0
    roots: list[float] = []
    for i in range(SCAN):
        if ok[i] != ok[i + 1]:
            roots.append(float(brentq(g, x[i], x[i + 1], xtol=XTOL, maxiter=200)))
    intervals = []
    lo = float(a) if ok[0] else None
    for rt in roots:
        if lo is None:
            lo = rt
        else:
            intervals.append((lo, rt))
            lo = None
    if lo is not None:
        intervals.append((lo, top if b >= top else float(b)))
    # a boundary solved to XTOL may sit a rounding outside: step in until it is admissible
    fixed = []
    for a, b in intervals:
        for _ in range(40):
            if g(a) >= 0 or a >= b:
                break
            a = a + XTOL * max(1.0, abs(a))
        fixed.append((float(a), float(b)))
    i = int(np.argmax(vals))
    return GainSet(name, label, tuple(fixed), float(top), (float(x[i]), float(vals[i])))


def linear_sets(lin: TwistedLinear, req: Requirements, top: float) -> list[GainSet]:
    """The admitted set of every linear requirement of the twisted state (stability, margin,
    delay, noise) on ``[0, top]``."""
    alpha = req.margin if req.margin is not None else STABLE_EPS
    label = f"margin {req.margin:g}" if req.margin is not None else "stability"
    name = "margin" if req.margin is not None else "stable"
    sets = [_gain_set(name, label, lambda b: -lin.abscissa(b) - alpha, top)]
    stable = sets[0] if req.margin is None else _gain_set(
        "stable", "stability", lambda b: -lin.abscissa(b) - STABLE_EPS, top)
    if stable.empty:
        scan = (0.0, top)
    else:
        scan = stable.intervals[0]
    if req.delay_max is not None:
        tau = float(req.delay_max)
        # every node controlled: the rotation mode alone gives tau_c <= pi / (2 b1)
        hi = min(scan[1], math.pi / (2 * tau)) if lin.full else scan[1]
        sets.append(_gain_set("delay_max", f"delay-max {tau:g}",
                              lambda b: min(lin.critical_delay(b), _BIG) - tau, top,
                              (scan[0], max(hi, scan[0]))))
    if req.noise is not None:
        nb = req.noise

        def g_rms(b: float) -> float:
            msd = lin.msd(b, nb.noise)
            return nb.rms_max ** 2 - (msd if math.isfinite(msd) else _BIG)

        sets.append(_gain_set("rms_max", f"rms-max {nb.rms_max:g} at noise {nb.noise:g}",
                              g_rms, top, scan))
    return sets


def intersect(sets: list[GainSet]) -> list[tuple[float, float]]:
    """The gains every set admits, as sorted intervals."""
    if not sets:
        return []
    cur = list(sets[0].intervals)
    for s in sets[1:]:
        nxt = []
        for a, b in cur:
            for c, d in s.intervals:
                lo, hi = max(a, c), min(b, d)
                if lo <= hi:
                    nxt.append((lo, hi))
        cur = sorted(nxt)
    return cur


def conflicts(sets: list[GainSet]) -> list[str]:
    """Why no gain meets every set: each unmeetable requirement, and each pair of
    requirements with disjoint sets with the gap between them (``"margin 0.1 needs
    b1 >= 0.631; delay-max 2 needs b1 <= 0.574 (apart by 0.057)"``)."""
    out = [s.describe() for s in sets if s.empty]
    live = [s for s in sets if not s.empty]
    for i, a in enumerate(live):
        for b in live[i + 1:]:
            if intersect([a, b]):
                continue
            gap = min(abs(x - y) for ia in a.intervals for ib in b.intervals
                      for x in ia for y in ib)
            out.append(f"{a.describe()}; {b.describe()} (apart by {gap:.3g} in b1)")
    if not out and live:
        out.append("; ".join(s.describe() for s in live) + " (no gain meets them all)")
    return out
