"""Compiling the kernels ahead of time: :func:`warm_up`, and whether it is needed.

numba compiles an entry point the first time a process needs it and keeps the result in
its disk cache; :func:`warm_up` compiles the integrator's entry points into that cache and
builds the ahead-of-time library (:mod:`twistkit.solve.kernels._native`), so that the first
simulation does not pay for it.  :func:`serial_ready` says whether a small serial run
finds its compiled code already (the cold-start decision of
:mod:`twistkit.solve.kernels.coldstart` and the split warm-up use it).  Nothing here
imports numba at import time.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from twistkit.progress import ProgressArg, check_progress, report
from twistkit.solve.kernels import parts
from twistkit.solve.kernels._cache import numba_cache_dirs
from twistkit.solve.kernels._native import library_path, sources_mtime
from twistkit.solve.kernels.policy import prepare_threads

__all__ = ["warm_up", "serial_ready"]

#: The serial entry points a small run uses, by numba's cache-file prefix.
_ENTRIES = ("_dop853.advance-", "_dop853.advance_lean-")


def _numba_cache_dirs() -> list[Path]:
    """Where numba keeps the cache of the kernels
    (:func:`~twistkit.solve.kernels._cache.numba_cache_dirs`)."""
    return numba_cache_dirs(Path(__file__).resolve().parent)


def serial_ready() -> bool:
    """Whether a small serial run finds its compiled code: the native library of the
    current sources, or numba's index of both serial entry points, newer than the sources.

    A stale or foreign cache can still make numba compile; that only costs the time the
    cold-start path tries to save, never a wrong result.

    Examples
    --------
    >>> isinstance(serial_ready(), bool)
    True
    """
    if os.environ.get("TWISTKIT_NATIVE", "1") != "0" and library_path() is not None:
        return True
    newest = sources_mtime()
    for d in _numba_cache_dirs():
        try:
            names = os.listdir(d)
        except OSError:
            continue
        ok = True
        for prefix in _ENTRIES:
            hits = [f for f in names if f.startswith(prefix) and f.endswith(".nbi")]
            if not any((d / f).stat().st_mtime >= newest for f in hits):
                ok = False
        if ok:
            return True
    return False


def warm_up(parallel: bool | None = None, native: bool = True,
            split: bool = False, progress: ProgressArg = None) -> dict[str, float]:
    """Compile the integrator's entry points into numba's disk cache, and the native library.

    A fresh checkout compiles them on its first run (about ten seconds); running this once
    after installing (``python -m twistkit.solve.kernels.warmup``) moves that cost out of
    the first simulation.  ``parallel``: also the threaded variants (default: when numba
    has more than one thread).  ``native``: also build the ahead-of-time library of the
    serial integrator (:mod:`twistkit.solve.kernels._native`), which later processes load
    with ctypes instead of starting numba.

    ``split``: when the serial integrator is not in the cache yet (:func:`serial_ready`),
    use a second process (:mod:`twistkit.solve.kernels.parts`): the two halves of the
    serial kernels are compiled at once, one here and one there (``parts`` in the result),
    and then the threaded variants there while the serial ones and the library are made
    here (``threaded``: the time then waited for them).

    ``progress`` receives ``(done, total)`` steps finished (the serial kernels, the
    library, the threaded kernels), with the step now running for a
    :class:`~twistkit.progress.ProgressLike` object (:func:`twistkit.progress.report`).

    Returns
    -------
    dict
        Seconds spent per step (near zero when already warm), and ``native`` when the
        library was built or found.

    Examples
    --------
    >>> times = warm_up(parallel=False, native=False)
    >>> sorted(times)
    ['advance', 'advance_lean']
    """
    if parallel is None:
        prepare_threads()  # numba.get_num_threads() starts the threading layer
        import numba

        threaded = numba.get_num_threads() > 1
    else:
        threaded = bool(parallel)
    progress = check_progress(progress)
    total = 1 + int(native) + int(threaded)
    report(progress, 0, total, "serial kernels")
    out: dict[str, float] = {}
    other = None
    if split and not serial_ready():
        t0 = time.perf_counter()
        half = parts.start(parts.PARTS[1])
        parts.compile_part(parts.PARTS[0])
        parts.finish(half)
        out["parts"] = time.perf_counter() - t0
        if threaded:
            other = parts.start("threaded")
    out.update(parts.compile_entries(False))
    done = 1
    if native:
        from twistkit.solve.kernels._native import build

        report(progress, done, total, "native library")
        t0 = time.perf_counter()
        if build() is not None:
            out["native"] = time.perf_counter() - t0
        done += 1
    if threaded:
        report(progress, done, total, "threaded kernels")
        if other is not None:
            out["threaded"] = parts.finish(other)
        out.update(parts.compile_entries(True))
    report(progress, total, total, "ready")
    return out
