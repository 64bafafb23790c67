"""The first run on an empty cache: run on the reference path, compile in the background.

numba compiles the integrator the first time a process needs it and keeps the result in its
disk cache.  On a fresh checkout that first compile (the serial integrator with its inlined
right-hand side, and the ahead-of-time library of :mod:`twistkit.solve.kernels._native`)
takes many seconds, while a small run itself takes a fraction of a second.  ``twistkit
simulate`` therefore does not wait for it when

* the user chose neither ``--method`` nor ``--backend``,
* the run is small (:func:`small_enough`: fewer than
  :data:`~twistkit.solve.kernels.policy.PARALLEL_MIN_N` unknowns and ``n t_end`` at most
  :data:`MAX_WORK`, where SciPy's DOP853 on the NumPy right-hand side finishes in less
  time than the compile),
* and the compiled code for such a run is not in the cache
  (:func:`~twistkit.solve.kernels.build.serial_ready`).

Such a run uses SciPy's ``DOP853`` with the ``numpy`` backend (the reference
implementation, the same scheme and step control: its results agree with the compiled
integrator's within the integration tolerance, not bit for bit).  It reports that it did,
and it starts one detached low-priority process (:func:`start_background_warmup`,
``python -m twistkit.solve.kernels.warmup --background``) that compiles the serial
integrator and builds the native library, as ``twistkit warmup --serial-only`` does.  The
next run finds the cache warm and is compiled end to end.

``TWISTKIT_COLD_START=compile`` switches this off: every run compiles what it needs (the
behaviour of the API, :func:`twistkit.simulate`, which never falls back).
:func:`plan_cold_start` makes the decision for one run and returns a :class:`ColdStart`
(what the run uses instead, what to report) or ``None``.  Nothing here imports numba.

Examples
--------
>>> small_enough(1000, 1000.0)
True
>>> small_enough(100_000, 10.0)
False
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from twistkit.solve.kernels import build
from twistkit.solve.kernels._native import cache_dirs, library_name
from twistkit.solve.kernels.build import serial_ready
from twistkit.solve.kernels.policy import PARALLEL_MIN_N

if TYPE_CHECKING:
    from twistkit.models.spec import ModelSpec
    from twistkit.params import RunSettings

__all__ = ["ENV", "MAX_WORK", "mode", "small_enough", "serial_ready", "warmup_running",
           "background_state", "start_background_warmup", "run_background",
           "wait_for_warmup", "LOCK_NAME", "ColdStart", "plan_cold_start"]

#: Environment variable choosing the behaviour: ``background`` (default) or ``compile``.
ENV = "TWISTKIT_COLD_START"
#: Largest ``n * t_end`` run on the reference path while the cache is cold: up to it the
#: reference path (the default ``twistkit simulate`` is 1e6) finishes well before the
#: compile would.
MAX_WORK = 4.0e6
#: Lock file held by the background warm-up (in the first writable cache folder).
LOCK_NAME = "twistkit_warmup.lock"


def mode() -> str:
    """``"background"`` or ``"compile"``, from :data:`ENV` (anything else counts as the
    default, ``background``)."""
    return "compile" if os.environ.get(ENV, "").strip().lower() == "compile" else "background"


def small_enough(n: int, t_end: float) -> bool:
    """Whether a run of ``n`` unknowns to ``t_end`` is cheaper on the reference path than
    compiling (serial size and ``n t_end <= MAX_WORK``)."""
    return n < PARALLEL_MIN_N and n * float(t_end) <= MAX_WORK


def _lock_path() -> Path | None:
    """The lock file's path: in the first writable folder of the native library's cache
    folders (``NUMBA_CACHE_DIR`` when set); ``None`` if there is none."""
    for d in cache_dirs():
        try:
            d.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if os.access(d, os.W_OK):
            return d / LOCK_NAME
    return None


def _marker(lock: Path) -> Path:
    """The file that records a failed background warm-up of the current sources."""
    return lock.with_name(library_name().replace(".so", ".warmup-failed"))


def _try_lock(path: Path) -> IO[Any] | None:
    """The lock file opened and locked (exclusive, non-blocking), or ``None`` if held."""
    import fcntl

    fh = open(path, "a")  # noqa: SIM115 - kept open while the lock is held
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.close()
        return None
    return fh


def warmup_running(cache_dir: str | Path | None = None) -> bool:
    """Whether a background warm-up holds the lock now (the lock of this process's cache
    folders, or the one in ``cache_dir``, a ``NUMBA_CACHE_DIR`` of another process)."""
    if os.name != "posix":
        return False
    path = _lock_path() if cache_dir is None else Path(cache_dir) / LOCK_NAME
    if path is None or not path.parent.is_dir():
        return False
    fh = _try_lock(path)
    if fh is None:
        return True
    fh.close()
    return False


def wait_for_warmup() -> bool:
    """Block until a running background warm-up has finished; whether there was one.

    ``twistkit warmup`` calls it first, so that it does not compile the same kernels at the
    same time as the warm-up that a first ``twistkit simulate`` started.
    """
    if not warmup_running():
        return False
    path = _lock_path()
    if path is None:  # pragma: no cover - warmup_running() found the lock
        return False
    import fcntl

    with open(path, "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)  # released when the warm-up exits
        fcntl.flock(fh, fcntl.LOCK_UN)
    return True


def background_state() -> str:
    """What a background warm-up can do here: ``"start"`` (none running, one can be
    started), ``"running"``, ``"failed"`` (an earlier one failed for the current sources:
    runs compile in the foreground, where the error shows) or ``"unavailable"`` (not POSIX,
    or no writable cache folder)."""
    if os.name != "posix":
        return "unavailable"
    lock = _lock_path()
    if lock is None:
        return "unavailable"
    if _marker(lock).exists():
        return "failed"
    return "running" if warmup_running() else "start"


def start_background_warmup() -> int | None:
    """Start the detached warm-up process if :func:`background_state` is ``"start"``; its
    pid, or ``None``.

    The child runs in its own session (a Ctrl-C of the terminal does not stop it), with
    stdin/stdout/stderr closed, at a lower priority, and exits at once if another warm-up
    holds the lock.
    """
    if background_state() != "start":
        return None
    try:
        proc = subprocess.Popen(
            [sys.executable, "-m", "twistkit.solve.kernels.warmup", "--background"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            start_new_session=True, close_fds=True)
    except OSError:
        return None
    return proc.pid


def run_background() -> int:
    """The background warm-up itself: take the lock, compile the serial kernels and the
    native library, release.  Exit status 0 also when another warm-up held the lock; on a
    failure, 1 and a marker file with the error (:func:`background_state` then says
    ``"failed"`` until the sources change)."""
    path = _lock_path()
    if path is None:
        return 0
    fh = _try_lock(path)
    if fh is None:
        return 0
    try:
        try:
            os.nice(10)
        except OSError:  # pragma: no cover
            pass
        build.warm_up(parallel=False, native=True, split=True)
    except Exception as exc:  # recorded, so that later runs stop starting warm-ups
        try:
            _marker(path).write_text(f"{type(exc).__name__}: {exc}\n")
        except OSError:
            pass
        return 1
    finally:
        fh.close()
    return 0


@dataclass(frozen=True)
class ColdStart:
    """A run that takes the reference path because the numba cache is cold.

    Attributes
    ----------
    background_warmup_pid : int or None
        The warm-up process this run started; ``None`` when one started earlier is running.
    method, backend : str
        What the run uses instead of the compiled integrator: SciPy's ``DOP853`` on the
        ``numpy`` right-hand side.

    Examples
    --------
    >>> cold = ColdStart(background_warmup_pid=None)
    >>> cold.report()["used"], cold.report()["switch_off"]
    ({'method': 'DOP853', 'backend': 'numpy'}, 'TWISTKIT_COLD_START=compile')
    >>> "a background warm-up started earlier compiles them" in cold.note()
    True
    """

    background_warmup_pid: int | None
    method: str = "DOP853"
    backend: str = "numpy"

    def apply(self, settings: RunSettings, model: ModelSpec) -> tuple[RunSettings, ModelSpec]:
        """``settings`` and ``model`` with the reference method and backend."""
        return settings.replace(method=self.method), dataclasses.replace(model,
                                                                         backend=self.backend)

    def report(self) -> dict[str, Any]:
        """What the run's JSON reports about it (``cold_start``)."""
        return {"reason": "the numba cache has no compiled integrator yet",
                "used": {"method": self.method, "backend": self.backend},
                "background_warmup_pid": self.background_warmup_pid,
                "switch_off": f"{ENV}=compile"}

    def note(self) -> str:
        """The one line the run prints on stderr about it."""
        pid = self.background_warmup_pid
        where = (f"compiling them in the background (pid {pid}, once, about 15 s)"
                 if pid is not None else "a background warm-up started earlier compiles them")
        return ("twistkit: the compiled kernels are not in the cache yet; this run uses "
                f"SciPy's DOP853 on the NumPy rhs (same scheme, results within the tolerance), "
                f"{where}. {ENV}=compile compiles now instead.")


