"""Results of a continuation: branches, events, user points; xarray / NetCDF round trip.

A :class:`Branches` holds every branch of one run (branch 0 the twisted state), the located
:class:`Event` s and the :class:`UserPoint` s.  Each branch ends with a
:class:`~twistkit.solve.solution.Status`: ``SUCCESS`` when a stop criterion or the step limit
ended it, ``SOLVER_FAILED`` when Newton failed.  :meth:`Branches.save` writes one NetCDF
dataset (states along ``point`` and ``node``, the rest as JSON attributes) that
:func:`open_branches` reads back; files that store the status as ``"done"`` / ``"failed"``
read as ``SUCCESS`` / ``SOLVER_FAILED``.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from twistkit.io import open_dataset, provenance, write_netcdf
from twistkit.solve.solution import Status

__all__ = ["Branch", "Event", "UserPoint", "Branches", "open_branches", "stored_status"]

#: The :class:`Status` of the words ``done`` / ``failed`` a file may store.
_LEGACY_STATUS = {"done": Status.SUCCESS, "failed": Status.SOLVER_FAILED}


def stored_status(value: str) -> Status:
    """The :class:`Status` of a branch as stored in a file (``"done"`` and ``"failed"`` as
    ``SUCCESS`` and ``SOLVER_FAILED``).

    Examples
    --------
    >>> stored_status("done"), stored_status("solver_failed")
    (<Status.SUCCESS: 'success'>, <Status.SOLVER_FAILED: 'solver_failed'>)
    """
    return _LEGACY_STATUS.get(value) or Status(value)


@dataclass
class Branch:
    """One branch: per-point parameter values, states and observables.

    ``kind`` is ``"twisted"``, ``"modulated"`` (sigma = 0 equilibria) or ``"oscillating"``
    (rotating waves / periodic orbits).  ``states`` has shape ``(points, N)`` (the deviation
    ``v``), ``speed`` the co-moving speed ``c`` (``None`` for equilibria), ``period`` the
    period ``1 / (l |c|)`` of the oscillation (``None`` for equilibria); ``status`` and
    ``message`` say how the branch ended.
    """

    kind: str
    mode: int | None
    values: np.ndarray
    states: np.ndarray
    r: np.ndarray
    stable: np.ndarray
    max_re: np.ndarray
    speed: np.ndarray | None = None
    period: np.ndarray | None = None
    status: Status = Status.SUCCESS
    message: str = ""

    def __len__(self) -> int:
        return len(self.values)


@dataclass
class Event:
    """A located event on branch ``branch`` at parameter ``value``.

    ``kind`` is ``pitchfork`` or ``hopf`` for the crossings of the twisted state (with the
    critical ``mode``), and ``fold``, ``branch-point``, ``hopf``, ``torus`` or
    ``period-doubling`` on a bifurcating branch; ``r`` is the amplitude there."""

    kind: str
    value: float
    branch: int
    mode: int | None = None
    r: float | None = None


@dataclass
class UserPoint:
    """Branch ``branch`` solved exactly at the user value ``value`` of the parameter: its
    amplitude ``r``, stability, speed and period (``None`` for equilibria) and largest real
    part ``max_re``."""

    branch: int
    value: float
    r: float
    stable: bool
    speed: float | None
    period: float | None
    max_re: float


@dataclass
class Branches:
    """All branches of one continuation run, with events and user points.

    Examples
    --------
    >>> import numpy as np
    >>> b = Branch("twisted", None, np.array([0.6, 0.5]), np.zeros((2, 4)), np.zeros(2),
    ...            np.array([True, True]), np.array([-0.1, -0.05]))
    >>> res = Branches(parameter="b1", model="cl", branches=[b])
    >>> res.to_dict()["branches"][0]["kind"]
    'twisted'
    """

    parameter: str
    model: str
    branches: list[Branch] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    points: list[UserPoint] = field(default_factory=list)
    params: dict[str, Any] = field(default_factory=dict)
    messages: list[str] = field(default_factory=list)

    @property
    def status(self) -> Status:
        """``SUCCESS`` when every branch ended normally, else the first other status."""
        return next((b.status for b in self.branches if b.status != Status.SUCCESS),
                    Status.SUCCESS)

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of ``twistkit continue --json``."""
        def lst(a):
            return None if a is None else [float(x) for x in a]

        return {
            "parameter": self.parameter,
            "model": self.model,
            "branches": [
                {"kind": b.kind, "values": lst(b.values), "r": lst(b.r),
                 "stable": [bool(s) for s in b.stable], "speed": lst(b.speed),
                 "period": lst(b.period)}
                for b in self.branches
            ],
            "events": [{"kind": e.kind, "value": float(e.value), "branch": e.branch,
                        "mode": e.mode} for e in self.events],
            "points": [asdict(p) for p in self.points],
        }

    # ------------------------------------------------------------------ xarray
    def to_xarray(self):
        """One Dataset: all points along ``point`` (``branch`` gives each one's branch).

        Events, user points and branch metadata are JSON attributes; states are
        ``state(point, node)``.
        """
        import xarray as xr

        n = max((b.states.shape[1] for b in self.branches), default=0)
        cat = lambda f: np.concatenate([f(b) for b in self.branches]) if self.branches \
            else np.zeros(0)  # noqa: E731
        nan = lambda b: np.full(len(b), np.nan)  # noqa: E731
        ds = xr.Dataset(
            {
                "branch": ("point", cat(lambda b: np.full(len(b), self.branches.index(b)))),
                "value": ("point", cat(lambda b: np.asarray(b.values, float))),
                "r": ("point", cat(lambda b: np.asarray(b.r, float))),
                "stable": ("point", cat(lambda b: np.asarray(b.stable, bool))),
                "max_re": ("point", cat(lambda b: np.asarray(b.max_re, float))),
                "speed": ("point", cat(lambda b: nan(b) if b.speed is None else b.speed)),
                "period": ("point", cat(lambda b: nan(b) if b.period is None else b.period)),
                "state": (("point", "node"), cat(lambda b: b.states.reshape(len(b), n))),
            },
        )
        meta = [{"kind": b.kind, "mode": b.mode, "status": str(b.status.value),
                 "message": b.message,
                 "has_speed": b.speed is not None} for b in self.branches]
        ds.attrs.update(provenance(params=self.params))
        ds.attrs.update({
            "parameter": self.parameter, "model": self.model,
            "branches_meta": json.dumps(meta),
            "events": json.dumps([asdict(e) for e in self.events]),
            "points": json.dumps([asdict(p) for p in self.points]),
            "messages": json.dumps(self.messages),
        })
        return ds

    @classmethod
    def from_xarray(cls, ds) -> Branches:
        """Inverse of :meth:`to_xarray`."""
        meta = json.loads(ds.attrs["branches_meta"])
        bidx = ds["branch"].values.astype(int)
        branches = []
        for i, m in enumerate(meta):
            sel = bidx == i
            branches.append(Branch(
                kind=m["kind"], mode=m["mode"], values=ds["value"].values[sel],
                states=ds["state"].values[sel], r=ds["r"].values[sel],
                stable=ds["stable"].values[sel].astype(bool), max_re=ds["max_re"].values[sel],
                speed=ds["speed"].values[sel] if m["has_speed"] else None,
                period=ds["period"].values[sel] if m["has_speed"] else None,
                status=stored_status(m["status"]), message=m["message"],
            ))
        params = json.loads(ds.attrs.get("params", "{}"))
        return cls(
            parameter=ds.attrs["parameter"], model=ds.attrs["model"], branches=branches,
            events=[Event(**e) for e in json.loads(ds.attrs["events"])],
            points=[UserPoint(**p) for p in json.loads(ds.attrs["points"])],
            params=params, messages=json.loads(ds.attrs["messages"]),
        )

    def save(self, path: str | os.PathLike) -> Path:
        """Write atomically to NetCDF (``path``; a directory gets ``branches.nc``)."""
        path = Path(path)
        if path.suffix != ".nc":
            path = path / "branches.nc"
        return write_netcdf(self.to_xarray(), path)


def open_branches(path: str | os.PathLike) -> Branches:
    """Read branches saved by :meth:`Branches.save` (a ``.nc`` file or its directory).

    Examples
    --------
    >>> import tempfile, numpy as np
    >>> b = Branch("twisted", None, np.array([0.6]), np.zeros((1, 3)), np.zeros(1),
    ...            np.array([True]), np.array([-0.1]))
    >>> d = tempfile.mkdtemp()
    >>> _ = Branches("b1", "km", [b]).save(d)
    >>> open_branches(d).branches[0].kind
    'twisted'
    """
    path = Path(path)
    if path.is_dir():
        path = path / "branches.nc"
    return Branches.from_xarray(open_dataset(path))
