"""Figures of trajectories, one function per figure kind (each returns a Figure).

The kinds follow the paper's section 5: time histories of every 100th node from the 50th
(fig:5a1), space-time plots with a cyclic colour map (fig:5a1'), the final state with the
fitted leading term eq. (27) (fig:5a2) and the deviation from the twisted state
(fig:5a3).  All functions take the ``xarray.Dataset`` of a run.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from twistkit.errors import InputError  # noqa: E402
from twistkit.estimators import leading_term, leading_term_profile  # noqa: E402
from twistkit.io import open_dataset  # noqa: E402
from twistkit.viz.common import param_title, style, styled  # noqa: E402

__all__ = [
    "TrajectoryFileError",
    "open_trajectory_file",
    "check_trajectory",
    "trajectory_problem",
    "sample_nodes",
    "time_history",
    "space_time",
    "final_state",
    "deviation",
    "save_trajectory_figures",
]

TWO_PI = 2 * np.pi


def _space(ds):
    return "node" if "node" in ds["u"].dims else "x"


def _q(ds) -> int:
    return int(ds.attrs["q"])


def _offset(ds) -> int:
    return 1 if _space(ds) == "node" else 0


def _title(ds, extra: str = "") -> str:
    a = ds.attrs
    values = {k: (int(a[k]) if k in ("n", "q") else float(a[k]))
              for k in ("n", "q", "kappa", "sigma", "b1", "b3") if k in a}
    if _space(ds) != "node":
        values.pop("n", None)
        return param_title(values, prefix=f"CL, {a.get('modes', '?')} modes, ", extra=extra)
    return param_title(values, extra=extra)


def sample_nodes(n: int) -> np.ndarray:
    """Every ``n/10``-th node from the ``n/20``-th: 50, 150, ..., 950 for ``n = 1000``."""
    step = max(1, n // 10)
    start = max(1, step // 2)
    return np.arange(start, n + 1, step)


@styled
def time_history(ds, ax=None, nodes: np.ndarray | None = None):
    """``u_k(t) mod 2 pi`` of sampled nodes against time (fig:5a1); the legend below the
    axes of a figure of its own, inside the panel of a given ``ax``."""
    own = ax is None
    fig, ax = _fig_ax(ax)
    u = ds["u"].values
    npts = u.shape[1]
    # A dataset holding only some nodes (their numbers in the ``node`` coordinate) has all of
    # them drawn: sample_nodes(npts) then selects every column.
    idx = (sample_nodes(npts) if nodes is None else np.asarray(nodes)) - _offset(ds)
    idx = idx[(idx >= 0) & (idx < npts)]
    t = ds["time"].values
    colors = plt.cm.tab10(np.linspace(0, 1, len(idx)))
    space = _space(ds)
    names = ds[space].values if space in ds.coords else np.arange(npts) + _offset(ds)
    for c, i in zip(colors, idx, strict=True):
        ax.plot(t, np.mod(u[:, i], TWO_PI), ".", ms=1.0, color=c, label=f"k={names[i]:g}")
    ax.set_xlabel("t")
    ax.set_ylabel(r"$u_k$ mod 2π")
    ax.set_ylim(0, TWO_PI)
    ax.set_title(_title(ds))
    where = dict(loc="upper center", bbox_to_anchor=(0.5, -0.2), frameon=False) if own \
        else dict(loc="upper right")
    ax.legend(markerscale=6, ncol=5, handletextpad=0.2, columnspacing=0.8, **where)
    return fig


@styled
def space_time(ds, ax=None):
    """Space-time plot of ``u_k(t) mod 2 pi`` with a cyclic colour map (fig:5a1')."""
    fig, ax = _fig_ax(ax)
    u = np.mod(ds["u"].values, TWO_PI)
    t = ds["time"].values
    npts = u.shape[1]
    im = ax.imshow(
        u.T,
        aspect="auto",
        origin="lower",
        cmap="twilight",
        vmin=0,
        vmax=TWO_PI,
        extent=(t[0], t[-1], _offset(ds), npts - 1 + _offset(ds)),
        interpolation="nearest",
    )
    ax.set_xlabel("t")
    ax.set_ylabel("node k" if _space(ds) == "node" else "grid point")
    ax.set_title(_title(ds))
    cb = fig.colorbar(im, ax=ax, ticks=[0, np.pi, TWO_PI])
    cb.ax.set_yticklabels(["0", "π", "2π"])
    return fig


@styled
def final_state(ds, ax=None, time_index: int = -1):
    """State at the last output (mod 2 pi, red dots) with the fitted leading term (blue)."""
    fig, ax = _fig_ax(ax)
    q = _q(ds)
    u = ds["u"].values[time_index]
    npts = u.size
    k = np.arange(_offset(ds), npts + _offset(ds))
    fit = leading_term(u, q, offset=_offset(ds))
    xf = np.linspace(k[0], k[-1], 4000) / npts
    prof = leading_term_profile(fit, q, xf)
    ax.plot(k, np.mod(u, TWO_PI), ".", ms=2, color="red", label="simulation")
    ax.plot(xf * npts, np.mod(prof, TWO_PI), ".", ms=0.6, color="blue",
            label=f"leading term r={float(fit.r):.4g}")
    ax.set_xlabel("k")
    ax.set_ylabel(r"$u_k$ mod 2π")
    ax.set_ylim(0, TWO_PI)
    t = float(ds["time"].values[time_index])
    ax.set_title(_title(ds, f", t={t:g}"))
    ax.legend(markerscale=4, loc="upper right")
    return fig


@styled
def deviation(ds, ax=None, time_index: int = -1):
    """Deviation ``u_k - 2 pi q k/n`` (red) and its leading-term estimate (blue) (fig:5a3)."""
    fig, ax = _fig_ax(ax)
    q = _q(ds)
    u = ds["u"].values[time_index]
    npts = u.size
    k = np.arange(_offset(ds), npts + _offset(ds))
    th = TWO_PI * q * k / npts
    fit = leading_term(u, q, offset=_offset(ds))
    ax.plot(k, u - th, ".", ms=2, color="red", label="simulation")
    ax.plot(k, leading_term_profile(fit, q, k / npts) - th, "-", lw=1, color="blue",
            label="leading term")
    ax.set_xlabel("k")
    ax.set_ylabel(r"$u_k - 2\pi q k/n$")
    t = float(ds["time"].values[time_index])
    ax.set_title(_title(ds, f", t={t:g}"))
    ax.legend(markerscale=4)
    return fig


def _fig_ax(ax):
    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 3.6), dpi=120, layout="constrained")
        return fig, ax
    return ax.figure, ax


