"""The sweep store: one durable record per point, the configuration, the assembled dataset.

Layout of a store (a directory): ``sweep.json`` (the configuration, including the SHA-256
of the input files it names, and the configuration's SHA-256; a store of another
configuration is refused), ``points/p<index>.json`` (and ``.npy`` with ``save_final``), one
per finished point, written atomically with a checksum, and ``dataset.zarr``, written to a
temporary directory and renamed into place.

A stored record is used only when it proves itself: its checksum (a record without one is
not used), its identity (the index, the point's grid values and the configuration hash of
the plan), its schema and its values (:func:`validate_sweep_record`: finite where a
successful run gives finite values, within each variable's range), and, with
``save_final``, the SHA-256 of its final state's ``.npy`` bytes, which the record holds.
Anything else is reported (a warning naming the file and the fault) and recomputed, never
used (docs/reliability.md).
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from twistkit.errors import InputError
from twistkit.experiments.steady import SUMMARY_FIELDS
from twistkit.experiments.sweep.plan import SweepPlan, plan_from_config
from twistkit.io import (
    atomic_path,
    provenance,
    to_json,
    write_text_atomic,
    write_zarr,
)
from twistkit.solve.solution import Status


class StoreIdentity(Protocol):
    """What identifies a store: its configuration and the configuration's SHA-256 (a
    :class:`~twistkit.experiments.sweep.plan.SweepPlan`, or another experiment's plan)."""

    config: dict[str, Any]
    config_hash: str


__all__ = ["SweepStoreError", "STORE_FORMAT", "open_sweep", "open_store", "read_point",
           "write_point", "assemble", "write_dataset", "empty_record", "point_npy",
           "read_final", "validate_sweep_record", "record_checksum", "point_json",
           "discard_unused_store"]

STORE_FORMAT = "twistkit-sweep/1"

_FLOAT_FIELDS = ("r", "psi", "Omega_t", "max_deviation", "rms_deviation", "rotation_rate",
                 "rotation_period", "t_reached", "wall_s")
_LONG_NAMES = {
    "r": "leading-term amplitude r of eq. (27) at t_reached",
    "psi": "leading-term phase psi = atan2(c, s) at t_reached",
    "Omega_t": "mean deviation (Omega t) at t_reached",
    "max_deviation": "max_k |u_k - hat u_k| at t_reached",
    "rms_deviation": "sqrt of the mean over the saved times in [t_reached/2, t_reached] of "
                     "(1/n) sum_k (u_k - hat u_k)^2 (nan in stores written before it)",
    "oscillating": "psi rotates steadily (oscillating twisted state, Theorem thm:4b)",
    "rotation_rate": "rotation rate of psi (0 if not oscillating)",
    "rotation_period": "2 pi / |rotation rate| (nan if not oscillating)",
    "converged": "the stationarity test passed before t_max",
    "t_reached": "final time of the run",
    "nfev": "right-hand-side evaluations (-1: no record)",
    "wall_s": "wall-clock seconds of the point (the only non-deterministic variable)",
    "status": "success, solver_failed, diverged, nonfinite, max_steps, stiff, error, or "
              "missing",
    "message": "readable outcome of the point",
    "v_final": "final deviation from the target orbit u - hat u",
}


class SweepStoreError(InputError, ValueError):
    """The output store cannot be used (another configuration, not a sweep store, ...)."""


def empty_record(status: Status, message: str) -> dict[str, Any]:
    """A point record without results (``status`` error or missing)."""
    rec: dict[str, Any] = {k: float("nan") for k in _FLOAT_FIELDS}
    rec.update(oscillating=False, converged=False, nfev=-1, status=Status(status).value,
               message=message)
    return rec


def point_json(store: Path, index: int) -> Path:
    return store / "points" / f"p{index:07d}.json"


def point_npy(store: Path, index: int) -> Path:
    return store / "points" / f"p{index:07d}.npy"


def record_checksum(rec: dict[str, Any]) -> str:
    """SHA-256 of a point record without its ``checksum`` entry (canonical JSON)."""
    body = {k: v for k, v in rec.items() if k != "checksum"}
    return hashlib.sha256(json.dumps(body, sort_keys=True, allow_nan=True).encode()).hexdigest()


