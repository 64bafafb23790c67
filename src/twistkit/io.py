"""Self-describing output: provenance attributes and atomic NetCDF and Zarr writing.

Every file twistkit writes carries ``twistkit_version``, ``git_commit``, ``created``,
``python``, ``numpy``, ``scipy`` and the full parameter set as attributes (nested values as
JSON strings).  Files are written to a temporary name in the destination folder and renamed
into place, so a failed or killed write never leaves a half-written file where a good one
was expected.  A write that fails (a full disk, a file size limit) raises one ``OSError``
naming the destination (``No space left on device: PATH``), and leaves neither the
temporary nor a folder it created (:func:`atomic_path`, :func:`write_netcdf`,
:func:`write_zarr`).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import functools
import io
import json
import os
import platform
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "provenance",
    "git_commit",
    "atomic_path",
    "write_netcdf",
    "write_zarr",
    "open_dataset",
    "json_default",
    "to_json",
    "file_digest",
    "output_path_problem",
    "remove_stale_temporaries",
    "temporary_prefix",
    "write_text_atomic",
]


def _version() -> str:
    from twistkit import __version__

    return __version__


@functools.lru_cache(maxsize=1)
def git_commit() -> str:
    """Commit of the twistkit checkout (``"unknown"`` outside a git work tree)."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
        commit = out.stdout.strip()
        if out.returncode != 0 or not commit:
            return "unknown"
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        ).stdout.strip()
        return commit + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def provenance(**extra: Any) -> dict[str, Any]:
    """Provenance attributes (strings), plus ``extra`` entries (JSON-encoded if nested)."""
    import scipy

    attrs: dict[str, str] = {
        "twistkit_version": _version(),
        "git_commit": git_commit(),
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "command": " ".join(sys.argv) if sys.argv else "",
    }
    for k, v in extra.items():
        attrs[k] = v if isinstance(v, str) else to_json(v)
    return attrs


def json_default(obj: Any) -> Any:
    """``json.dumps`` fallback for NumPy scalars/arrays, complex numbers and paths."""
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, complex):
        return {"re": obj.real, "im": obj.imag}
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "to_dict"):
        return obj.to_dict()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def _clean(obj: Any) -> Any:
    if isinstance(obj, float) and not np.isfinite(obj):
        return None if np.isnan(obj) else ("inf" if obj > 0 else "-inf")
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.generic):
        return _clean(obj.item())
    return obj


def to_json(obj: Any, **kw: Any) -> str:
    """Strict JSON (non-finite floats become ``null`` / ``"inf"``)."""
    return json.dumps(_clean(json.loads(json.dumps(obj, default=json_default))), **kw)


def _file_mode() -> int:
    """Permissions of a new regular file under the current umask (mkstemp uses 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


#: A temporary older than this whose writer is gone is removed by the next write.
STALE_AFTER_S = 60.0


def temporary_prefix(name: str) -> str:
    """``.NAME.PID-``: the prefix of this process's temporaries for ``NAME``."""
    return f".{name}.{os.getpid()}-"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # e.g. another user's process: alive
        return True
    return True


def remove_stale_temporaries(folder: Path, prefix: str, suffix: str,
                             names: list[str] | None = None) -> list[Path]:
    """Remove the temporaries ``PREFIX PID-XXXX SUFFIX`` left by killed writers.

    A temporary is stale when its writer process no longer exists and it is older than
    :data:`STALE_AFTER_S` (the age guard protects writers on other hosts of a shared file
    system, whose process ids mean nothing here); temporaries whose names hold no process id
    are removed after one day.  Files and folders are handled.
    ``names``: the entries of ``folder`` to look at (default: all of them, listed now).
    Returns the removed paths.
    """
    import re
    import shutil
    import time

    removed: list[Path] = []
    pattern = re.compile(re.escape(prefix) + r"(?:(\d+)-)?[^/]*" + re.escape(suffix) + "$")
    if names is None:
        try:
            entries = list(folder.iterdir())
        except OSError:
            return removed
    else:
        entries = [folder / name for name in names if name.startswith(prefix)]
    now = time.time()
    for entry in entries:
        m = pattern.match(entry.name)
        if m is None:
            continue
        try:
            age = now - entry.lstat().st_mtime
        except OSError:
            continue
        pid = m.group(1)
        stale = (age > STALE_AFTER_S and not _alive(int(pid))) if pid else age > 86400
        if not stale:
            continue
        with contextlib.suppress(OSError):
            if entry.is_dir() and not entry.is_symlink():
                shutil.rmtree(entry)
            else:
                entry.unlink()
            removed.append(entry)
    return removed


