"""Results of a continuation: branches, events, user points; xarray / NetCDF round trip.

A :class:`Branches` holds every branch of one run (branch 0 the twisted state), the located
:class:`Event` s and the :class:`UserPoint` s.  Each branch ends with a
:class:`~twistkit.solve.solution.Status`: ``SUCCESS`` when a stop criterion or the step limit
ended it, ``SOLVER_FAILED`` when Newton failed.  :meth:`Branches.save` writes one NetCDF
dataset (states along ``point`` and ``node``, the rest as JSON attributes) sealed with the
SHA-256 of every array and of the attributes it is read back from;
:func:`open_branches` reads it back and checks it first (:func:`check_branches_dataset`): the
format, the checksums, the branch metadata against the arrays, finite values, ``r >= 0`` and
known statuses.  Anything else -- a foreign or damaged file, an edited attribute, a file
written before the checksums were stored -- is refused with one
:class:`BranchesFileError` (a :class:`~twistkit.errors.ParameterError` naming the path).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import stat
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from twistkit.continuation.base import PARAMETERS
from twistkit.errors import ParameterError
from twistkit.guards import require_memory
from twistkit.io import open_dataset, provenance, write_netcdf
from twistkit.solve.solution import Status

__all__ = ["Branch", "Event", "UserPoint", "Branches", "open_branches", "stored_status",
           "BranchesFileError", "check_branches_dataset", "is_branches_dataset",
           "BRANCHES_FORMAT", "FILE_NAME", "save_location"]

#: The ``format`` attribute of a branches file (checked on reading).
BRANCHES_FORMAT = "twistkit-branches/1"
#: The file :meth:`Branches.save` writes into a directory.
FILE_NAME = "branches.nc"
#: The variables of a branches file and their dimensions.
_VARIABLES = {"branch": ("point",), "value": ("point",), "r": ("point",),
              "stable": ("point",), "max_re": ("point",), "speed": ("point",),
              "period": ("point",), "state": ("point", "node")}
#: The attributes the result is rebuilt from (covered by the attributes' checksum).
_CONTENT_ATTRS = ("format", "parameter", "model", "params", "branches_meta", "events",
                  "points", "messages")
_ALLOWED = "a branches file written by Branches.save"


class BranchesFileError(ParameterError):
    """A branches file that is missing, foreign, damaged or inconsistent.

    A :class:`~twistkit.errors.ParameterError` naming the parameter the path was given as
    (``name``), with the path as its value and what is wrong as its reason: one line.

    Examples
    --------
    >>> str(BranchesFileError("path", "x.nc", "not a NetCDF file"))
    "path = 'x.nc' is not a NetCDF file; allowed: a branches file written by Branches.save"
    """

    def __init__(self, name: str, path: str | os.PathLike, reason: str):
        super().__init__(name, str(path), _ALLOWED, reason)


class _Invalid(Exception):
    """What is wrong with a branches dataset (turned into a :class:`BranchesFileError`)."""


def stored_status(value: Any) -> Status:
    """The :class:`Status` of a branch as stored in a file; a word that is not a
    :class:`Status` value raises ``ValueError``.

    Examples
    --------
    >>> stored_status("solver_failed")
    <Status.SOLVER_FAILED: 'solver_failed'>
    """
    if not isinstance(value, str):
        raise ValueError(f"status {value!r} is not a word")
    return Status(value)


def _array_digest(values: Any) -> str:
    """SHA-256 (hex) of an array's kind, shape and canonical little-endian bytes (booleans
    as bytes, integers as int64, floats as float64 with one NaN), so that a NetCDF round
    trip keeps it and any changed element, type or shape changes it."""
    a = np.asarray(values)
    kind = a.dtype.kind
    if kind == "b":
        a = a.astype(np.uint8)
    elif kind in "iu":
        a = a.astype("<i8")
    elif kind == "f":
        a = a.astype("<f8")
        a = np.where(np.isnan(a), np.nan, a)
    else:
        raise _Invalid(f"has a variable of type {a.dtype} (numbers expected)")
    h = hashlib.sha256(f"{kind}:{a.shape}:".encode())
    h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def _attrs_digest(attrs: dict[str, Any]) -> str:
    """SHA-256 (hex) of the attributes the result is rebuilt from (:data:`_CONTENT_ATTRS`)."""
    content = {k: str(attrs.get(k, "")) for k in _CONTENT_ATTRS}
    return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()


def _checksums(ds) -> str:
    """The ``checksums`` attribute of ``ds``: SHA-256 of every variable and of the content
    attributes, as JSON."""
    return json.dumps({"algorithm": "sha256",
                       "variables": {k: _array_digest(ds[k].values) for k in _VARIABLES},
                       "attributes": _attrs_digest(ds.attrs)}, sort_keys=True)


def is_branches_dataset(ds) -> bool:
    """Whether ``ds`` claims to be a branches dataset (its ``format`` attribute, or the
    ``branches_meta`` attribute of a file written before the format was stored); whether it
    is a sound one is :func:`check_branches_dataset`'s question.

    Examples
    --------
    >>> import xarray as xr
    >>> is_branches_dataset(xr.Dataset(attrs={"format": BRANCHES_FORMAT}))
    True
    """
    return ds.attrs.get("format") == BRANCHES_FORMAT or "branches_meta" in ds.attrs


@dataclass
class Branch:
    r"""One branch: per-point parameter values, states and observables.

    Attributes
    ----------
    kind : str
        ``"twisted"``, ``"modulated"`` ($\sigma = 0$ equilibria) or ``"oscillating"``
        (rotating waves, periodic orbits).
    mode : int or None
        The mode the branch bifurcated in (``None`` for the twisted state).
    values : ndarray, shape (points,)
        The parameter at each point.
    states : ndarray, shape (points, N)
        The deviation $v$ from the target at each point.
    r : ndarray, shape (points,)
        The amplitude $r$ of the leading term.
    stable : bool ndarray, shape (points,)
        Linear (or Floquet) stability.
    max_re : ndarray, shape (points,)
        The largest real part of the spectrum.
    speed : ndarray or None
        The co-moving speed $c$ of oscillating states (``None`` for equilibria).
    period : ndarray or None
        The period $1/(\ell |c|)$ of the oscillation (``None`` for equilibria).
    status : Status
        How the branch ended.
    message : str
        Why, in words.

    Examples
    --------
    >>> import numpy as np
    >>> b = Branch("twisted", None, np.array([0.6, 0.5, 0.4]), np.zeros((3, 4)), np.zeros(3),
    ...            np.array([True, True, False]), np.array([-0.1, -0.05, 0.02]))
    >>> len(b), b.status.value
    (3, 'success')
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

    Attributes
    ----------
    kind : str
        ``"pitchfork"`` or ``"hopf"`` for the crossings of the twisted state (with the critical
        ``mode``); ``"fold"``, ``"branch-point"``, ``"hopf"``, ``"torus"`` or
        ``"period-doubling"`` on a bifurcating branch.
    value : float
        The parameter at the event.
    branch : int
        Index of the branch in :attr:`Branches.branches`.
    mode : int or None
        The critical mode.
    r : float or None
        The amplitude there.

    Examples
    --------
    >>> ev = Event("hopf", 0.25, 0, mode=1)
    >>> ev.kind, ev.value, ev.mode
    ('hopf', 0.25, 1)
    """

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

    Returned by :func:`continuation`; ``save`` writes it as NetCDF and :func:`open_branches`
    reads it back. ``special_points()`` lists the events and user points as the labelled
    table of ``twistkit continue`` (BP, LP, HB, PD, TR, UZ).

    Attributes
    ----------
    parameter : str
        The continuation parameter (``"b1"``, ``"sigma"``, ...).
    model : str
        ``"km"`` (network) or ``"cl"`` (continuum limit).
    branches : list of Branch
        The twisted state's branch first, then the branches switched onto.
    events : list of Event
        Located bifurcations.
    points : list of UserPoint
        Points at user values of the parameter (``UZ``).
    params : dict
        The fixed parameters.
    messages : list of str
        Notes of the run.

    Examples
    --------
    >>> import numpy as np
    >>> b = Branch("twisted", None, np.array([0.6, 0.5]), np.zeros((2, 4)), np.zeros(2),
    ...            np.array([True, False]), np.array([-0.1, 0.05]))
    >>> res = Branches(parameter="b1", model="cl", branches=[b],
    ...                events=[Event("hopf", 0.55, 0, mode=1)])
    >>> res.to_dict()["branches"][0]["kind"]
    'twisted'
    >>> [(p.label, p.value, p.stability) for p in res.special_points()]
    [('HB', 0.55, 'stable -> unstable')]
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

    def special_points(self) -> list[Any]:
        """The events and user points as labelled rows (BP, LP, HB, PD, TR, UZ), sorted
        by branch and parameter: :func:`twistkit.continuation.table.special_points`."""
        from twistkit.continuation.table import special_points

        return special_points(self)

    def diagnostics(self) -> list[str]:
        """The run's notes in words, each once
        (:func:`twistkit.continuation.table.diagnostics`)."""
        from twistkit.continuation.table import diagnostics

        return diagnostics(self)

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of ``twistkit continue --json``; ``special_points`` holds the
        rows of :meth:`special_points` (the table of the text output)."""
        def lst(a):
            return None if a is None else [float(x) for x in a]

        return {
            "parameter": self.parameter,
            "model": self.model,
            "linear_algebra": str(self.params.get("linear_algebra", "dense")),
            "branches": [
                {"kind": b.kind, "values": lst(b.values), "r": lst(b.r),
                 "stable": [bool(s) for s in b.stable], "speed": lst(b.speed),
                 "period": lst(b.period)}
                for b in self.branches
            ],
            "events": [{"kind": e.kind, "value": float(e.value), "branch": e.branch,
                        "mode": e.mode} for e in self.events],
            "points": [asdict(p) for p in self.points],
            "special_points": [p.to_dict() for p in self.special_points()],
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
                "branch": ("point", np.concatenate(
                    [np.full(len(b), i) for i, b in enumerate(self.branches)])
                    if self.branches else np.zeros(0)),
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
            "format": BRANCHES_FORMAT,
            "parameter": self.parameter, "model": self.model,
            "branches_meta": json.dumps(meta),
            "events": json.dumps([asdict(e) for e in self.events]),
            "points": json.dumps([asdict(p) for p in self.points]),
            "messages": json.dumps(self.messages),
        })
        ds.attrs["checksums"] = _checksums(ds)
        return ds

    @classmethod
    def from_xarray(cls, ds) -> Branches:
        """Inverse of :meth:`to_xarray`, after :func:`check_branches_dataset` (a
        :class:`BranchesFileError` naming ``ds`` if the dataset is not a sound one)."""
        return _from_checked(ds, "ds", "<Dataset>")

    def save(self, path: str | os.PathLike) -> Path:
        """Write ``path / branches.nc`` atomically, sealed with checksums (:meth:`to_xarray`).

        ``path`` is a directory (created if missing; :func:`save_location` refuses a name
        ending in ``.nc`` or an existing file); returns the file written.
        """
        return write_netcdf(self.to_xarray(), save_location(path))


