"""Basin experiments over a product grid: one Dask task per point, durable and resumable.

Each point is a :func:`~twistkit.experiments.basin.run_basin` of its own, in a durable store
(one JSON file per finished point, a configuration hash refusing a mismatched store),
resumable after a kill like :mod:`twistkit.experiments.sweep`.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from twistkit.experiments.basin.options import BasinOptions
from twistkit.experiments.basin.result import BasinResult
from twistkit.experiments.basin.run import check_basin, check_ring, run_basin
from twistkit.experiments.cluster import ClusterError, Execution, cancelled_on_exit, dask_client
from twistkit.experiments.sweep.grid import normalise_grid
from twistkit.experiments.sweep.store import (
    SweepStoreError,
    discard_unused_store,
    open_store,
    read_point,
    read_store_config,
    write_point,
)
from twistkit.io import provenance, to_json
from twistkit.params import Params
from twistkit.progress import report

__all__ = ["GRID_NAMES", "STORE_FORMAT", "BasinGridResult", "open_basin_store",
           "run_basin_grid"]

#: Parameters a basin grid may sweep.
GRID_NAMES = ("b1", "b3", "kappa", "sigma", "spread", "n", "q")
STORE_FORMAT = "twistkit-basin/1"


@dataclass
class BasinGridResult:
    """Results of :func:`run_basin_grid`: one :class:`BasinResult` per grid point.

    Attributes
    ----------
    names : tuple of str
        The swept parameters (product grid in this order).
    values : dict of str to ndarray
        The values of each swept parameter.
    points : list of dict
        The parameter values of each point.
    results : list of BasinResult
        The results, in the same (C) order as ``points``.
    config_hash : str
        Digest of the configuration of the store.
    stats : dict
        Counts of computed and reused points.

    Examples
    --------
    >>> import numpy as np
    >>> g = BasinGridResult(("b1",), {"b1": np.array([0.1, 0.2])}, [], [])
    >>> g.names, g.results
    (('b1',), [])
    """

    names: tuple[str, ...]
    values: dict[str, np.ndarray]
    points: list[dict[str, Any]]
    results: list[BasinResult]
    config_hash: str = ""
    stats: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> list[dict[str, Any]]:
        """One ``--json`` object per point, with the point's parameter values."""
        return [{**pt, **res.summary()} for pt, res in
                zip(self.points, self.results, strict=True)]

    def target_fraction(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The target's basin fraction and its Wilson interval at every point (flat)."""
        tg = [r.target() for r in self.results]
        return (np.array([t["fraction"] for t in tg]), np.array([t["ci"][0] for t in tg]),
                np.array([t["ci"][1] for t in tg]))

    def to_dataset(self):
        """Per-point fractions over the grid dimensions (xarray), with provenance."""
        import xarray as xr

        shape = tuple(len(self.values[k]) for k in self.names)
        f, lo, hi = self.target_fraction()
        data = {
            "target_fraction": (self.names, f.reshape(shape)),
            "target_ci_lo": (self.names, lo.reshape(shape)),
            "target_ci_hi": (self.names, hi.reshape(shape)),
            "unclassified": (self.names, np.array([r.unclassified for r in self.results])
                             .reshape(shape)),
            "samples": (self.names, np.array([r.samples for r in self.results])
                        .reshape(shape)),
        }
        return xr.Dataset(data, coords={k: self.values[k] for k in self.names},
                          attrs=provenance(kind="basin-grid", config_hash=self.config_hash))


@dataclass
class _Plan:
    config: dict[str, Any]
    config_hash: str


def _grid_points(params: Params, options: BasinOptions,
                 grid: Mapping[str, Any] | Sequence[str]):
    """The grid's axes (parsed by :func:`twistkit.experiments.sweep.grid.normalise_grid`),
    and its points: their values, parameters and options."""
    values = normalise_grid(grid, names=GRID_NAMES)
    names = tuple(values)
    points, plist, olist = [], [], []
    for combo in itertools.product(*(values[k] for k in names)):
        pt = {k: (int(v) if k in ("n", "q") else float(v))
              for k, v in zip(names, combo, strict=True)}
        pch = {k: v for k, v in pt.items() if k != "spread"}
        p = params.replace(**pch) if pch else params
        o = options.replace(spread=pt["spread"]) if "spread" in pt else options
        check_ring(p)
        points.append(pt)
        plist.append(p)
        olist.append(o)
    return names, values, points, plist, olist


def _basin_task(index: int, params: Params, options: BasinOptions,
                threads: int) -> dict[str, Any]:
    res = run_basin(params, options, workers=threads)
    rec = res.to_record()
    rec["index"] = index
    return rec


def open_basin_store(path: str | os.PathLike) -> BasinGridResult:
    """Read a basin grid store (finished points only) as a :class:`BasinGridResult`.

    Parameters
    ----------
    path : str or os.PathLike
        The store written by :func:`run_basin_grid` (``twistkit basin --grid ... --out``).

    Returns
    -------
    BasinGridResult
        The finished points; a point still being computed is left out.

    Raises
    ------
    SweepStoreError
        ``path`` is not a basin store.

    Examples
    --------
    >>> import tempfile, twistkit as tk
    >>> out = tempfile.mkdtemp() + "/b.basin"
    >>> _ = run_basin_grid(tk.Params(n=20, q=1, kappa=0.1, b1=0.5, b3=0.5),
    ...                    BasinOptions(samples=2, init="paper"), {"spread": [0.5]}, out=out,
    ...                    execution=Execution(processes=False, workers=1))
    >>> g = open_basin_store(out)
    >>> g.names, [r.samples for r in g.results]
    (('spread',), [2])
    """
    store = Path(path)
    meta = read_store_config(store)
    if meta is None or meta.get("config", {}).get("format") != STORE_FORMAT:
        raise SweepStoreError(f"{str(store)!r} is not a twistkit basin store")
    cfg = meta["config"]
    params = Params(**cfg["base_params"])
    options = BasinOptions(**cfg["options"])
    names, values, points, _, _ = _grid_points(params, options, cfg["grid"])
    results, done_points = [], []
    for i, pt in enumerate(points):
        rec = read_point(store, i, BasinResult.from_record)
        if rec is not None:
            results.append(BasinResult.from_record(rec))
            done_points.append(pt)
    return BasinGridResult(names, values, done_points, results, meta["config_hash"])


def _run_points(store: Path, todo: list[int], plist: Sequence[Params],
                olist: Sequence[BasinOptions], digest: str, execution: Execution,
                records: dict[int, dict[str, Any]], progress: Any) -> None:
    """Run the points ``todo`` on Dask, writing each finished one to ``store``."""
    report(progress, 0, len(todo))
    with dask_client(execution, len(todo)) as client:
        from distributed import as_completed

        futures = [
            client.submit(_basin_task, i, plist[i], olist[i], execution.threads,
                          key=f"twistkit-basin-{digest[:16]}-{i}",
                          retries=execution.retries, pure=False)
            for i in todo
        ]
        with cancelled_on_exit(futures):
            for done, fut in enumerate(as_completed(futures), start=1):
                rec = fut.result()
                write_point(store, rec, None)
                records[int(rec["index"])] = rec
                fut.release()
                report(progress, done, len(todo))


def run_basin_grid(
    params: Params,
    options: BasinOptions,
    grid: Mapping[str, Any] | Sequence[str],
    *,
    out: str | os.PathLike,
    execution: Execution | None = None,
) -> BasinGridResult:
    """Basin experiments over a product grid, one Dask task per point, durable and resumable.

    Parameters
    ----------
    params, options
        The base point; ``grid`` varies ``b1 b3 kappa sigma n q`` (model) and ``spread``.
    grid : mapping or sequence of str
        ``{name: values}`` (a sequence or a ``"START:STOP:COUNT"`` / ``"V1,V2"`` string), or
        ``"NAME=SPEC"`` strings (:func:`twistkit.experiments.sweep.grid.parse_grid`).
    out : path
        The store: ``sweep.json`` (configuration and its SHA-256; a store of another
        configuration is refused with :class:`twistkit.experiments.sweep.SweepStoreError`) and
        ``points/p<index>.json``, one per finished point, written atomically.  A rerun of
        the same grid computes only the missing points.
    execution : Execution, optional
        As for :func:`twistkit.experiments.sweep.run_sweep` (embedded ``LocalCluster`` by
        default); ``threads`` are the threads per task sharing the point's samples, and
        ``progress`` receives ``(done, total)`` points computed now, as their Dask tasks
        finish (:func:`twistkit.progress.report`).

    Returns
    -------
    BasinGridResult

    Examples
    --------
    >>> import twistkit as tk, tempfile
    >>> p = tk.Params(n=20, q=1, kappa=0.1, b1=0.5, b3=0.5)
    >>> g = run_basin_grid(p, BasinOptions(samples=4, init="paper"), {"spread": [0.5, 1.0]},
    ...                    out=tempfile.mkdtemp() + "/s",
    ...                    execution=Execution(processes=False, workers=1))
    >>> [r.samples for r in g.results]
    [4, 4]
    """
    execution = execution or Execution()
    progress = execution.progress
    t_start = time.perf_counter()
    names, values, points, plist, olist = _grid_points(params, options, grid)
    for pp, oo in zip(plist, olist, strict=True):  # every point, before anything runs
        check_basin(pp, oo, execution.threads or 1)
    config = {
        "format": STORE_FORMAT,
        "base_params": params.to_dict(),
        "options": options.to_dict(),
        "grid": {k: values[k].tolist() for k in names},
        "graph": "ring",
    }
    config = json.loads(to_json(config))
    digest = hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()
    store = Path(out)
    created = not store.exists()
    open_store(store, _Plan(config, digest))
    records: dict[int, dict[str, Any]] = {}
    for i in range(len(points)):
        rec = read_point(store, i, BasinResult.from_record)
        if rec is not None:
            records[i] = rec
    reused = len(records)
    todo = [i for i in range(len(points)) if i not in records]
    if todo:
        try:
            _run_points(store, todo, plist, olist, digest, execution, records, progress)
        except ClusterError:
            discard_unused_store(store, created, len(records) - reused)
            raise
    results = [BasinResult.from_record(records[i]) for i in range(len(points))]
    stats = {"points": len(points), "computed": len(todo), "reused": reused,
             "path": str(store), "config_hash": digest,
             "wall_s": round(time.perf_counter() - t_start, 3)}
    return BasinGridResult(names, values, points, results, digest, stats)

