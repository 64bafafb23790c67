"""Runaway guards: requests refused before they start, with one :class:`ParameterError` line.

* memory: :func:`require_memory` refuses a request whose estimated size cannot fit
  (:func:`available_memory`, :data:`MEMORY_FRACTION`);
* time: :func:`require_time` refuses a run whose lower bound of time exceeds
  :data:`RUNAWAY_S`, with :data:`MIN_S_PER_OSC_EVAL` the cost model of those bounds;
* precision: :func:`check_phase_range` refuses a target rotating beyond :data:`MAX_PHASE`;
* counts: :data:`DEFAULT_MAX_STEPS` steps per integration, :data:`MAX_WORKERS` workers or
  threads per run.
"""

from __future__ import annotations

from typing import Any

from twistkit.errors import ParameterError

__all__ = [
    "MEMORY_FRACTION",
    "available_memory",
    "format_bytes",
    "require_memory",
    "RUNAWAY_S",
    "MIN_S_PER_OSC_EVAL",
    "MAX_WORKERS",
    "require_time",
    "MAX_PHASE",
    "check_phase_range",
    "DEFAULT_MAX_STEPS",
    "MIN_RTOL",
    "check_rtol",
]

#: Default step limit of one integration (:attr:`twistkit.params.RunSettings.max_steps`);
#: steady-state runs are split into chunks, each its own integration with this limit.
DEFAULT_MAX_STEPS = 1_000_000

#: Smallest relative tolerance an integration may ask for: about 45 ulps of double precision
#: (SciPy's ``solve_ivp`` raises anything below ``100 eps`` to it); below it no step passes.
MIN_RTOL = 1e-14


def check_rtol(rtol: float) -> None:
    """Refuse ``rtol < MIN_RTOL`` (one :class:`ParameterError` line naming ``rtol``).

    Examples
    --------
    >>> check_rtol(1e-8)
    >>> check_rtol(1e-300)  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: rtol = 1e-300 is below double precision: ...
    """
    if rtol < MIN_RTOL:
        raise ParameterError("rtol", rtol, f"rtol >= {MIN_RTOL:g} (double precision cannot "
                             "honour a smaller relative tolerance)", "below double precision")


#: Fraction of the available memory a single request may plan to use.
MEMORY_FRACTION = 0.8


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation: ``MemAvailable`` of ``/proc/meminfo``
    (Linux), else free physical pages (``os.sysconf``); ``None`` if neither is known."""
    import os

    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (OSError, ValueError, AttributeError):
        return None


def format_bytes(nbytes: float) -> str:
    """``1.5 GiB`` style."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(nbytes) < 1024 or unit == "PiB":
            return f"{nbytes:.3g} {unit}"
        nbytes /= 1024
    return f"{nbytes:.3g} PiB"  # pragma: no cover


def require_memory(name: str, value: Any, nbytes: float, what: str,
                   allowed: str | None = None) -> None:
    """Refuse a request whose estimated memory ``nbytes`` cannot fit.

    Raises :class:`ParameterError` naming ``name`` (the size parameter), how much ``what``
    needs and how much memory is available, when ``nbytes`` exceeds
    :data:`MEMORY_FRACTION` of :func:`available_memory`.  Called before allocating, so a huge
    size gives one line instead of a ``MemoryError``.  ``allowed`` (default: a request that
    fits in the memory available) says what is accepted, e.g. the largest size.

    Examples
    --------
    >>> require_memory("n", 10, 80, "the state")  # fits
    >>> require_memory("n", 10**15, 8e15, "the state")  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: n = 1000000000000000 is too large: the state needs about 7.11 PiB ...
    """
    avail = available_memory()
    if avail is None or not nbytes > MEMORY_FRACTION * avail:
        return
    raise ParameterError(
        name, value, allowed or f"a request that fits in memory ({format_bytes(avail)} "
        "available)", f"too large: {what} needs about {format_bytes(nbytes)}",
    )


#: Seconds above which a run's *lower bound* of time makes it refused before it starts
#: (:func:`require_time`): a day.  The bounds are optimistic (typically 10 to 100 times below
#: the real time), so only runs out of all proportion are refused.
RUNAWAY_S = 86400.0
#: A lower bound on the seconds per oscillator and right-hand-side evaluation of any run:
#: 4 ns (the compiled kernels take 6-10 ns per oscillator and evaluation at n = 1000 to 1e7
#: in ``twistkit benchmark``).  The bounds of :func:`require_time` count at least one
#: evaluation per unit time (per step for fixed-step runs) at this cost; DOP853's stability
#: limit on the twisted state's spectrum alone asks for about three per unit time.
MIN_S_PER_OSC_EVAL = 4e-9
#: Most workers (processes of the embedded Dask cluster) or threads a run may ask for on one
#: machine.  They share the cores, so more than a large machine's cores buy nothing, and a
#: worker per point or member of a large grid (each a process or a thread with its own
#: stack) would be a runaway.
MAX_WORKERS = 256


def require_time(name: str, value: Any, least_s: float, what: str, allowed: str) -> None:
    """Refuse a request whose time is at least ``least_s`` seconds, if that exceeds
    :data:`RUNAWAY_S`: one :class:`ParameterError` line naming ``name``, ``allowed`` and
    the bound, before anything runs.

    Examples
    --------
    >>> require_time("dt", 0.01, 3600.0, "1e5 steps", "a larger dt")  # an hour: fine
    >>> require_time("dt", 1e-9, 4e6, "1e12 steps", "a larger dt"
    ...              )  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: dt = 1e-09 is too small: 1e12 steps would take at least 46.3 days ...
    """
    if least_s > RUNAWAY_S:
        raise ParameterError(name, value, allowed,
                             f"out of proportion: {what} would take at least "
                             f"{least_s / 86400:.1f} days (refused above "
                             f"{RUNAWAY_S / 86400:g} day)")


#: Largest phase ``|Omega_D| t`` of a run: the target ``theta + Omega_D t`` and the
#: observables computed from it modulo 2 pi keep about four digits below it (eps * 1e12).
MAX_PHASE = 1e12


def check_phase_range(omega: Any, rotation: float, t_end: float) -> None:
    """Refuse a run whose target rotates too far (``|Omega_D| t_end > MAX_PHASE``) to be
    resolved in double precision; ``omega`` is the value reported (the parameter given).

    Examples
    --------
    >>> check_phase_range(0.1, 0.1, 1000.0)
    >>> check_phase_range(1e308, 1e308, 5.0)  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: omega = 1e+308 is too large for t_end ...
    """
    if not abs(rotation) * t_end <= MAX_PHASE:
        raise ParameterError(
            "omega", omega, f"|Omega_D| t_end <= {MAX_PHASE:.0e} (the rotating target's phase "
            f"resolvable in double precision; Omega_D = {rotation:.3g}, t_end = {t_end:g})",
            "too large for t_end",
        )