def save_location(path: str | os.PathLike, name: str = "path") -> Path:
    """The file :meth:`Branches.save` writes for the directory ``path``: ``path/branches.nc``.

    The output is always a directory holding ``branches.nc``: a ``path`` ending in ``.nc``
    (a file name, not a directory) or naming an existing file is refused with a
    :class:`~twistkit.errors.ParameterError` naming ``name``.

    Examples
    --------
    >>> save_location("out").as_posix()
    'out/branches.nc'
    >>> save_location("out/b.nc")
    Traceback (most recent call last):
    ...
    twistkit.errors.ParameterError: path = 'out/b.nc' is a file name (ending in .nc), not a \
directory; allowed: a directory, into which branches.nc is written
    """
    allowed = f"a directory, into which {FILE_NAME} is written"
    p = Path(path)
    if p.suffix.lower() == ".nc":
        raise ParameterError(name, str(path), allowed,
                             "a file name (ending in .nc), not a directory")
    if p.exists() and not p.is_dir():
        raise ParameterError(name, str(path), allowed, "an existing file, not a directory")
    return p / FILE_NAME


def _json_attr(attrs: dict[str, Any], key: str, kind: type) -> Any:
    text = attrs.get(key)
    if not isinstance(text, str):
        raise _Invalid(f"inconsistent: attribute {key!r} is missing")
    try:
        value = json.loads(text)
    except json.JSONDecodeError:
        raise _Invalid(f"inconsistent: attribute {key!r} is not JSON") from None
    if not isinstance(value, kind):
        raise _Invalid(f"inconsistent: attribute {key!r} is not a JSON {kind.__name__}")
    return value