#: This process's listings of the dot-entries of the folders it writes into, with the
#: (monotonic) time of each listing (:func:`_dot_names`).
_DOT_LISTINGS: dict[str, tuple[float, list[str]]] = {}


def _dot_names(folder: Path) -> list[str]:
    """The names starting with ``.`` in ``folder`` (where temporaries live), listed at most
    every ``STALE_AFTER_S / 2`` seconds per folder and process.

    :func:`atomic_path` looks for stale temporaries of its target at every write; listing
    the whole folder each time would make a sweep store of N points cost O(N^2).  Nothing
    is missed by listing less often: a temporary becomes removable only ``STALE_AFTER_S``
    after it was last written, and the listing is at most half that old, so it is in the
    listing by then.
    """
    import time

    key = str(folder)
    now = time.monotonic()
    hit = _DOT_LISTINGS.get(key)
    if hit is None or now - hit[0] > STALE_AFTER_S / 2:
        try:
            with os.scandir(folder) as it:
                names = [e.name for e in it if e.name.startswith(".")]
        except OSError:
            names = []
        hit = (now, names)
        if len(_DOT_LISTINGS) >= 4096:  # a process writing into very many folders
            _DOT_LISTINGS.clear()
        _DOT_LISTINGS[key] = hit
    return hit[1]


def _missing_folders(folder: Path) -> list[Path]:
    """The folders of ``folder`` and above that do not exist yet, deepest first."""
    missing: list[Path] = []
    while not folder.exists() and folder != folder.parent:
        missing.append(folder)
        folder = folder.parent
    return missing


def _remove_folders(folders: list[Path]) -> None:
    """Remove the (empty) ``folders``, deepest first; a folder that gained entries stays."""
    for folder in folders:
        with contextlib.suppress(OSError):
            folder.rmdir()


