"""The sweep store: one durable record per point, the configuration, the assembled dataset.

Layout of a store (a directory): ``sweep.json`` (the configuration, including the SHA-256
of the input files it names, and the configuration's SHA-256; a store of another
configuration is refused), ``points/p<index>.json`` (and ``.npy`` with ``save_final``), one
per finished point, written atomically with a checksum, and ``dataset.zarr``, written to a
temporary directory and renamed into place.  A point record that does not validate (bytes,
JSON, index, checksum, schema) or a damaged final state is reported and recomputed, never
used (docs/reliability.md).
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import numpy as np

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
           "read_final", "validate_sweep_record", "record_checksum"]

STORE_FORMAT = "twistkit-sweep/1"

_FLOAT_FIELDS = ("r", "psi", "Omega_t", "max_deviation", "rms_deviation", "rotation_rate",
                 "rotation_period", "t_reached", "wall_s")
_LONG_NAMES = {
    "r": "leading-term amplitude r of eq. (eqn:ss) at t_reached",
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
    "status": "success, solver_failed, nonfinite, max_steps, stiff, error, or missing",
    "message": "readable outcome of the point",
    "v_final": "final deviation from the target orbit u - hat u",
}


class SweepStoreError(ValueError):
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


def write_point(store: Path, rec: dict[str, Any], v: np.ndarray | None) -> None:
    """Write one point's record (with its checksum) and, optionally, its final state."""
    index = int(rec["index"])
    if v is not None:
        with atomic_path(point_npy(store, index), suffix=".npy.tmp") as tmp:
            with open(tmp, "wb") as fh:
                np.save(fh, np.asarray(v, dtype=float))
    body = {k: val for k, val in rec.items() if k != "checksum"}
    body = json.loads(json.dumps(body, allow_nan=True))
    body["checksum"] = record_checksum(body)
    # The JSON record is written last: it is what marks the point as done.
    write_text_atomic(point_json(store, index), json.dumps(body, allow_nan=True))


def validate_sweep_record(rec: dict[str, Any]) -> None:
    """Check a sweep point record against its schema; raise ``ValueError`` naming the fault."""
    for k in _FLOAT_FIELDS:
        v = rec.get(k, "absent")
        if v is not None and (isinstance(v, bool) or not isinstance(v, int | float)):
            raise ValueError(f"{k} is {str(v)[:40]!r}, not a number")
    for k in ("oscillating", "converged"):
        if not isinstance(rec.get(k), bool):
            raise ValueError(f"{k} is not true/false")
    nfev = rec.get("nfev")
    if isinstance(nfev, bool) or not isinstance(nfev, int):
        raise ValueError("nfev is not an integer")
    if rec.get("status") not in {s.value for s in Status}:
        raise ValueError(f"status {str(rec.get('status'))[:40]!r} is unknown")
    if not isinstance(rec.get("message"), str):
        raise ValueError("message is not a string")


def read_point(store: Path, index: int,
               validate: Callable[[dict[str, Any]], Any] | None = None) -> dict[str, Any] | None:
    """The record of point ``index``, or ``None`` if there is none or it is damaged.

    A record is used only if it is a JSON object of this index whose checksum (when it has
    one) matches and which passes ``validate`` (a
    callable raising ``KeyError``, ``TypeError`` or ``ValueError`` on a bad record).  A
    damaged record is reported by a warning and treated as missing, so it is recomputed.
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
    if "checksum" in rec and rec["checksum"] != record_checksum(rec):
        return _damaged(path, "checksum mismatch (altered)")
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


def read_final(store: Path, index: int, size: int) -> np.ndarray | None:
    """The stored final state of point ``index`` (``size`` floats), or ``None`` if it is
    missing or damaged (truncated, another shape, not a float array)."""
    path = point_npy(store, index)
    if not path.exists():
        return None
    try:
        v = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError) as err:
        _damaged(path, f"unreadable final state ({type(err).__name__})")
        return None
    if v.shape != (size,) or v.dtype.kind != "f":
        _damaged(path, f"final state of shape {v.shape} and dtype {v.dtype}, not ({size},) "
                 "floats")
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
                v = read_final(store, i, npts)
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
               if (r := read_point(store, i, validate_sweep_record)) is not None}
    return assemble(store, plan, records)