def _check_seal(ds) -> None:
    """The format and the checksums (the first questions: everything else is read only from
    a dataset whose bytes are the ones saved)."""
    attrs = ds.attrs
    if not is_branches_dataset(ds):
        raise _Invalid("not a branches file (no format or branches_meta attribute)")
    if "checksums" not in attrs:
        raise _Invalid("a branches file without checksums (written before branches files "
                       "carried them), so its contents cannot be trusted: re-run the "
                       "continuation to write it again")
    if attrs.get("format") != BRANCHES_FORMAT:
        raise _Invalid(f"of the unknown format {str(attrs.get('format'))[:40]!r} "
                       f"({BRANCHES_FORMAT} expected)")
    for k, dims in _VARIABLES.items():
        if k not in ds.variables:
            raise _Invalid(f"inconsistent: variable {k!r} is missing")
        if tuple(ds[k].dims) != dims:
            raise _Invalid(f"inconsistent: variable {k!r} has dimensions {tuple(ds[k].dims)}, "
                           f"not {dims}")
    sums = _json_attr(attrs, "checksums", dict)
    stored = sums.get("variables")
    if sums.get("algorithm") != "sha256" or not isinstance(stored, dict):
        raise _Invalid("damaged: its checksums attribute is not the one Branches.save writes")
    for k in _VARIABLES:
        if stored.get(k) != _array_digest(ds[k].values):
            raise _Invalid(f"damaged: the SHA-256 of variable {k!r} differs from the one "
                           "saved with it")
    if sums.get("attributes") != _attrs_digest(attrs):
        raise _Invalid("damaged: the SHA-256 of its attributes (branches_meta, events, "
                       "points, ...) differs from the one saved with them")