def write_point(store: Path, rec: dict[str, Any], v: np.ndarray | None) -> dict[str, Any]:
    """Write one point's record (with its checksum) and, optionally, its final state (whose
    SHA-256 the record holds as ``final_sha256``); return the record as written."""
    index = int(rec["index"])
    body = {k: val for k, val in rec.items() if k != "checksum"}
    if v is not None:
        buf = io.BytesIO()
        np.save(buf, np.asarray(v, dtype=float))
        data = buf.getvalue()
        with atomic_path(point_npy(store, index), suffix=".npy.tmp") as tmp:
            tmp.write_bytes(data)
        body["final_sha256"] = hashlib.sha256(data).hexdigest()
    body = json.loads(json.dumps(body, allow_nan=True))
    body["checksum"] = record_checksum(body)
    # The JSON record is written last: it is what marks the point as done.
    write_text_atomic(point_json(store, index), json.dumps(body, allow_nan=True))
    return body


#: Ranges of the float variables of a sweep record (where not NaN): ``(low, high)``.
_RANGES: dict[str, tuple[float, float]] = {
    "r": (0.0, math.inf),  # the leading-term amplitude 2 |(c, s)|, not an order parameter
    "psi": (-math.pi, math.pi),  # atan2
    "max_deviation": (0.0, math.inf),
    "rms_deviation": (0.0, math.inf),
    "rotation_period": (0.0, math.inf),
    "t_reached": (0.0, math.inf),
    "wall_s": (0.0, math.inf),
}
#: Variables a successful run gives as finite numbers (``rotation_period`` is NaN unless the
#: state oscillates).
_FINITE_ON_SUCCESS = ("r", "psi", "Omega_t", "max_deviation", "rms_deviation",
                      "rotation_rate", "t_reached", "wall_s")


def validate_sweep_record(rec: dict[str, Any]) -> None:
    """Check a sweep point record's schema and values; raise ``ValueError`` naming the fault.

    Schema: the float variables are numbers (``NaN`` allowed), ``oscillating`` and
    ``converged`` booleans, ``nfev`` an integer ``>= -1``, a known ``status`` and a string
    ``message``.  Values: each variable within its range (``r >= 0``, ``|psi| <= pi``, the
    deviations, times and the rotation period ``>= 0``); a successful point has finite
    values (and a finite positive rotation period when it oscillates); and
    ``r <= 2 max_deviation`` up to rounding (``r/2`` is the size of the deviation's
    projection on mode ``q``, at most its largest entry).
    """
    for k in _FLOAT_FIELDS:
        v = rec.get(k, "absent")
        if v is None or isinstance(v, bool) or not isinstance(v, int | float):
            raise ValueError(f"{k} is {str(v)[:40]!r}, not a number")
    for k in ("oscillating", "converged"):
        if not isinstance(rec.get(k), bool):
            raise ValueError(f"{k} is not true/false")
    nfev = rec.get("nfev")
    if isinstance(nfev, bool) or not isinstance(nfev, int) or nfev < -1:
        raise ValueError("nfev is not an integer >= -1")
    if rec.get("status") not in {s.value for s in Status}:
        raise ValueError(f"status {str(rec.get('status'))[:40]!r} is unknown")
    if not isinstance(rec.get("message"), str):
        raise ValueError("message is not a string")
    for k, (lo, hi) in _RANGES.items():
        v = float(rec[k])
        if not math.isnan(v) and not lo <= v <= hi:
            raise ValueError(f"{k} = {v!r} is outside [{lo:g}, {hi:g}]")
    if rec["status"] != Status.SUCCESS.value:
        return
    for k in _FINITE_ON_SUCCESS:
        if not math.isfinite(float(rec[k])):
            raise ValueError(f"{k} = {rec[k]!r} is not finite in a successful point")
    if rec["oscillating"] and not math.isfinite(float(rec["rotation_period"])):
        raise ValueError("an oscillating point without a finite rotation period")
    if nfev < 0:
        raise ValueError("a successful point without evaluations")
    r, dev = float(rec["r"]), float(rec["max_deviation"])
    if r > 2.0 * dev + 1e-9 * (1.0 + dev + abs(float(rec["Omega_t"]))):
        raise ValueError(f"r = {r!r} exceeds twice max_deviation = {dev!r}")


