"""The figures of any file twistkit writes, recognised by its contents (``twistkit plot``).

:func:`file_kind` says which of the four kinds a path holds, from its format, not its name:
a trajectory (a NetCDF file of ``twistkit simulate``), a sweep store (a folder whose
``sweep.json`` has the format ``twistkit-sweep/1``, or its ``dataset.zarr``), a basin store
(``twistkit-basin/1``, ``twistkit basin --grid --out``) or a branches file (format
``twistkit-branches/1``, ``twistkit continue --out``: the file or its folder).
:func:`save_file_figures` draws what fits each and writes it; anything else is refused
with one :class:`PlotInputError` line.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from twistkit.errors import InputError

__all__ = ["PlotInputError", "file_kind", "save_file_figures", "KINDS"]

#: The kinds of file :func:`file_kind` recognises.
KINDS = ("trajectory", "sweep", "basin", "branches")
_ALLOWED = ("a trajectory file (twistkit simulate --out), a sweep store (twistkit sweep "
            "--out), a basin store (twistkit basin --grid --out) or a branches file "
            "(twistkit continue --out)")


class PlotInputError(InputError):
    """A path ``twistkit plot`` cannot draw: one line naming the parameter, the path, what
    it is and what is allowed."""


def _refuse(name: str, path: str, what: str) -> PlotInputError:
    return PlotInputError(f"{name}: {path!r} {what}; allowed: {_ALLOWED}")


def _store_format(folder: Path) -> str | None:
    meta = folder / "sweep.json"
    try:
        cfg = json.loads(meta.read_text()).get("config")
    except (OSError, ValueError, AttributeError):
        return None
    return cfg.get("format") if isinstance(cfg, dict) else None


def file_kind(path: str | os.PathLike[str], name: str = "file") -> str:
    """Which of :data:`KINDS` ``path`` holds, recognised by its format.

    Raises
    ------
    PlotInputError
        A missing path, a folder of none of the store kinds, a file that is not NetCDF,
        or a NetCDF file that is neither a branches file nor a trajectory.

    Examples
    --------
    >>> import tempfile
    >>> file_kind(tempfile.mkdtemp())  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    twistkit.viz.files.PlotInputError: file: '...' is a folder that is not a sweep store, ...
    """
    shown = os.fspath(path)
    p = Path(path)
    if p.is_dir():
        fmt = _store_format(p)
        if fmt == "twistkit-sweep/1" or (p / "zarr.json").exists():
            return "sweep"
        if fmt == "twistkit-basin/1":
            return "basin"
        if (p / "branches.nc").is_file():
            return "branches"
        if (p / "sweep.json").exists():
            fmt_text = "names no format" if fmt is None else f"names the format {fmt!r}"
            raise _refuse(name, shown, f"is a folder whose sweep.json {fmt_text}")
        raise _refuse(name, shown, "is a folder that is not a sweep store, a basin store "
                      "or a folder holding branches.nc")
    if not p.is_file():
        raise _refuse(name, shown, "does not exist")
    from twistkit.continuation.branches import is_branches_dataset
    from twistkit.viz.simulation import check_trajectory, open_trajectory_file

    ds = open_trajectory_file(p, name)  # a file twistkit cannot read: one line
    if is_branches_dataset(ds):
        return "branches"
    check_trajectory(ds, shown, name)
    return "trajectory"


def _write(fig: Any, target: Path) -> Path:
    from twistkit.viz.common import pyplot, save_figure

    try:
        return save_figure(fig, target, dpi=150)
    finally:
        pyplot().close(fig)


def save_file_figures(path: str | os.PathLike[str], out: str | os.PathLike[str],
                      fmt: str = "png", name: str = "file") -> list[Path]:
    """Draw what fits the file or store at ``path`` (:func:`file_kind`) into ``out``.

    A trajectory gives ``time_history``, ``space_time``, ``final_state`` and ``deviation``;
    a sweep store ``bifurcation`` (a grid along ``b1``) or ``sweep`` (any other grid:
    :func:`~twistkit.viz.sweep.plot_sweep`); a basin store ``basin`` (the target's fraction
    against the grid, :func:`~twistkit.viz.basin.plot_target_fraction`); a branches file
    ``bifurcation`` (:func:`~twistkit.viz.continuation.plot_branches`).  Everything is
    read and checked before ``out`` is made.

    Returns
    -------
    list of Path
        The files written.

    Examples
    --------
    >>> import tempfile
    >>> save_file_figures(tempfile.mkdtemp() + "/none.nc", ".")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    twistkit.viz.files.PlotInputError: file: '.../none.nc' does not exist; allowed: ...
    """
    kind = file_kind(path, name)
    out = Path(out)
    if kind == "trajectory":
        from twistkit.viz.simulation import open_trajectory_file, save_trajectory_figures

        return save_trajectory_figures(open_trajectory_file(path, name), out, fmt=fmt)
    if kind == "branches":
        from twistkit.continuation import open_branches
        from twistkit.viz.continuation import plot_branches

        fig = plot_branches(open_branches(path, name=name), theory=False)
        stem = "bifurcation"
    elif kind == "sweep":
        from twistkit.experiments.sweep import open_sweep
        from twistkit.viz.sweep import plot_sweep, sweep_axes

        try:
            ds = open_sweep(path)
        except Exception as err:  # noqa: BLE001 - a damaged store raises anything
            raise _refuse(name, os.fspath(path), f"is a damaged sweep store "
                          f"({type(err).__name__}: {str(err)[:80]})") from None
        fig = plot_sweep(ds)
        stem = "bifurcation" if sweep_axes(ds) in (["b1"], []) else "sweep"
    else:
        from twistkit.experiments.basin import open_basin_store
        from twistkit.viz.basin import plot_target_fraction

        try:
            grid = open_basin_store(path)
        except Exception as err:  # noqa: BLE001 - a damaged store raises anything
            raise _refuse(name, os.fspath(path), f"is a damaged basin store "
                          f"({type(err).__name__}: {str(err)[:80]})") from None
        if not grid.results:
            raise _refuse(name, os.fspath(path), "is a basin store without a finished point")
        fig = plot_target_fraction(grid)
        stem = "basin"
    out.mkdir(parents=True, exist_ok=True)
    return [_write(fig, out / f"{stem}.{fmt}")]