def _finite(name: str, a: np.ndarray, what: str = "finite") -> None:
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise _Invalid(f"inconsistent: {name} is not {what} at point {int(bad[0])}")


def _checked_meta(m: Any, i: int) -> dict[str, Any]:
    keys: dict[str, type | tuple[type, ...]] = {
        "kind": str, "mode": (int, type(None)), "status": str, "message": str, "has_speed": bool}
    if not isinstance(m, dict) or set(m) != set(keys):
        raise _Invalid(f"inconsistent: entry {i} of branches_meta does not have the keys "
                       f"{', '.join(keys)}")
    for k, kind in keys.items():
        if not isinstance(m[k], kind) or (k == "mode" and isinstance(m[k], bool)):
            raise _Invalid(f"inconsistent: {k} of branch {i} is {m[k]!r}")
    if isinstance(m["mode"], int) and m["mode"] < 1:
        raise _Invalid(f"inconsistent: mode of branch {i} is {m['mode']!r} (>= 1 expected)")
    try:
        stored_status(m["status"])
    except ValueError:
        raise _Invalid(f"inconsistent: branch {i} has the unknown status {m['status']!r} "
                       f"(one of {', '.join(s.value for s in Status)})") from None
    return m


def _number(x: Any, finite: bool = True) -> bool:
    ok = isinstance(x, int | float) and not isinstance(x, bool)
    return ok and (not finite or math.isfinite(x))


