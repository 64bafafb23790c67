"""Sampling and classification of basin states, and the statistics of their counts.

:func:`initial_deviation` draws sample ``i`` from ``(seed, i)`` alone; :func:`classify_state`
classifies phases by their winding number (:func:`winding_number`), their deviation from
the nearest twisted state and the leading-term amplitude and its rates (the kinds
``twisted``, ``modulated``, ``oscillating``, ``other``); :func:`wilson_interval` gives the
Wilson 95 % interval of a count.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from twistkit.errors import ParameterError
from twistkit.experiments.basin.options import BasinOptions

__all__ = ["Z95", "initial_deviation", "wrap_pi", "winding_number", "StateClass",
           "classify_state", "wilson_interval"]

#: Two-sided 95 % standard normal quantile, ``Phi^{-1}(0.975)``.
Z95 = 1.959963984540054


def initial_deviation(options: BasinOptions, theta: np.ndarray, index: int) -> np.ndarray:
    """Initial deviation ``v(0)`` of sample ``index`` (reproducible from ``(seed, index)``).

    Parameters
    ----------
    options : BasinOptions
    theta : ndarray, shape (n,)
        The target's phases ``2 pi q k / n``, ``k = 1..n``.
    index : int
        Sample index ``>= 0``.

    Examples
    --------
    >>> th = 2 * np.pi * np.arange(1, 5) / 4
    >>> v = initial_deviation(BasinOptions(samples=1, init="paper", spread=0.5), th, 3)
    >>> bool(np.all(np.abs(v) <= 0.5 * np.pi))
    True
    """
    s = options.sampling
    rng = np.random.default_rng([s.seed, int(index)])
    n = len(theta)
    initial = s.initial
    v = initial.draw(theta, np.arange(1, n + 1) / n, rng)
    if initial.kind in ("paper", "gaussian"):
        v = s.spread * v
    return v


# --------------------------------------------------------------------------- classification
def wrap_pi(x: np.ndarray) -> np.ndarray:
    """``x`` wrapped into ``[-pi, pi)``.

    Examples
    --------
    >>> float(wrap_pi(np.array([3 * np.pi / 2]))[0]) == -np.pi / 2
    True
    """
    return np.mod(np.asarray(x) + np.pi, 2 * np.pi) - np.pi


def winding_number(u: np.ndarray) -> int:
    r"""Winding number of phases on a ring: $\frac{1}{2\pi}\sum_k \mathrm{wrap}(u_{k+1} - u_k)$.

    The differences run over consecutive nodes including $u_1 - u_n$ and are wrapped into
    $[-\pi, \pi)$, so the sum is an integer multiple of $2\pi$ (rounded). The q-twisted state
    $u_k = 2\pi q k/n$ has winding $q$ for $|q| < n/2$.

    Parameters
    ----------
    u : ndarray, shape (n,)
        The phases.

    Returns
    -------
    int

    Examples
    --------
    >>> winding_number(2 * np.pi * 3 * np.arange(1, 101) / 100)
    3
    >>> winding_number(np.zeros(10))
    0
    """
    u = np.asarray(u, dtype=float)
    d = wrap_pi(np.diff(u, append=u[:1]))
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
    eq. (28) on mode ``m = max(|w|, 1)`` (``cm, sm`` the mean of ``wrap(phi - c)`` times
    ``cos``/``sin`` of ``2 pi m k/n``), and their rates follow from ``du`` by the chain rule.

    Kinds (the tolerances of ``options.classification``): ``twisted`` if the deviation is
    below ``tol_twisted``; else ``modulated`` if the velocity spread
    ``max_k |du_k - mean du|`` is below ``tol_steady``; else ``oscillating`` if
    ``|dr/dt| / r < tol_rate``, ``|dpsi/dt| > rate_min``
    and the velocities are those of a rotating wave (``du - mean du`` parallel to the centred
    slope ``g - mean g``, relative residual below ``tol_wave``); else ``other``.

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
    centre = float(np.angle(np.mean(np.exp(1j * phi))))
    dev_v = wrap_pi(phi - centre)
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
    d = wrap_pi(np.roll(u, -1) - u)  # d_k = wrap(u_{k+1} - u_k)
    g = 0.5 * (d + np.roll(d, 1))
    gc = g - np.mean(g)
    gg = float(gc @ gc)
    dd = float(ddv @ ddv)
    wave = float(np.sqrt(max(dd - (ddv @ gc) ** 2 / gg, 0.0) / dd)) if gg > 0 and dd > 0 else 1.0
    c = options.classification
    if deviation < c.tol_twisted:
        kind = "twisted"
    elif spread < c.tol_steady:
        kind = "modulated"
    elif (r > 0 and abs(r_rate) / r < c.tol_rate and abs(psi_rate) > c.rate_min
          and wave < c.tol_wave):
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