def read_point(store: Path, index: int,
               validate: Callable[[dict[str, Any]], Any] | None = None, *,
               expect: dict[str, Any] | None = None) -> dict[str, Any] | None:
    """The record of point ``index``, or ``None`` if there is none or it is damaged.

    A record is used only if it is a JSON object of this index with a matching checksum,
    whose entries equal those of ``expect`` (e.g. the point's grid values and the
    configuration hash) and which passes ``validate`` (a callable raising ``KeyError``,
    ``TypeError`` or ``ValueError`` on a bad record).  A damaged record is reported by a
    warning and treated as missing, so it is recomputed.
    """
    path = point_json(store, index)
    try:
        rec = json.loads(path.read_bytes().decode("utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        return _damaged(path, f"unreadable ({type(err).__name__})")
    if not isinstance(rec, dict):
        return _damaged(path, f"a JSON {type(rec).__name__}, not an object")
    if rec.get("index") != index or isinstance(rec.get("index"), bool):
        return _damaged(path, f"index {str(rec.get('index'))[:20]!r}, not {index}")
    if "checksum" not in rec:
        return _damaged(path, "no checksum")
    if rec["checksum"] != record_checksum(rec):
        return _damaged(path, "checksum mismatch (altered)")
    for key, want in (expect or {}).items():
        if rec.get(key) != want:
            return _damaged(path, f"{key} {str(rec.get(key))[:60]!r}, not the plan's "
                            f"{str(want)[:60]!r}")
    if validate is not None:
        try:
            validate(rec)
        except (KeyError, TypeError, ValueError) as err:
            return _damaged(path, str(err) or type(err).__name__)
    return rec


def _damaged(path: Path, reason: str) -> dict[str, Any] | None:
    """Warn that a point file is damaged; return ``None`` (the record is not used)."""
    warnings.warn(f"{path}: damaged point record ({reason}); ignored, it is recomputed on a "
                  "rerun", stacklevel=3)
    return None


def read_final(store: Path, index: int, size: int,
               sha256: str | None = None) -> np.ndarray | None:
    """The stored final state of point ``index`` (``size`` floats), or ``None`` if it is
    missing or damaged: its bytes must have the SHA-256 ``sha256`` its record holds (a
    record without one is not trusted) and hold a float array of shape ``(size,)``."""
    path = point_npy(store, index)
    if not path.exists():
        return None
    if sha256 is None:
        _damaged(path, "final state without a checksum in its record")
        return None
    try:
        if path.stat().st_size > 4096 + 8 * size:  # the header and size floats
            _damaged(path, "final state larger than its shape")
            return None
        data = path.read_bytes()
    except OSError as err:
        _damaged(path, f"unreadable final state ({type(err).__name__})")
        return None
    if hashlib.sha256(data).hexdigest() != sha256:
        _damaged(path, "final state checksum mismatch (altered)")
        return None
    try:
        v = np.load(io.BytesIO(data), allow_pickle=False)
    except (OSError, ValueError, EOFError) as err:
        _damaged(path, f"unreadable final state ({type(err).__name__})")
        return None
    if v.shape != (size,) or v.dtype.kind != "f":
        _damaged(path, f"final state of shape {v.shape} and dtype {v.dtype}, not ({size},) "
                 "floats")
        return None
    if not np.all(np.isfinite(v)):
        _damaged(path, "final state not finite")
        return None
    return v


def read_store_config(store: Path) -> dict[str, Any] | None:
    path = store / "sweep.json"
    if not path.exists():
        return None
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise SweepStoreError(f"{store}: unreadable sweep.json ({err})") from None


def discard_unused_store(store: Path, created: bool, computed: int) -> None:
    """Remove ``store`` if this call ``created`` it and ``computed`` nothing into it (the
    scheduler could not be reached: a mistyped address leaves nothing behind).

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp()) / "s"
    >>> (d / "points").mkdir(parents=True)
    >>> discard_unused_store(d, created=True, computed=0)
    >>> d.exists()
    False
    """
    if created and computed == 0:
        import shutil

        shutil.rmtree(store, ignore_errors=True)


def open_store(store: Path, plan: StoreIdentity) -> None:
    """Create the store or check that it belongs to this configuration."""
    if store.exists() and not store.is_dir():
        raise SweepStoreError(f"out {str(store)!r} exists and is not a directory")
    meta = read_store_config(store) if store.exists() else None
    if meta is None:
        if store.exists() and any(store.iterdir()):
            raise SweepStoreError(
                f"out {str(store)!r} is a non-empty directory that is not a twistkit sweep store"
            )
        (store / "points").mkdir(parents=True, exist_ok=True)
        write_text_atomic(
            store / "sweep.json",
            json.dumps({"config_hash": plan.config_hash, "config": plan.config}, indent=2),
        )
        return
    if meta.get("config_hash") != plan.config_hash:
        old = meta.get("config", {})
        diff = sorted(k for k in set(old) | set(plan.config) if old.get(k) != plan.config.get(k))
        raise SweepStoreError(
            f"out {str(store)!r} holds a sweep with a different configuration "
            f"(differs in: {', '.join(diff) or 'hash'}); use another store or remove it"
        )
    (store / "points").mkdir(parents=True, exist_ok=True)


def assemble(store: Path, plan: SweepPlan, records: dict[int, dict[str, Any]]):
    import xarray as xr

    shape = plan.shape
    size = plan.size
    missing = empty_record(Status.MISSING, Status.MISSING.message)
    full = [records.get(i) or missing for i in range(size)]
    dims = plan.names
    data: dict[str, Any] = {}
    for k in SUMMARY_FIELDS:
        col = [rec.get(k) for rec in full]
        if k in _FLOAT_FIELDS:
            arr = np.array([np.nan if v is None else float(v) for v in col], float)
        elif k in ("oscillating", "converged"):
            arr = np.array([bool(v) for v in col], bool)
        elif k == "nfev":
            arr = np.array([-1 if v is None else int(v) for v in col], np.int64)
        else:
            arr = np.array([str(v) for v in col], dtype=object)
        data[k] = (dims, arr.reshape(shape), {"long_name": _LONG_NAMES[k]})
    coords: dict[str, Any] = {k: plan.values[k] for k in dims}
    if plan.config["save_final"]:
        p0 = plan.params[0]
        npts = plan.model.size(p0)
        space = plan.model.space()
        vf = np.full((size, npts), np.nan)
        for i, rec in records.items():
            if rec.get("status") != Status.MISSING:
                v = read_final(store, i, npts, rec.get("final_sha256"))
                if v is not None:
                    vf[i] = v
        data["v_final"] = (dims + (space,), vf.reshape(shape + (npts,)),
                           {"long_name": _LONG_NAMES["v_final"]})
        coords[space] = plan.model.build(p0).coords()[space]
    counts = {s.value: int(sum(1 for r in full if r["status"] == s)) for s in Status}
    attrs: dict[str, Any] = provenance(
        config=plan.config,
        config_hash=plan.config_hash,
        sweep_dims=list(dims),
        status_counts=counts,
    )
    attrs.update(
        model=plan.config["model"],
        graph=plan.config["graph"] if isinstance(plan.config["graph"], str)
        else to_json(plan.config["graph"]),
        complete=int(counts["missing"] == 0),
        **{f"base_{k}": v for k, v in plan.config["base_params"].items() if v is not None
           and k not in dims},
    )
    return xr.Dataset(data, coords=coords, attrs=attrs)


def write_dataset(ds, store: Path) -> Path:
    return write_zarr(ds, store / "dataset.zarr")


def load_zarr(path: Path):
    import xarray as xr

    with xr.open_zarr(path, consolidated=False) as ds:
        ds = ds.load()
    for k in ("status", "message"):
        if k in ds:
            ds[k] = ds[k].astype(object)
    return ds


def open_sweep(path: str | os.PathLike):
    """Open a sweep store written by :func:`run_sweep` (or ``twistkit sweep``).

    Returns the assembled dataset; for an unfinished sweep, the dataset assembled from the
    finished points, the others having ``status = "missing"`` (and ``attrs["complete"] = 0``).

    Parameters
    ----------
    path : str or path
        The sweep's directory (holding ``sweep.json``), or its ``dataset.zarr``.

    Returns
    -------
    xarray.Dataset
        One entry per grid point (dimensions: the swept names), with provenance attributes.

    Raises
    ------
    SweepStoreError
        If ``path`` is not a sweep store.

    Examples
    --------
    >>> import tempfile, pathlib, twistkit as tk
    >>> ex = tk.Execution(processes=False, workers=1, progress=False)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     out = pathlib.Path(tmp) / "s.sweep"
    ...     _ = tk.run_sweep(tk.Params(n=50, q=1, kappa=0.3, b3=0.5),
    ...                      tk.RunSettings(t_end=20), {"b1": [0.3, 0.6]}, out, execution=ex)
    ...     ds = tk.open_sweep(out)
    >>> ds["b1"].values.tolist(), [str(s) for s in ds["status"].values]
    ([0.3, 0.6], ['success', 'success'])
    """
    store = Path(path)
    if (store / "zarr.json").exists():  # a dataset.zarr itself
        return load_zarr(store)
    meta = read_store_config(store)
    if meta is None:
        raise SweepStoreError(f"{str(store)!r} is not a twistkit sweep store (no sweep.json)")
    final = store / "dataset.zarr"
    if final.exists():
        return load_zarr(final)
    plan = plan_from_config(meta["config"])
    records = {i: r for i in range(plan.size)
               if (r := read_point(store, i, validate_sweep_record,
                                   expect=plan.identity(i))) is not None}
    return assemble(store, plan, records)