def _check_records(attrs: dict[str, Any], nbranches: int) -> None:
    """Events and user points: their fields, on existing branches, finite, ``r >= 0``."""
    for e in _json_attr(attrs, "events", list):
        if not isinstance(e, dict) or set(e) != {"kind", "value", "branch", "mode", "r"}:
            raise _Invalid("inconsistent: an event does not have the fields of Event")
        if not (isinstance(e["kind"], str) and _number(e["value"])
                and isinstance(e["branch"], int) and 0 <= e["branch"] < nbranches
                and (e["r"] is None or (_number(e["r"]) and e["r"] >= 0))
                and (e["mode"] is None or isinstance(e["mode"], int))):
            raise _Invalid(f"inconsistent: event {e!r} (its branch, value or r)"[:200])
    fields = {"branch", "value", "r", "stable", "speed", "period", "max_re"}
    for u in _json_attr(attrs, "points", list):
        if not isinstance(u, dict) or set(u) != fields:
            raise _Invalid("inconsistent: a user point does not have the fields of UserPoint")
        if not (isinstance(u["branch"], int) and 0 <= u["branch"] < nbranches
                and _number(u["value"]) and _number(u["r"]) and u["r"] >= 0
                and isinstance(u["stable"], bool) and _number(u["max_re"], finite=False)
                and all(u[k] is None or _number(u[k], finite=False)
                        for k in ("speed", "period"))):
            raise _Invalid(f"inconsistent: user point {u!r} (its branch, value or r)"[:200])
    messages = _json_attr(attrs, "messages", list)
    if not all(isinstance(m, str) for m in messages):
        raise _Invalid("inconsistent: messages are not all strings")


def check_branches_dataset(ds) -> None:
    """Check that ``ds`` is a sound branches dataset (:meth:`Branches.to_xarray`).

    In this order: the ``format`` attribute (a dataset with ``branches_meta`` but without
    checksums was written before they were stored, and is refused), every variable with its
    dimensions, the SHA-256 of every variable and of the content attributes against those
    stored at saving, then the contents: ``branches_meta`` a list of branch records with
    known statuses, the ``branch`` index of every point naming one of them and every branch
    having points (no branch dropped, none added), ``value``, ``r`` and ``state`` finite,
    ``r >= 0``, speeds exactly on the branches that have them, events and user points on
    existing branches with ``r >= 0``, and a known continuation parameter.

    Raises
    ------
    ValueError
        With what is wrong, in words (:func:`open_branches` makes it a
        :class:`BranchesFileError` naming the path).

    Examples
    --------
    >>> import numpy as np
    >>> b = Branch("twisted", None, np.array([0.6]), np.zeros((1, 3)), np.zeros(1),
    ...            np.array([True]), np.array([-0.1]))
    >>> ds = Branches("b1", "km", [b]).to_xarray()
    >>> check_branches_dataset(ds)
    >>> ds["r"][0] = -1.0
    >>> check_branches_dataset(ds)
    Traceback (most recent call last):
    ...
    ValueError: damaged: the SHA-256 of variable 'r' differs from the one saved with it
    """
    try:
        _check(ds)
    except _Invalid as err:
        raise ValueError(str(err)) from None