def write_error(err: BaseException, path: Path, temporary: Path | None = None
                ) -> BaseException:
    """The error a failed write of ``path`` raises: an ``OSError`` naming ``path``.

    An ``OSError`` without a file name, or naming the ``temporary`` (or a file inside it),
    becomes the same error naming ``path``; anything else is returned as it is.

    Examples
    --------
    >>> e = write_error(OSError(28, "No space left on device"), Path("run.nc"))
    >>> e.strerror, e.filename
    ('No space left on device', 'run.nc')
    """
    import errno as _errno

    if not isinstance(err, OSError):
        return err
    named = err.filename
    inside = named is not None and temporary is not None and (
        str(named) == str(temporary) or str(named).startswith(str(temporary) + os.sep))
    if named is not None and not inside:
        return err
    code = err.errno if err.errno is not None else _errno.EIO
    return OSError(code, os.strerror(code), str(path))


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it onto ``path`` on success.

    On any exception the temporary is removed, so are the folders this call created for
    ``path``, and ``path`` is left untouched; an ``OSError`` of the write (a full disk,
    ``EFBIG``) is raised naming ``path`` (:func:`write_error`).  The temporary is named
    ``.NAME.PID-XXXX.SUFFIX``; temporaries of killed writers (the process is gone) are
    removed by the next write to the same path (:func:`remove_stale_temporaries`).

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> with atomic_path(d / "new" / "a.txt") as tmp:
    ...     _ = tmp.write_text("x")
    >>> (d / "new" / "a.txt").read_text()
    'x'
    >>> try:
    ...     with atomic_path(d / "other" / "b.txt") as tmp:
    ...         raise OSError(28, "No space left on device")
    ... except OSError as err:
    ...     print(err.strerror, Path(err.filename).name, (d / "other").exists())
    No space left on device b.txt False
    """
    path = Path(path)
    created = _missing_folders(path.parent)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        suffix = suffix or ".tmp"
        names = _dot_names(path.parent)
        for gone in remove_stale_temporaries(path.parent, f".{path.name}.", suffix, names):
            with contextlib.suppress(ValueError):
                names.remove(gone.name)
        fd, tmp = tempfile.mkstemp(
            prefix=temporary_prefix(path.name), suffix=suffix, dir=path.parent
        )
        os.close(fd)
    except OSError as err:
        _remove_folders(created)
        raise write_error(err, path) from None
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        with open(tmp_path, "rb+") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp_path, _file_mode())
        os.replace(tmp_path, path)
    except BaseException as err:
        _remove_temporary(tmp_path)
        _remove_folders(created)
        failure = write_error(err, path, tmp_path)
        if failure is err:
            raise
        raise failure from None


def _remove_temporary(tmp: Path) -> None:
    """Remove a temporary file or folder (it may be gone already)."""
    import shutil

    if tmp.is_dir() and not tmp.is_symlink():
        shutil.rmtree(tmp, ignore_errors=True)
    else:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def file_digest(path: str | os.PathLike) -> str:
    """SHA-256 (hex) of a file's contents, read in blocks.

    Used to key configurations by the *contents* of the files they name (an adjacency
    file, a kernel file), so that a file overwritten under the same name is noticed.

    Examples
    --------
    >>> import tempfile
    >>> p = Path(tempfile.mkdtemp()) / "a.txt"
    >>> _ = p.write_text("abc")
    >>> file_digest(p)[:16]
    'ba7816bf8f01cfea'
    """
    import hashlib

    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def output_path_problem(path: str | os.PathLike, kind: str = "file") -> str | None:
    """Why ``path`` cannot be written (checked before anything is computed), or ``None``.

    ``kind`` is ``"file"`` (``path`` must not be a directory) or ``"dir"`` (``path`` must
    not be an existing non-directory).  The nearest existing folder above (or, for an
    existing ``"dir"``, the folder itself) must be a directory in which a file can actually
    be created: a probe file is created there and removed at once, which also catches
    read-only mounts and pseudo file systems (``/proc``) that permission bits do not (and
    works for root).  Nothing is left behind and no folder is created.  The CLI turns a
    problem into a ``ParameterError`` (:func:`twistkit.cli.base.check_outputs`).

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> output_path_problem(d / "new" / "x.nc") is None
    True
    >>> output_path_problem(d, "file")
    'a directory'
    """
    p = Path(path)
    if not str(path).strip():
        return "empty"
    if kind == "file" and p.is_dir():
        return "a directory"
    if kind == "dir" and p.exists() and not p.is_dir():
        return "an existing file, not a directory"
    probe_dir = p if (kind == "dir" and p.is_dir()) else p.parent
    while not probe_dir.exists():
        if probe_dir.is_symlink():
            return f"below a dangling link {str(probe_dir)!r}"
        probe_dir = probe_dir.parent
    if not probe_dir.is_dir():
        return f"below {str(probe_dir)!r}, which is not a directory"
    try:
        fd, probe = tempfile.mkstemp(prefix=".twistkit-probe.", dir=probe_dir)
    except OSError as err:
        return f"not writable ({err.strerror or type(err).__name__} in {str(probe_dir)!r})"
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(probe)
    return None


def write_netcdf(ds, path: str | os.PathLike) -> Path:
    """Write an xarray Dataset to NetCDF-4 (h5netcdf engine) atomically.

    The file is written under a temporary name and renamed into place, so a failed or
    killed write never leaves a partial file at ``path``.

    Parameters
    ----------
    ds : xarray.Dataset
        The data (a run's ``SimulationResult.dataset`` carries its provenance attributes).
    path : str or path
        Destination.

    Returns
    -------
    Path
        ``path``.

    Examples
    --------
    >>> import tempfile, pathlib, xarray as xr
    >>> ds = xr.Dataset({"r": ("time", [0.1, 0.2])}, attrs={"q": 2})
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_netcdf(ds, pathlib.Path(tmp) / "run.nc")
    ...     back = open_dataset(path)
    >>> back["r"].values.tolist(), int(back.attrs["q"])
    ([0.1, 0.2], 2)
    """
    path = Path(path)
    with atomic_path(path, suffix=".nc.tmp") as tmp:
        with _CheckedFile(tmp) as fh:
            ds.to_netcdf(fh, engine="h5netcdf")
        fh.raise_failure()
    return path


class _CheckedFile(io.RawIOBase):
    """The file HDF5 writes a NetCDF file through: a write error is kept, not passed on.

    HDF5 does not survive a failed write: its close fails, the file stays open, and a later
    attempt to close it crashes the process (SIGSEGV).  So the first ``OSError`` of a write
    (a full disk, ``EFBIG``) is recorded, that write and all later ones are dropped while
    reporting success, HDF5 finishes and closes normally, and :meth:`raise_failure` raises
    the recorded error afterwards (the temporary is then removed by :func:`atomic_path`).
    Reads past the end give zeros, as HDF5's own POSIX driver does.
    """

    def __init__(self, path: Path) -> None:
        super().__init__()
        self._fh = open(path, "r+b", buffering=0)  # noqa: SIM115 - closed in close()
        self.failure: OSError | None = None

    def readable(self) -> bool:
        return True

    def writable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return True

    def readinto(self, buffer: Any) -> int:
        view = memoryview(buffer).cast("B")
        n = self._fh.readinto(view) or 0
        view[n:] = bytes(len(view) - n)
        return len(view)

    def write(self, data: Any) -> int:
        view = memoryview(data).cast("B")
        done = 0
        while self.failure is None and done < len(view):
            try:
                done += self._fh.write(view[done:]) or 0
            except OSError as err:
                self.failure = err
        return len(view)

    def seek(self, offset: int, whence: int = 0) -> int:
        return self._fh.seek(offset, whence)

    def tell(self) -> int:
        return self._fh.tell()

    def truncate(self, size: int | None = None) -> int:
        if self.failure is None:
            try:
                return self._fh.truncate(size)
            except OSError as err:
                self.failure = err
        return self.tell() if size is None else size

    def flush(self) -> None:
        pass

    def close(self) -> None:
        if not self.closed:
            self._fh.close()
        super().close()

    def raise_failure(self) -> None:
        if self.failure is not None:
            raise self.failure


def write_zarr(ds, path: str | os.PathLike) -> Path:
    """Write an xarray Dataset to a Zarr store (a folder) atomically.

    The store is written to a temporary folder ``.NAME.PID-XXXX`` next to ``path`` and
    renamed into place; an existing store at ``path`` is moved aside first and removed
    after the rename.  On failure the temporary is removed and an existing store is left
    as it was; a write error is raised naming ``path`` (:func:`write_error`).  Temporaries
    of killed writers are removed by the next write (:func:`remove_stale_temporaries`).

    Examples
    --------
    >>> import tempfile, xarray as xr
    >>> d = Path(tempfile.mkdtemp())
    >>> p = write_zarr(xr.Dataset({"x": ("i", [1, 2])}), d / "a.zarr")
    >>> back = xr.open_zarr(p, consolidated=False)
    >>> back["x"].values.tolist(), sorted(q.name for q in d.iterdir())
    ([1, 2], ['a.zarr'])
    """
    import shutil

    final = Path(path)
    folder = final.parent
    created = _missing_folders(folder)
    tmp: Path | None = None
    old: Path | None = None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(folder, f".{final.name}.", "")
        remove_stale_temporaries(folder, f".old.{final.name}.", "")
        tmp = Path(tempfile.mkdtemp(prefix=temporary_prefix(final.name), dir=folder))
        shutil.rmtree(tmp)
        ds.to_zarr(tmp, mode="w", consolidated=False)
        if final.exists():
            old = Path(tempfile.mkdtemp(prefix=temporary_prefix(f"old.{final.name}"),
                                        dir=folder))
            os.rmdir(old)
            os.replace(final, old)
        os.replace(tmp, final)
    except BaseException as err:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
        if old is not None and old.exists() and not final.exists():
            with contextlib.suppress(OSError):
                os.replace(old, final)  # the store that was there stays
        _remove_folders(created)
        failure = write_error(err, final, tmp)
        if failure is err:
            raise
        raise failure from None
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    return final


def open_dataset(path: str | os.PathLike):
    """Open a NetCDF file written by twistkit (loads it into memory and closes the file).

    Parameters
    ----------
    path : str or path
        A NetCDF-4 file (e.g. from :func:`write_netcdf` or ``twistkit simulate --out``).

    Returns
    -------
    xarray.Dataset
        In memory; the file is closed, so it may be overwritten or deleted afterwards.

    Examples
    --------
    >>> import tempfile, pathlib, xarray as xr
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     ds = xr.Dataset({"x": ("i", [1, 2, 3])})
    ...     path = write_netcdf(ds, pathlib.Path(tmp) / "a.nc")
    ...     ds = open_dataset(path)
    >>> ds["x"].values.tolist()
    [1, 2, 3]
    """
    import xarray as xr

    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return ds.load()


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write a text file atomically."""
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return path
