"""Estimators of the paper's observables from simulated phases.

The leading term of the modulated / oscillating twisted solutions (Theorems thm:4a, thm:4b)
is eq. (27), ``u(x) = 2 pi q x + r sin(2 pi q x + psi) + Omega t``.  Its least-squares fit
on the nodes ``x_k = k/n`` (eq. (28)) uses the deviation ``v_k = u_k - 2 pi q k/n``::

    Omega t = mean_k v_k,
    c = mean_k v_k cos(2 pi q k/n),   s = mean_k v_k sin(2 pi q k/n),
    r = 2 sqrt(c^2 + s^2),            psi = atan2(c, s).

Two corrections to the printed eq. (28) are made (``docs/errata.md``): the projection is
on mode ``q`` (the printed ``cos(2 pi k / n)`` is mode 1, which carries nothing of a ``q >= 2``
state), and ``psi = atan2(c, s)`` (since ``r sin(theta + psi) = r sin(psi) cos(theta) +
r cos(psi) sin(theta)``), not ``arctan(s / c)``.  On ``n > 2q`` equispaced nodes the functions
``1, cos(q theta), sin(q theta)`` are orthogonal, so these projections are the exact
least-squares fit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "STEADY_ROTATION",
    "LeadingTerm",
    "leading_term",
    "leading_term_profile",
    "max_deviation",
    "order_parameter",
    "Rotation",
    "rotation",
]


@dataclass
class LeadingTerm:
    """Fitted leading term, arrays over time (or scalars for one snapshot).

    ``spread`` (filled by :func:`leading_term`) is ``max_k |v_k - Omega_t|`` with
    ``v = u - 2 pi q x``: the sup-norm distance from the nearest member of the twisted family
    eq. (10) (a twisted state shifted by a constant phase).
    """

    Omega_t: np.ndarray
    r: np.ndarray
    psi: np.ndarray
    c: np.ndarray
    s: np.ndarray
    spread: np.ndarray | None = None


def _twist_angle(q: int, npts: int, offset: int) -> np.ndarray:
    k = np.arange(offset, npts + offset)
    return 2 * np.pi * q * k / npts


def leading_term(u: np.ndarray, q: int, *, offset: int = 1) -> LeadingTerm:
    """Least-squares fit of eq. (27) of the paper to phases ``u`` (last axis: nodes).

    Parameters
    ----------
    u : ndarray, shape (..., n)
        Unwrapped phases at one or more times.
    q : int
        Twist.
    offset : int
        Index of the first node: ``1`` for the KM (nodes ``k = 1..n``), ``0`` for the CL grid
        ``x_m = m / M``.

    Returns
    -------
    LeadingTerm
        ``Omega_t`` (mean phase), amplitude ``r``, phase ``psi``, the projections ``c``,
        ``s`` and the ``spread`` ``max_k |v_k - Omega_t|``, each of shape ``u.shape[:-1]``.
        The fit projects on mode ``q`` (the errata page, E1).

    Examples
    --------
    >>> import numpy as np
    >>> n, q = 100, 2
    >>> x = np.arange(1, n + 1) / n
    >>> u = 2 * np.pi * q * x + 0.3 * np.sin(2 * np.pi * q * x + 0.5) + 1.0
    >>> fit = leading_term(u, q)
    >>> round(float(fit.r), 12), round(float(fit.psi), 12), round(float(fit.Omega_t), 12)
    (0.3, 0.5, 1.0)
    """
    u = np.asarray(u, dtype=float)
    npts = u.shape[-1]
    th = _twist_angle(q, npts, offset)
    cos_th, sin_th = np.cos(th), np.sin(th)
    lead = u.shape[:-1]
    rows = u.reshape(-1, npts)
    m = rows.shape[0]
    omega_t, c, s, spread = (np.empty(m) for _ in range(4))
    # Row blocks of about 512 KiB, so that the temporaries stay in cache; every value is
    # computed by the same NumPy operations on the same row as on the whole array (means
    # along the last axis are per row), so the results do not depend on the block size.
    block = max(1, min(m, _FIT_BLOCK // max(npts, 1)))
    v_buf = np.empty((block, npts))
    w_buf = np.empty((block, npts))
    for i in range(0, m, block):
        j = min(m, i + block)
        v, w = v_buf[: j - i], w_buf[: j - i]
        np.subtract(rows[i:j], th, out=v)
        omega_t[i:j] = v.mean(axis=-1)
        np.multiply(v, cos_th, out=w)
        c[i:j] = w.mean(axis=-1)
        np.multiply(v, sin_th, out=w)
        s[i:j] = w.mean(axis=-1)
        np.subtract(v, omega_t[i:j, None], out=w)
        np.abs(w, out=w)
        spread[i:j] = w.max(axis=-1) if npts else 0.0
    omega_t, c, s, spread = (a.reshape(lead)[()] for a in (omega_t, c, s, spread))
    return LeadingTerm(
        Omega_t=omega_t,
        r=2 * np.hypot(c, s),
        psi=np.arctan2(c, s),
        c=c,
        s=s,
        spread=spread,
    )


#: Elements per row block of :func:`leading_term` (64 Ki doubles: 512 KiB).
_FIT_BLOCK = 1 << 16


def leading_term_profile(fit: LeadingTerm, q: int, x: np.ndarray) -> np.ndarray:
    """Evaluate eq. (27) ``2 pi q x + r sin(2 pi q x + psi) + Omega t`` at ``x``."""
    th = 2 * np.pi * q * np.asarray(x)
    r = np.asarray(fit.r)[..., None]
    psi = np.asarray(fit.psi)[..., None]
    om = np.asarray(fit.Omega_t)[..., None]
    return th + r * np.sin(th + psi) + om


def max_deviation(u: np.ndarray, target: np.ndarray) -> np.ndarray:
    """``max_k |u_k - hat u_k|``, the deviation from the target orbit (last axis).

    Parameters
    ----------
    u : ndarray, shape (..., n)
        Unwrapped phases.
    target : ndarray, broadcastable to ``u``
        The target's phases ``hat u``.

    Returns
    -------
    ndarray, shape ``u.shape[:-1]``
        The largest absolute deviation over the nodes.

    Examples
    --------
    >>> import numpy as np
    >>> float(max_deviation(np.array([0.0, 1.1, 2.0]), np.array([0.0, 1.0, 2.5])))
    0.5
    """
    return np.max(np.abs(np.asarray(u) - np.asarray(target)), axis=-1)


def order_parameter(u: np.ndarray, q: int = 0, *, offset: int = 1) -> np.ndarray:
    """Kuramoto order parameter ``|mean_k exp(i (u_k - 2 pi q k/n))|``.

    ``q = 0`` gives the classical order parameter (near 0 for a twisted state); ``q`` the
    twist gives the q-twisted order parameter (1 on the exact twisted state).

    Parameters
    ----------
    u : ndarray, shape (..., n)
        Phases (last axis: nodes).
    q : int
        Twist removed before averaging (``0``: none).
    offset : int
        Index of the first node (``1`` for the KM, ``0`` for the CL grid).

    Returns
    -------
    ndarray, shape ``u.shape[:-1]``
        Values in ``[0, 1]``.

    Examples
    --------
    >>> import numpy as np
    >>> u = 2 * np.pi * 3 * np.arange(1, 61) / 60          # the 3-twisted state
    >>> round(float(order_parameter(u)), 12), round(float(order_parameter(u, 3)), 12)
    (0.0, 1.0)
    """
    u = np.asarray(u, dtype=float)
    th = _twist_angle(q, u.shape[-1], offset) if q else 0.0
    x = u - th
    # |mean exp(i x)| as hypot(mean cos x, mean sin x): the same number (to rounding), four
    # times faster than the complex exponential on a (time, node) history
    return np.hypot(np.mean(np.cos(x), axis=-1), np.mean(np.sin(x), axis=-1))


@dataclass
class Rotation:
    """Summary of the phase ``psi(t)`` of the leading term over a window.

    ``oscillating`` is true when the amplitude is resolved (``r > r_min``) and ``psi``
    turns at a steady rate (:data:`STEADY_ROTATION`); ``period = 2 pi / |rate|`` then
    (Theorem thm:4b predicts ``2 pi / nu_q``).
    """

    oscillating: bool
    rate: float
    period: float
    r_mean: float
    r_rel_variation: float
    rate_rel_variation: float


#: The criterion of a steady rotation of ``psi`` over a window (:func:`rotation`): the rates
#: fitted to the two halves of the window agree to this relative difference, and ``psi``
#: stays within this fraction of the angle turned of its fitted line.  A deterministic
#: oscillating state turns at a constant rate (both are near 0); the drift of ``psi`` under
#: noise is a random walk, whose halves' rates differ and whose path strays from a line.
STEADY_ROTATION = 0.1


def rotation(
    t: np.ndarray, fit: LeadingTerm, *, r_min: float = 1e-5, rate_min: float = 1e-3
) -> Rotation:
    """Detect a steadily rotating ``psi(t)`` (an oscillating twisted state): ``r > r_min``,
    ``|rate| > rate_min`` and a steady rate (:data:`STEADY_ROTATION`).

    Parameters
    ----------
    t : ndarray
        Times of the window (at least 4).
    fit : LeadingTerm
        The fit at those times.
    r_min : float
        Amplitudes below this are treated as the twisted state itself (``psi`` undefined).
    rate_min : float
        Smallest rotation rate counted as rotating.

    Returns
    -------
    Rotation
        ``oscillating``, the rate of ``psi``, the ``period`` ``2 pi / |rate|`` (``inf`` when
        not oscillating), the mean amplitude and the relative variations of ``r`` and of the
        rate over the window.

    Examples
    --------
    >>> import numpy as np
    >>> n, t = 64, np.linspace(0, 20, 41)
    >>> x = np.arange(1, n + 1) / n
    >>> u = 2 * np.pi * x + 0.1 * np.sin(2 * np.pi * x[None, :] + 0.5 * t[:, None])
    >>> rot = rotation(t, leading_term(u, 1))
    >>> rot.oscillating, round(rot.rate, 9), round(rot.period, 6)
    (True, 0.5, 12.566371)
    """
    t = np.asarray(t, dtype=float)
    r = np.asarray(fit.r, dtype=float)
    psi = np.unwrap(np.asarray(fit.psi, dtype=float))
    r_mean = float(np.mean(r))
    r_var = float((r.max() - r.min()) / r_mean) if r_mean > 0 else 0.0
    if len(t) < 4 or r_mean <= r_min:
        return Rotation(False, 0.0, float("inf"), r_mean, r_var, 0.0)
    rate = float(np.polyfit(t, psi, 1)[0])
    half = len(t) // 2
    rates = [
        np.polyfit(t[:half], psi[:half], 1)[0] if half >= 2 else rate,
        np.polyfit(t[half:], psi[half:], 1)[0] if len(t) - half >= 2 else rate,
    ]
    rate_var = float(abs(rates[1] - rates[0]) / abs(rate)) if rate else 0.0
    line = np.polyval(np.polyfit(t, psi, 1), t)
    turned = abs(rate) * float(t[-1] - t[0])
    straight = float(np.max(np.abs(psi - line))) <= STEADY_ROTATION * turned
    osc = abs(rate) > rate_min and rate_var <= STEADY_ROTATION and straight
    period = float(2 * np.pi / abs(rate)) if osc else float("inf")
    return Rotation(bool(osc), rate, period, r_mean, r_var, rate_var)