def _check(ds) -> list[dict[str, Any]]:
    _check_seal(ds)
    attrs = ds.attrs
    meta = [_checked_meta(m, i)
            for i, m in enumerate(_json_attr(attrs, "branches_meta", list))]
    if not isinstance(attrs.get("parameter"), str) or attrs["parameter"] not in PARAMETERS:
        raise _Invalid(f"inconsistent: the parameter {str(attrs.get('parameter'))[:40]!r} "
                       f"is not one of {', '.join(PARAMETERS)}")
    if not isinstance(attrs.get("model"), str):
        raise _Invalid("inconsistent: attribute 'model' is missing")
    _json_attr(attrs, "params", dict)
    bidx = ds["branch"].values
    if bidx.dtype.kind not in "iu":
        raise _Invalid("inconsistent: the branch index of the points is not an integer")
    if bidx.size and (bidx.min() < 0 or bidx.max() >= len(meta)):
        raise _Invalid(f"inconsistent: points of branch {int(bidx.max())} but "
                       f"{len(meta)} branches in branches_meta")
    empty = np.flatnonzero(np.bincount(bidx, minlength=len(meta)) == 0)
    if empty.size:
        raise _Invalid(f"inconsistent: branch {int(empty[0])} of branches_meta has no points")
    _finite("value", ds["value"].values)
    r = ds["r"].values
    _finite("r", r)
    neg = np.flatnonzero(r < 0)
    if neg.size:
        raise _Invalid(f"inconsistent: r is negative at point {int(neg[0])}")
    bad = np.flatnonzero(~np.isfinite(ds["state"].values).all(axis=1))
    if bad.size:
        raise _Invalid(f"inconsistent: state is not finite at point {int(bad[0])}")
    if ds["stable"].values.dtype.kind != "b":
        raise _Invalid("inconsistent: stable is not boolean")
    speed = ds["speed"].values
    for i, m in enumerate(meta):
        has = np.isfinite(speed[bidx == i])
        if (m["has_speed"] and not has.all()) or (not m["has_speed"] and has.any()):
            raise _Invalid(f"inconsistent: the speeds of branch {i} do not match its "
                           "has_speed")
    _check_records(attrs, len(meta))
    return meta


def _from_checked(ds, name: str, where: str) -> Branches:
    """:class:`Branches` of ``ds`` after :func:`_check` (a :class:`BranchesFileError`
    naming ``name`` with the value ``where`` if it fails)."""
    try:
        meta = _check(ds)
    except _Invalid as err:
        raise BranchesFileError(name, where, str(err)) from None
    bidx = ds["branch"].values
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
    attrs = ds.attrs
    return Branches(
        parameter=attrs["parameter"], model=attrs["model"], branches=branches,
        events=[Event(**e) for e in json.loads(attrs["events"])],
        points=[UserPoint(**p) for p in json.loads(attrs["points"])],
        params=json.loads(attrs["params"]), messages=json.loads(attrs["messages"]),
    )


def open_branches(path: str | os.PathLike, *, name: str = "path") -> Branches:
    """Read and check branches saved by :meth:`Branches.save` (a ``.nc`` file or the
    directory holding ``branches.nc``).

    Every reader of branches files goes through here.  The file must be a regular file
    that fits in memory, a NetCDF file, and a sound branches dataset
    (:func:`check_branches_dataset`: format, checksums, consistent contents).

    Parameters
    ----------
    path : str or path
        The file or its directory.
    name : str
        The parameter the path was given as, named by the error (default ``"path"``).

    Returns
    -------
    Branches
        The branches, events and user points saved.

    Raises
    ------
    BranchesFileError
        One line naming ``name``: the path is missing, not a regular file, not NetCDF, not
        a branches file, without checksums (written before they were stored: re-run the
        continuation), damaged (a checksum differs) or inconsistent.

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
    given = str(path)
    path = Path(path)
    if path.is_dir():
        if not (path / FILE_NAME).exists():
            raise BranchesFileError(name, given, f"a directory without {FILE_NAME}")
        path = path / FILE_NAME
    try:
        st = path.stat()
    except FileNotFoundError:
        raise BranchesFileError(name, given, "missing (no such file)") from None
    except OSError as err:
        raise BranchesFileError(name, given, f"unreadable ({err.strerror or err})") from None
    if not stat.S_ISREG(st.st_mode):
        raise BranchesFileError(name, given, "not a regular file")
    require_memory(name, given, 2.0 * st.st_size, "reading the branches file")
    try:
        ds = open_dataset(path)
    except Exception as err:  # noqa: BLE001 - any reader failure means: not NetCDF
        raise BranchesFileError(name, given, f"not a NetCDF file ({type(err).__name__})"
                                ) from None
    return _from_checked(ds, name, given)
