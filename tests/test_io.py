"""Writers on a full disk or under a file size limit: one line, exit status 1, nothing left.

Every writer goes through :mod:`twistkit.io` (``write_netcdf``, ``write_zarr``,
``atomic_path``).  A failed write raises one ``OSError`` naming the destination, removes its
temporary and the folders it created, and never crashes the process (HDF5 does not see the
failed write: :class:`twistkit.io._CheckedFile`).  The CLI tests run each writer's
subcommand on a real full disk (a small tmpfs, where mounting is permitted) and under
``RLIMIT_FSIZE`` (always), and check the exit status, the one stderr line, the absence of a
traceback and that no file or folder is left (docs/reliability.md).
"""

from __future__ import annotations

import errno
import os
import resource
import shutil
import signal
import subprocess
import sys
import uuid
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from twistkit.io import atomic_path, open_dataset, write_netcdf, write_zarr

#: The writers of the CLI, each with the output it is given (``OUT`` is replaced).
WRITERS = {
    "simulate": ["simulate", "--n", "200", "--t-end", "40", "--out", "OUT/x.nc"],
    "continue": ["continue", "--to", "0.3", "--out", "OUT/br"],
    "basin": ["basin", "--samples", "8", "--n", "30", "--out", "OUT/b"],
}


def _listing(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def _run(args: list[str], out: Path, env: dict[str, str], preexec=None):
    argv = [a.replace("OUT", str(out)) for a in args]
    return subprocess.run([sys.executable, "-m", "twistkit", *argv], capture_output=True,
                          text=True, env=env, timeout=300, preexec_fn=preexec,
                          stdin=subprocess.DEVNULL)


def _check_one_line(proc, reason: str, where: Path) -> None:
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 1, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    assert len(lines) == 1, proc.stderr[-2000:]
    assert f"error: {reason}: {where}" in lines[0], lines[0]


@pytest.fixture
def full_disk(tmp_path):
    """A 64 KiB tmpfs, filled up to its last few KiB; skipped where mounting is refused."""
    mnt = tmp_path / "full"
    mnt.mkdir()
    try:
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mnt)],
                              capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as err:
        pytest.skip(f"cannot mount a tmpfs: {err}")
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs: {done.stderr.strip()}")
    try:
        st = os.statvfs(mnt)
        free = st.f_bavail * st.f_frsize
        (mnt / "fill").write_bytes(b"\0" * max(0, free - 8192))
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True, timeout=30)


@pytest.mark.parametrize("name", sorted(WRITERS))
def test_full_disk_gives_one_line_and_leaves_nothing(name, full_disk, subprocess_env):
    before = _listing(full_disk)
    proc = _run(WRITERS[name], full_disk, subprocess_env)
    out = full_disk / {"simulate": "x.nc", "continue": "br/branches.nc",
                       "basin": "b/basin.nc"}[name]
    _check_one_line(proc, "No space left on device", out)
    assert _listing(full_disk) == before  # no file, no temporary, no folder


def test_full_disk_sweep_keeps_the_store_and_no_temporary(full_disk, subprocess_env):
    """The sweep's records that were written stay (the store resumes); nothing else."""
    proc = _run(["sweep", "--n", "30", "--t-end", "20", "--grid", "b1=0.1,0.2,0.3",
                 "--threads", "--out", "OUT/s"], full_disk, subprocess_env)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 1 and len(lines) == 1 and "Traceback" not in proc.stderr
    assert "No space left on device: " + str(full_disk / "s") in lines[0]
    assert not [p for p in full_disk.rglob(".*")]  # no temporary


def _file_size_limit(nbytes: int):
    def limit() -> None:  # in the child, before exec: kept by the interpreter it runs
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # writes fail with EFBIG instead
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, nbytes))
    return limit


