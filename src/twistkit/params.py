"""Validated model parameters (:class:`Params`) and run settings (:class:`RunSettings`).

The symbols follow the paper (section 1): ``n`` oscillators, a ``q``-twisted target,
neighbourhood size ``kappa`` (``kappa = 1/2`` is the complete graph), phase lag ``sigma``,
natural frequency ``omega`` and the feedback gains ``b1`` (linear) and ``b3`` (cubic) of
eq. (1).  The default ``omega`` is eq. (26),
``omega = -sin(2 pi q kappa) sin(sigma) / (pi q)``, which makes the rotation speed of the
continuum-limit twisted solution, eq. (8), vanish.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

# modules, not names: the names stay importable from their own modules only
from twistkit import errors, expressions, guards, registry

__all__ = ["Params", "RunSettings", "TARGETS", "default_omega"]


#: Choices of the target's rotation speed (see :class:`Params`).
TARGETS = ("network", "continuum")


def default_omega(q: int, kappa: float, sigma: float) -> float:
    r"""Natural frequency $\omega = -\sin(2\pi q\kappa)\sin\sigma/(\pi q)$ (eq. (26) of the paper).

    With it the CL twisted solution rotates with $\Omega = 0$ (eq. (8) of the paper).

    Parameters
    ----------
    q : int
        Twist of the target.
    kappa : float
        Neighbourhood size.
    sigma : float
        Phase lag.

    Returns
    -------
    float
        The natural frequency ``omega``.

    Examples
    --------
    >>> default_omega(1, 0.25, 0.0)
    -0.0
    >>> round(default_omega(1, 0.25, math.pi / 2), 6)   # -1/pi
    -0.31831
    """
    return -math.sin(2.0 * math.pi * q * kappa) * math.sin(sigma) / (math.pi * q)


@dataclass(frozen=True)
class Params:
    r"""Model parameters of the Kuramoto model with feedback and of its continuum limit.

    $$\dot u_k = \omega + \frac1n \sum_{j} w_{kj} \sin(u_j - u_k + \sigma)
      + b_1 (\hat u_k - u_k) + b_3 (\hat u_k - u_k)^3$$

    Parameters
    ----------
    n : int
        Number of oscillators, ``n >= 3``.  Ignored by the continuum limit, whose resolution
        is its number of modes.
    q : int
        Twist of the target, ``1 <= q < n/2``.
    kappa : float
        Neighbourhood size, ``0 < kappa <= 1/2``; ``kappa = 1/2`` is the complete graph.
    sigma : float
        Phase lag.  The theory assumes ``|sigma| < pi/2``; other finite values are allowed
        with a warning.
    omega : float or None
        Natural frequency; ``None`` selects
        $\omega = -\sin(2\pi q\kappa)\sin\sigma/(\pi q)$ (eq. (26) of the paper).
    b1, b3 : float
        Linear and cubic feedback gains, finite and ``>= 0`` (``0`` is the uncontrolled
        model).
    target : {"network", "continuum"}
        Rotation speed of the KM target orbit (eq. (3) of the paper): ``"network"`` (default) uses
        ``Omega_D^n`` of the actual graph, so the target is an exact solution; ``"continuum"``
        uses the CL's ``Omega`` of eq. (8) of the paper (zero with the default ``omega``), which is
        what the paper's simulations appear to have used (errata page, entry E4).

    Raises
    ------
    ParameterError
        If a value is malformed or out of range.

    Examples
    --------
    >>> p = Params(n=1000, q=2, kappa=0.4, sigma=0.0, b1=0.55, b3=0.5)
    >>> p.q, p.omega
    (2, 0.0)
    >>> p.replace(b1=0.6).b1
    0.6
    >>> Params(kappa=0.7)
    Traceback (most recent call last):
    ...
    twistkit.errors.ParameterError: kappa = 0.7 is out of range; allowed: 0 < kappa <= 1/2
    """

    n: int = 1000
    q: int = 1
    kappa: float = 0.4
    sigma: float = 0.0
    omega: float = None  # type: ignore[assignment]  # None: eq. (26), set in __post_init__
    b1: float = 0.0
    b3: float = 0.0
    target: str = "network"

    def __post_init__(self) -> None:
        n = expressions.as_int(self.n, "n", "an integer n >= 3")
        if n < 3:
            raise errors.ParameterError("n", self.n, "an integer n >= 3")
        q = expressions.as_int(self.q, "q", "an integer 1 <= q < n/2")
        if q < 1 or 2 * q >= n:
            raise errors.ParameterError("q", self.q, f"an integer 1 <= q < n/2 (n = {n})")
        kappa = expressions.as_float(self.kappa, "kappa")
        if not (0.0 < kappa <= 0.5):
            raise errors.ParameterError("kappa", self.kappa, "0 < kappa <= 1/2")
        sigma = expressions.as_float(self.sigma, "sigma")
        if abs(sigma) >= math.pi / 2:
            warnings.warn(
                f"sigma = {sigma:g} is outside (-pi/2, pi/2), where the paper's theory holds",
                RuntimeWarning,
                stacklevel=3,
            )
        b1 = expressions.as_float(self.b1, "b1")
        if b1 < 0:
            raise errors.ParameterError("b1", self.b1, "a finite number b1 >= 0")
        b3 = expressions.as_float(self.b3, "b3")
        if b3 < 0:
            raise errors.ParameterError("b3", self.b3, "a finite number b3 >= 0")
        if self.target not in TARGETS:
            raise errors.ParameterError("target", self.target, " or ".join(TARGETS), "unknown")
        omega = default_omega(q, kappa, sigma) if self.omega is None else expressions.as_float(
            self.omega, "omega"
        )
        for k, v in dict(n=n, q=q, kappa=kappa, sigma=sigma, omega=omega, b1=b1, b3=b3).items():
            object.__setattr__(self, k, v)

    def replace(self, **changes: Any) -> Params:
        """Return a copy with some fields changed (``omega`` is re-derived unless given)."""
        if "omega" not in changes and any(k in changes for k in ("q", "kappa", "sigma")):
            if self.omega == default_omega(self.q, self.kappa, self.sigma):
                changes["omega"] = None
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Plain ``dict`` of the fields (all resolved, JSON-serialisable)."""
        return asdict(self)

    @property
    def Omega(self) -> float:  # noqa: N802 - the paper's symbol
        """Rotation speed of the CL twisted solution, eq. (8)."""
        return self.omega + math.sin(2 * math.pi * self.q * self.kappa) * math.sin(
            self.sigma
        ) / (math.pi * self.q)