def plan_cold_start(n: int, t_end: float, model: ModelSpec, *, method: str | None = None,
                    backend: str | None = None) -> ColdStart | None:
    """Whether a run of ``n`` unknowns to ``t_end`` takes the reference path because the
    numba cache is cold; if so, the :class:`ColdStart` (a background warm-up started).

    Only when the caller chose neither ``method`` nor ``backend``, the default method is the
    compiled DOP853, the run is an ODE run (``model`` without noise or delay), it is small
    (:func:`small_enough`), :data:`ENV` is not ``compile``, the compiled integrator is not
    in the cache and a background warm-up runs or can be started (otherwise nothing would
    warm the cache, and the run compiles now, as a warm-up would).

    Parameters
    ----------
    n : int
        Unknowns of the run.
    t_end : float
        Its final time.
    model : ModelSpec
        Its model (noise and delay choose other integrators).
    method, backend : str, optional
        The method and backend the caller chose; either one means no fallback.

    Returns
    -------
    ColdStart or None
        What the run uses and reports instead, or ``None``: run as asked.

    Examples
    --------
    >>> from twistkit.models.spec import ModelSpec
    >>> plan_cold_start(1000, 100.0, ModelSpec(), method="DOP853") is None
    True
    """
    from twistkit.registry import default_method

    if method is not None or backend is not None:
        return None
    if default_method() != "dop853-numba":
        return None
    pert = model.perturbations
    if pert is not None and (pert.noise > 0 or pert.delay > 0):
        return None
    if mode() != "background" or not small_enough(n, t_end):
        return None
    if serial_ready():
        return None
    state = background_state()
    if state not in ("start", "running"):
        return None
    pid = start_background_warmup() if state == "start" else None
    if state == "start" and pid is None:
        return None  # the warm-up could not be started
    return ColdStart(background_warmup_pid=pid)