@pytest.mark.parametrize("name", sorted(WRITERS))
def test_file_size_limit_gives_one_line_and_leaves_nothing(name, tmp_path, subprocess_env):
    root = tmp_path / "out"
    root.mkdir()
    proc = _run(WRITERS[name], root, subprocess_env, preexec=_file_size_limit(4000))
    out = root / {"simulate": "x.nc", "continue": "br/branches.nc", "basin": "b/basin.nc"}[name]
    _check_one_line(proc, "File too large", out)
    assert _listing(root) == set()


# ------------------------------------------------------------------ the io functions
_SCRIPT = """
import sys, resource, signal, numpy as np, xarray as xr
from twistkit.io import write_netcdf
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (20000, 20000))
try:
    write_netcdf(xr.Dataset({"u": (("t", "i"), np.ones((100, 100)))}), sys.argv[1])
except OSError as err:
    print(err.errno, err.filename)
"""


def test_write_netcdf_failure_is_one_oserror_naming_the_path(tmp_path, subprocess_env):
    """In the process itself: the error names the destination, the process lives on."""
    path = tmp_path / "deep" / "run.nc"
    proc = subprocess.run([sys.executable, "-c", _SCRIPT, str(path)], capture_output=True,
                          text=True, env=subprocess_env, timeout=120)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    assert proc.stdout.split() == [str(errno.EFBIG), str(path)]
    assert list(tmp_path.iterdir()) == []  # the folder it created is gone too


def test_write_netcdf_round_trip_is_unchanged(tmp_path):
    ds = xr.Dataset({"u": (("time", "node"), np.random.default_rng(1).random((50, 40))),
                     "f": ("time", np.arange(50, dtype=np.float32))},
                    coords={"time": np.arange(50.0)}, attrs={"q": 2, "spec": "{}"})
    back = open_dataset(write_netcdf(ds, tmp_path / "a.nc"))
    xr.testing.assert_identical(back, ds)
    assert [p.name for p in tmp_path.iterdir()] == ["a.nc"]


def test_atomic_path_failure_removes_the_folders_it_created(tmp_path):
    (tmp_path / "kept").mkdir()
    target = tmp_path / "kept" / "new" / "deeper" / "x.txt"
    with pytest.raises(OSError) as err:
        with atomic_path(target) as tmp:
            tmp.write_text("partial")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert err.value.filename == str(target) and err.value.errno == errno.ENOSPC
    assert _listing(tmp_path) == {"kept"}


def test_write_zarr_failure_keeps_the_store_that_was_there(tmp_path, monkeypatch):
    path = tmp_path / "dataset.zarr"
    write_zarr(xr.Dataset({"x": ("i", [1, 2, 3])}), path)

    def full(self, *args, **kwargs):
        Path(args[0]).mkdir()
        (Path(args[0]) / "chunk").write_bytes(b"x")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(Path(args[0]) / "chunk"))

    monkeypatch.setattr(xr.Dataset, "to_zarr", full)
    with pytest.raises(OSError) as err:
        write_zarr(xr.Dataset({"x": ("i", [9, 9])}), path)
    assert err.value.filename == str(path)
    monkeypatch.undo()
    assert xr.open_zarr(path, consolidated=False)["x"].values.tolist() == [1, 2, 3]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dataset.zarr"]


def test_write_zarr_replaces_a_store(tmp_path):
    path = tmp_path / "d.zarr"
    write_zarr(xr.Dataset({"x": ("i", [1, 2])}), path)
    write_zarr(xr.Dataset({"x": ("i", [3, 4, 5])}), path)
    assert xr.open_zarr(path, consolidated=False)["x"].values.tolist() == [3, 4, 5]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.zarr"]


def test_the_tmpfs_fixture_is_really_full(full_disk):
    """The full-disk tests test what they claim: a write of 16 KiB fails there."""
    with pytest.raises(OSError) as err:
        (full_disk / f"probe-{uuid.uuid4().hex}").write_bytes(b"\0" * 16384)
    assert err.value.errno == errno.ENOSPC
    for p in full_disk.iterdir():
        if p.name.startswith("probe-"):
            p.unlink()
    shutil.disk_usage(full_disk)
