"""numba's on-disk cache of the compiled kernels: where it lives, and stale entries dropped.

numba keys a cached function on the source file that defines it (its modification time and
size), not on the files of the functions it calls or the module constants it freezes.  The
integrator in ``_dop853.py`` is compiled with the right-hand side of ``_numba.py`` inlined,
and both freeze the constants of ``_layout.py``: after an edit of ``_numba.py`` (or a
``git pull`` that changes it), numba would load the old integrator with the old right-hand
side inside, silently.  :func:`drop_stale_indexes`, called by each such module when it is
imported, removes the cache indexes (``*.nbi``) of that module that are older than any file
it depends on, so numba compiles them again.  This module imports no numba.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable
from pathlib import Path

__all__ = ["numba_cache_dirs", "drop_stale_indexes"]


def numba_cache_dirs(folder: Path) -> list[Path]:
    """Where numba keeps the cache of the modules in ``folder``: ``NUMBA_CACHE_DIR`` alone
    when set, else ``__pycache__`` in ``folder`` or, where that is not writable, the
    user-wide cache; the last two in numba's per-folder subdirectory
    ``<name>_<sha1 of the folder>`` (``numba.core.caching``'s locators).

    Examples
    --------
    >>> from pathlib import Path
    >>> len(numba_cache_dirs(Path(__file__).parent)) in (1, 2)
    True
    """
    here = Path(folder).resolve()
    sub = here.name + "_" + hashlib.sha1(str(here).encode()).hexdigest()
    env = os.environ.get("NUMBA_CACHE_DIR")
    if env:
        return [Path(env) / sub]
    user = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "numba" / sub
    return [here / "__pycache__", user]


def drop_stale_indexes(module_file: str | Path, depends_on: Iterable[str | Path]) -> int:
    """Remove numba's cache indexes of the module ``module_file`` that are older than any of
    the files ``depends_on`` (paths relative to the module's folder); their number.

    Errors (a read-only folder, a file removed meanwhile by another process) are ignored:
    numba then loads or compiles as it would have.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> drop_stale_indexes(Path(tempfile.gettempdir()) / "nothing.py", [])
    0
    """
    src = Path(module_file).resolve()
    try:
        newest = max([(src.parent / d).stat().st_mtime for d in depends_on] or [0.0])
    except OSError:
        return 0
    prefix = src.stem + "."
    dropped = 0
    for d in numba_cache_dirs(src.parent):
        try:
            names = os.listdir(d)
        except OSError:
            continue
        for name in names:
            if name.startswith(prefix) and name.endswith(".nbi"):
                path = d / name
                try:
                    if path.stat().st_mtime < newest:
                        path.unlink()
                        dropped += 1
                except OSError:
                    continue
    return dropped