@dataclass(frozen=True)
class RunSettings:
    """Integration settings shared by the KM and CL simulators.

    Parameters
    ----------
    t_end : float
        Final time, ``> 0``.
    save_every : float
        Output interval, ``0 < save_every <= t_end``; outputs are at ``0, save_every, ...``
        and always include ``t_end``.
    save_from : float
        Keep only the outputs at ``t = 0`` and at ``t >= save_from`` of that grid
        (``0 <= save_from <= t_end``; default 0: all of them).  The integration is the same
        (the steps do not depend on the outputs), so the kept outputs and the final state
        have the same bits; a run that needs only its end (a bifurcation point) skips the
        dense output of the steps before ``save_from``.  Estimators over time see only the
        kept outputs (``rms_deviation`` averages those in ``[t_end/2, t_end]``).  Not with
        noise or delay.
    rtol, atol : float
        Relative and absolute tolerances of the integrator, ``> 0`` (``rtol >=``
        :data:`twistkit.guards.MIN_RTOL`, what double precision can honour).  The state
        integrated is the deviation from the target orbit, so ``atol`` bounds the resolvable
        deviation; the defaults resolve deviations of ``1e-10``.
    seed : int
        Seed of the paper's random initial condition, ``>= 0``.
    method : str
        Integrator name, a key of :data:`twistkit.solve.integrate.METHODS`.  Default: the compiled
        DOP853 ``"dop853-numba"`` when numba is installed (validated against SciPy's in the
        tests: same step counts within 3%, trajectories within the tolerances), else SciPy's
        ``"DOP853"``, the reference.
    max_step : float
        Largest step the integrator may take (``inf`` for no limit).
    max_steps : int, optional
        Most steps one integration may take (default
        :data:`twistkit.guards.DEFAULT_MAX_STEPS`); a run that needs more stops with status
        ``max_steps`` instead of running without bound.  A
        request needing more than ``max_steps`` steps by ``max_step`` alone
        (``t_end / max_step``) is refused at once.

    Raises
    ------
    ParameterError
        If a value is malformed or out of range.

    Examples
    --------
    >>> s = RunSettings(t_end=200, save_every=10, seed=3)
    >>> s.t_end, s.rtol, s.seed
    (200.0, 1e-10, 3)
    """

    t_end: float = 1000.0
    save_every: float = 1.0
    rtol: float = 1e-10
    atol: float = 1e-12
    seed: int = 0
    method: str = field(default_factory=lambda: registry.default_method())
    max_step: float = math.inf
    max_steps: int | None = None
    save_from: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        t_end = expressions.as_float(self.t_end, "t_end")
        if t_end <= 0:
            raise errors.ParameterError("t_end", self.t_end, "a finite number t_end > 0")
        save_every = expressions.as_float(self.save_every, "save_every")
        if not (0 < save_every <= t_end):
            raise errors.ParameterError(
                "save_every", self.save_every, f"0 < save_every <= t_end (t_end = {t_end:g})"
            )
        if t_end / save_every > 5e7:
            raise errors.ParameterError("save_every", self.save_every, "at most 5e7 output times")
        for name in ("rtol", "atol"):
            val = expressions.as_float(getattr(self, name), name)
            if not (0 < val < 1):
                raise errors.ParameterError(name, getattr(self, name), f"0 < {name} < 1")
            object.__setattr__(self, name, val)
        guards.check_rtol(self.rtol)
        seed = expressions.as_int(self.seed, "seed", "an integer seed >= 0")
        if seed < 0:
            raise errors.ParameterError("seed", self.seed, "an integer seed >= 0")
        max_step = math.inf if self.max_step in (None, math.inf) else expressions.as_float(
            self.max_step, "max_step"
        )
        if not max_step > 0:
            raise errors.ParameterError("max_step", self.max_step, "max_step > 0")
        max_steps = None
        if self.max_steps is not None:
            max_steps = expressions.as_int(self.max_steps, "max_steps", "an integer max_steps >= 1")
            if max_steps < 1:
                raise errors.ParameterError("max_steps", self.max_steps,
                                            "an integer max_steps >= 1")
        limit = guards.DEFAULT_MAX_STEPS if max_steps is None else max_steps
        if t_end / max_step > limit:
            raise errors.ParameterError(
                "max_step", self.max_step, f"max_step >= t_end / max_steps = {t_end / limit:.3g}"
                f" (t_end = {t_end:g} needs {t_end / max_step:.3g} steps; max_steps = {limit})",
                "too small for the step limit",
            )
        save_from = expressions.as_float(self.save_from, "save_from")
        if not (0 <= save_from <= t_end):
            raise errors.ParameterError("save_from", self.save_from,
                                 f"0 <= save_from <= t_end (t_end = {t_end:g})")
        object.__setattr__(self, "save_from", save_from)
        object.__setattr__(self, "max_steps", max_steps)
        object.__setattr__(self, "method", registry.check_method(self.method))
        object.__setattr__(self, "t_end", t_end)
        object.__setattr__(self, "save_every", save_every)
        object.__setattr__(self, "seed", seed)
        object.__setattr__(self, "max_step", max_step)

    @property
    def step_limit(self) -> int:
        """``max_steps``, or :data:`twistkit.guards.DEFAULT_MAX_STEPS` when not given."""
        return guards.DEFAULT_MAX_STEPS if self.max_steps is None else int(self.max_steps)

    def t_eval(self):
        """Output times ``0, save_every, 2 save_every, ...`` and ``t_end`` (with
        ``save_from > 0``: ``0`` and those ``>= save_from``).

        Examples
        --------
        >>> RunSettings(t_end=10, save_every=2).t_eval().tolist()
        [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]
        >>> RunSettings(t_end=10, save_every=2, save_from=5).t_eval().tolist()
        [0.0, 6.0, 8.0, 10.0]
        """
        import numpy as np

        m = int(math.floor(self.t_end / self.save_every * (1 + 1e-12)))
        t = np.arange(m + 1, dtype=float) * self.save_every
        if self.t_end - t[-1] > 1e-9 * self.t_end:
            t = np.append(t, self.t_end)
        else:
            t[-1] = self.t_end
        if self.save_from > 0:
            t = np.concatenate([t[:1], t[1:][t[1:] >= self.save_from]])
        return t

    def replace(self, **changes: Any) -> RunSettings:
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        d = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "extra"}
        if math.isinf(d["max_step"]):
            d["max_step"] = "inf"
        if d["max_steps"] is None:  # the default: configurations of older stores unchanged
            del d["max_steps"]
        if d["save_from"] == 0.0:  # likewise
            del d["save_from"]
        d.update(self.extra)
        return d