#: Attributes of a trajectory file that the figures read.
TRAJECTORY_ATTRS = ("q", "kappa", "sigma", "b1", "b3", "params")


def trajectory_problem(ds) -> str | None:
    """What a dataset lacks to be plotted as a trajectory (``None`` if nothing).

    Needs ``u(time, node)`` (or ``u(time, x)``) with at least one time and one point, not
    all NaN, and the attributes ``twistkit simulate`` writes (:data:`TRAJECTORY_ATTRS`, and
    ``n`` for a network).
    """
    if "u" not in ds:
        return "no variable u"
    dims = tuple(ds["u"].dims)
    if len(dims) != 2 or dims[0] != "time" or dims[1] not in ("node", "x"):
        return f"u has dimensions {dims}, not (time, node) or (time, x)"
    if ds.sizes["time"] == 0 or ds.sizes[dims[1]] == 0:
        return "u is empty (no time or no point)"
    if not np.any(np.isfinite(ds["u"].values)):
        return "u holds no finite value"
    need = TRAJECTORY_ATTRS + (("n",) if dims[1] == "node" else ())
    missing = [k for k in need if k not in ds.attrs]
    if missing:
        return f"no attribute {', '.join(missing)} (not written by twistkit simulate)"
    try:
        params_of(ds)
        for k in ("q", "kappa", "sigma", "b1", "b3"):
            float(ds.attrs[k])
    except (TypeError, ValueError):
        return "unreadable parameter attributes"
    return None


