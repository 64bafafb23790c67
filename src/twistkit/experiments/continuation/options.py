"""Validated options of :func:`twistkit.experiments.continuation.continuation`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from twistkit.errors import ParameterError

__all__ = ["ContinuationOptions", "PARAMETERS"]

#: Parameters a branch can be continued in (``kappa`` only for the CL).
PARAMETERS = ("b1", "b3", "sigma", "kappa")


def _finite(name: str, value, allowed: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, allowed, "not a number") from None
    if not math.isfinite(x):
        raise ParameterError(name, value, allowed, "not finite")
    return x


@dataclass(frozen=True)
class ContinuationOptions:
    """Options of pseudo-arclength continuation (validated on construction).

    Parameters
    ----------
    param : {"b1", "b3", "sigma", "kappa"}
        Continuation parameter.
    start, stop : float
        Range of the parameter; ``start`` is where the twisted branch starts.
    ds : float
        Initial arclength step, ``> 0`` (in the norm ``|dv|_rms^2 + dc^2 + dp^2``).
    ds_min, ds_max : float
        Bounds of the adapted step, ``0 < ds_min <= ds <= ds_max``.
    max_steps : int
        Largest number of steps per branch, ``>= 1``.
    r_max : float
        A bifurcating branch ends when the mode-q amplitude ``r`` exceeds this, ``> 0``.
    newton_tol : float
        Newton stops when the residual's max-norm is below this, ``0 < newton_tol < 1``.
    newton_maxiter : int
        Newton iterations per point, ``>= 2``.
    at : tuple of float
        User points (AUTO's UZR): every branch is solved exactly at these parameter values;
        each must lie in the closed range ``[min(start, stop), max(start, stop)]``.
    amplitude0 : float
        Amplitude ``r`` of the first point of a bifurcating branch (branch switching),
        ``> 0``.
    locate_tol : float
        Tolerance in the parameter of located events, ``> 0``.
    switch : bool
        Switch onto the branch bifurcating at the twisted state's first instability.
    secondary : bool
        At the first branch point of the switched branch, switch again and trace the
        secondary branch (Keller's perpendicular switch).  Experimental, off by default:
        see ``docs/continuation.md`` (the secondary instability of the modulated branch
        interacts with the broken translation symmetry of the grid / ring).
    lattice : {"node", "midpoint", "both"}
        The representative of a modulated state (sigma = 0) on a discrete ring or grid:
        odd about a node (default) or about the midpoint between two nodes.  The two are
        distinct families there, pinned oppositely by the lattice (one can be unstable
        where the other is stable; see ``docs/continuation.md``, *Two lattice families*);
        ``"both"`` follows the node family as branch 1 (kind ``"modulated"``) and the
        midpoint family as branch 2 (kind ``"modulated-midpoint"``).  For rotating waves
        (sigma != 0) the choice only fixes the phase of the profile, and ``"both"``
        follows one.
    blas_threads : int or None
        BLAS threads during the run (``threadpoolctl``), default 1: the dense LU and
        eigenvalue problems here are small (N <= a few thousand), and multi-threaded BLAS
        on them was measured 80x slower on a loaded 2-core machine; ``None`` leaves BLAS
        alone.

    Examples
    --------
    >>> ContinuationOptions(param="b1", start=0.6, stop=0.3).ds
    0.01
    """

    param: str = "b1"
    start: float = 0.6
    stop: float = 0.3
    ds: float = 0.01
    ds_min: float = 1e-5
    ds_max: float = 0.05
    max_steps: int = 400
    r_max: float = 1.5
    newton_tol: float = 1e-10
    newton_maxiter: int = 12
    at: tuple[float, ...] = field(default_factory=tuple)
    amplitude0: float = 0.02
    locate_tol: float = 1e-8
    switch: bool = True
    secondary: bool = False
    lattice: str = "node"
    blas_threads: int | None = 1

    def __post_init__(self) -> None:
        if self.param not in PARAMETERS:
            raise ParameterError("param", self.param, "one of " + ", ".join(PARAMETERS),
                                 "unknown")
        start = _finite("start", self.start, "a finite number")
        stop = _finite("stop", self.stop, f"a finite number != start ({start:g})")
        if stop == start:
            raise ParameterError("stop", self.stop, f"a finite number != start ({start:g})",
                                 "equal to start")
        lo_allowed = {"b1": 0.0, "b3": 0.0}
        if self.param in lo_allowed and min(start, stop) < 0:
            bad = ("start", start) if start < 0 else ("stop", stop)
            raise ParameterError(bad[0], bad[1], f"a value of {self.param} >= 0")
        if self.param == "kappa" and not (0 < min(start, stop) and max(start, stop) <= 0.5):
            raise ParameterError("stop", stop, "values of kappa in (0, 1/2]")
        if self.param == "sigma" and max(abs(start), abs(stop)) >= math.pi / 2:
            raise ParameterError("stop", stop, "values of sigma in (-pi/2, pi/2)")
        ds = _finite("ds", self.ds, "ds > 0")
        if ds <= 0:
            raise ParameterError("ds", self.ds, "ds > 0")
        ds_min = _finite("ds_min", self.ds_min, f"0 < ds_min <= ds ({ds:g})")
        if not 0 < ds_min <= ds:
            raise ParameterError("ds_min", self.ds_min, f"0 < ds_min <= ds ({ds:g})")
        ds_max = _finite("ds_max", self.ds_max, f"ds_max >= ds ({ds:g})")
        if ds_max < ds:
            raise ParameterError("ds_max", self.ds_max, f"ds_max >= ds ({ds:g})")
        if isinstance(self.max_steps, bool) or not isinstance(self.max_steps, int) \
                or self.max_steps < 1:
            raise ParameterError("max_steps", self.max_steps, "an integer max_steps >= 1")
        r_max = _finite("r_max", self.r_max, "r_max > 0")
        if r_max <= 0:
            raise ParameterError("r_max", self.r_max, "r_max > 0")
        tol = _finite("newton_tol", self.newton_tol, "0 < newton_tol < 1")
        if not 0 < tol < 1:
            raise ParameterError("newton_tol", self.newton_tol, "0 < newton_tol < 1")
        if isinstance(self.newton_maxiter, bool) or not isinstance(self.newton_maxiter, int) \
                or self.newton_maxiter < 2:
            raise ParameterError("newton_maxiter", self.newton_maxiter, "an integer >= 2")
        a0 = _finite("amplitude0", self.amplitude0, "0 < amplitude0 < r_max")
        if not 0 < a0 < r_max:
            raise ParameterError("amplitude0", self.amplitude0, f"0 < amplitude0 < r_max "
                                 f"({r_max:g})")
        lt = _finite("locate_tol", self.locate_tol, "locate_tol > 0")
        if lt <= 0:
            raise ParameterError("locate_tol", self.locate_tol, "locate_tol > 0")
        if self.lattice not in ("node", "midpoint", "both"):
            raise ParameterError("lattice", self.lattice, "node, midpoint or both")
        bt = self.blas_threads
        if bt is not None and (isinstance(bt, bool) or not isinstance(bt, int) or bt < 1):
            raise ParameterError("blas_threads", bt, "an integer >= 1 or None")
        lo, hi = min(start, stop), max(start, stop)
        at = tuple(_finite("at", a, f"values in [{lo:g}, {hi:g}]") for a in self.at)
        for a in at:
            if not lo <= a <= hi:
                raise ParameterError("at", a, f"values in [{lo:g}, {hi:g}]")
        for k, v in dict(start=start, stop=stop, ds=ds, ds_min=ds_min, ds_max=ds_max,
                         r_max=r_max, newton_tol=tol, amplitude0=a0, locate_tol=lt,
                         at=tuple(sorted(at))).items():
            object.__setattr__(self, k, v)

    @property
    def bounds(self) -> tuple[float, float]:
        """``(min(start, stop), max(start, stop))``."""
        return min(self.start, self.stop), max(self.start, self.stop)