class TrajectoryFileError(InputError):
    """A path given as a trajectory file that is not one: a folder, a missing file, a file
    twistkit cannot read, or a dataset :func:`trajectory_problem` refuses.  The message names
    the parameter and the path."""


def open_trajectory_file(path: str | os.PathLike, name: str = "file"):
    """The dataset of the NetCDF file ``path``, in memory (:func:`twistkit.io.open_dataset`).

    Parameters
    ----------
    path : str or path
        The file, as given (the messages show it so).
    name : str
        The parameter the path was given as (default ``"file"``).

    Returns
    -------
    xarray.Dataset
        The file's contents; :func:`check_trajectory` says whether it is a trajectory.

    Raises
    ------
    TrajectoryFileError
        ``path`` is a folder (a sweep store is named as one), does not exist, or is not a
        NetCDF file twistkit reads.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     open_trajectory_file(tmp + "/none.nc")
    Traceback (most recent call last):
    ...
    twistkit.viz.simulation.TrajectoryFileError: file: '.../none.nc' does not exist
    """
    shown = os.fspath(path)
    p = Path(path)
    if p.is_dir():
        if (p / "sweep.json").exists() or (p / "zarr.json").exists():
            raise TrajectoryFileError(f"{name}: {shown!r} is a sweep store, not a trajectory "
                                      "file; plot a sweep with twistkit bifurcation --plot")
        raise TrajectoryFileError(f"{name}: {shown!r} is a directory, not a trajectory file")
    if not p.is_file():
        raise TrajectoryFileError(f"{name}: {shown!r} does not exist")
    try:
        return open_dataset(p)
    except Exception as err:  # noqa: BLE001 - any reader failure: not a file twistkit wrote
        raise TrajectoryFileError(f"{name}: {shown!r} is not a twistkit NetCDF file "
                                  f"({err})") from None


def check_trajectory(ds, path: str | os.PathLike, name: str = "file") -> None:
    """Refuse (:class:`TrajectoryFileError`) a dataset read from ``path`` that cannot be
    plotted as a trajectory (:func:`trajectory_problem`).

    Examples
    --------
    >>> import xarray as xr
    >>> check_trajectory(xr.Dataset(), "empty.nc")
    Traceback (most recent call last):
    ...
    twistkit.viz.simulation.TrajectoryFileError: file: 'empty.nc' cannot be plotted: no variable u
    """
    problem = trajectory_problem(ds)
    if problem is not None:
        raise TrajectoryFileError(f"{name}: {os.fspath(path)!r} cannot be plotted: {problem}")


def save_trajectory_figures(ds, outdir: Path, fmt: str = "png") -> list[Path]:
    """Write ``time_history``, ``space_time``, ``final_state`` and ``deviation`` figures.

    All figures are drawn before anything is written, so a dataset that cannot be drawn
    leaves no file and no folder behind.
    """
    from twistkit.io import atomic_path

    outdir = Path(outdir)
    figures = []
    try:
        for name, fn in (
            ("time_history", time_history),
            ("space_time", space_time),
            ("final_state", final_state),
            ("deviation", deviation),
        ):
            figures.append((name, fn(ds)))
        outdir.mkdir(parents=True, exist_ok=True)
        written = []
        for name, fig in figures:
            path = outdir / f"{name}.{fmt}"
            with atomic_path(path, suffix=f".{fmt}") as tmp, style():
                fig.savefig(tmp, format=fmt)
            written.append(path)
    finally:
        for _, fig in figures:
            plt.close(fig)
    return written


def params_of(ds) -> dict:
    """The parameter dict stored in a dataset's attributes."""
    return json.loads(ds.attrs["params"])
