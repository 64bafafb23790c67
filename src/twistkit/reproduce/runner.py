"""Run the reproduction's simulations on Dask, with a per-run cache in the output folder.

Every :class:`~twistkit.reproduce.experiments.RunSpec` is simulated by :func:`execute` (a
plain function, so any Dask worker with twistkit installed can run it) and the compact result
is written atomically to ``DIR/cache/runs/<key>.npz``, ``key`` being a hash of every parameter
that affects the result.  A rerun loads finished runs from the cache and computes only the
missing ones, so an interrupted reproduction resumes where it stopped.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from twistkit.io import json_default, to_json
from twistkit.reproduce.experiments import POINT_SAVE_FROM, RunSpec

__all__ = ["execute", "execute_into", "warm_kernels", "submit_warm_up", "local_writes", "RunCache",
           "submit_runs", "sample_nodes", "dataset_to_npz", "dataset_from_npz", "CACHE_FORMAT"]


def sample_nodes(n: int) -> np.ndarray:
    """Every 100th node from the 50th for ``n = 1000``
    (:func:`twistkit.viz.simulation.sample_nodes`)."""
    from twistkit.viz.simulation import sample_nodes as _s

    return _s(n)


def execute(spec: RunSpec):
    """Simulate one run and return its compact ``xarray.Dataset``.

    Built by the shared converter :meth:`twistkit.simulate.SimulationResult.to_dataset`
    without the full phase history ``u(time, node)`` and without ``order_parameter(time)``
    (no figure or claim reads them; their final values are in the summary): the
    leading-term fit eq. (28) over time (``r``, ``psi``, ``Omega_t``) and
    ``max_deviation`` (from the target orbit); added here are ``u_final(node)`` (float64)
    and ``shape_deviation`` (``max_k |v_k - mean v|``, the distance from the nearest member
    of the twisted family eq. (10)) over time; for ``store="trajectory"`` also
    ``u_hist(time, hist_node)`` at the sampled nodes and ``u_frames(frame, node)``
    (float32, about ``spec.frames`` times) for the space-time plots.  The run's summary,
    spec and parameters are attributes.
    """
    from twistkit.experiments.simulate import simulate
    from twistkit.io import provenance
    from twistkit.params import Params, RunSettings
    from twistkit.solve.options import BuildPolicy

    params = Params(n=spec.n, q=spec.q, kappa=spec.kappa, sigma=spec.sigma, b1=spec.b1,
                    b3=spec.b3, target=spec.target)
    # a point run keeps t = 0 and the last 20 %: the same steps and the same bits there,
    # without the dense output of the steps before (RunSettings.save_from)
    save_from = POINT_SAVE_FROM * spec.t_end if spec.store == "point" else 0.0
    settings = RunSettings(t_end=spec.t_end, save_every=spec.save_every, seed=spec.seed,
                           method=spec.method, rtol=spec.rtol, atol=spec.atol,
                           save_from=save_from)
    t0 = time.perf_counter()
    # with an empty cache the first run of every worker compiles with numba; building the
    # native library on top (seconds, :mod:`twistkit.solve.kernels._native`) would only help
    # later processes, so it is left to `twistkit warmup` or a later simulation
    res = simulate(params, settings, raise_on_failure=False,
                   build=BuildPolicy(build_native=False))
    wall = time.perf_counter() - t0
    ds = res.to_dataset(phases=False, order_parameter=False)
    # the phases computed once by the result (read-only; the dataset gets copies)
    t, u = ds["time"].values, res.u
    # max_k |v_k - mean v| with v = u - 2 pi q k / n: computed by the fit, in the same pass
    shape_dev = np.array(res.fit().spread, dtype=float).reshape(len(t))
    ds["u_final"] = ("node", u[-1].copy())
    ds["shape_deviation"] = ("time", shape_dev)
    if spec.store == "trajectory":
        hist = sample_nodes(spec.n)
        stride = max(1, int(math.ceil(len(t) / max(spec.frames, 2))))
        idx = np.unique(np.r_[np.arange(0, len(t), stride), len(t) - 1])
        ds = ds.assign_coords(hist_node=hist, frame_time=("frame", t[idx]))
        ds["u_hist"] = (("time", "hist_node"), u[:, hist - 1])
        ds["u_frames"] = (("frame", "node"), u[idx].astype(np.float32))
    # the summary that the dataset's attributes already hold (computing it again would fit
    # the whole history once more); the JSON round trip is exact (io.to_json)
    summary = json.loads(ds.attrs["summary"])
    summary["shape_deviation"] = float(shape_dev[-1]) if len(shape_dev) else None
    summary["wall_s"] = round(wall, 4)
    ds.attrs.update(provenance(spec={k: v for k, v in spec.__dict__.items() if k != "extra"},
                               summary=summary, params=params.to_dict(),
                               settings=settings.to_dict()))
    ds.attrs.update(key=spec.key(), q=spec.q, n=spec.n, kappa=spec.kappa, sigma=spec.sigma,
                    b1=spec.b1, b3=spec.b3, Omega_D=res.problem.Omega_D, target=spec.target,
                    status=res.solution.status.name.lower(), wall_s=wall)
    return ds


@contextlib.contextmanager
def local_writes() -> Iterator[None]:
    """Write NetCDF files without a Dask-cluster-wide lock.

    Under a ``distributed`` client (the reproduction's main process, or inside a task on a
    worker) xarray guards every HDF5 variable it writes with a ``distributed.Lock``, a round
    trip to the scheduler per variable (a large share of the time a run's write takes).  The data
    written here are NumPy arrays in memory, each file is written by one process under its
    own temporary name (:func:`twistkit.io.write_netcdf`), so the process-local HDF5 lock
    that xarray uses without a cluster suffices.  The files are the same.
    """
    import dask

    with dask.config.set(scheduler="synchronous"):
        yield


def warm_kernels(spec: RunSpec, *after: Any) -> float:
    """Compile (or load from numba's cache) the kernels that ``spec`` runs with, by a run of
    the same model to ``t = 2 save_every``; returns the seconds it took.

    The reproduction runs it on one worker before the simulations, so that with a fresh
    cache one process compiles and the others load the result instead of all compiling the
    same kernels at the same time.  It compiles only what the runs use (numba's serial
    DOP853 ``advance`` with dense output and the coupling kernels of its ``stage_rhs``,
    not the lean or threaded variants); the native library is not
    built on this critical path (:func:`execute`).  ``after``: results of tasks it must wait
    for (the parts of :func:`submit_warm_up`), not used.
    """
    from dataclasses import replace

    t0 = time.perf_counter()
    # a trajectory run keeps every output: one falls inside a step, as in the real runs, so
    # the dense-output integrator is what is compiled
    execute(replace(spec, t_end=2 * spec.save_every, store="trajectory"))
    return time.perf_counter() - t0


def submit_warm_up(client: Any, spec: RunSpec, split: bool) -> Any:
    """Submit :func:`warm_kernels` for ``spec``; the future of its result.

    ``split`` (workers of one machine, sharing numba's cache): the two parts of
    :mod:`twistkit.solve.kernels.parts` first, one on each of two workers, and
    :func:`warm_kernels` once both are in the cache: with an empty cache two workers compile
    at once, instead of one compiling while the other waits, and the simulations start
    sooner; with a warm cache each part only loads.
    """
    from twistkit.solve.kernels.parts import PARTS, compile_part

    workers = sorted(client.scheduler_info().get("workers", {}))
    if not split or len(workers) < 2:
        return client.submit(warm_kernels, spec, key="twistkit-warm-kernels", pure=False)
    parts = [client.submit(compile_part, name, key=f"twistkit-compile-{name}", pure=False,
                           workers=[w], allow_other_workers=True)
             for name, w in zip(PARTS, workers[:len(PARTS)], strict=True)]
    return client.submit(warm_kernels, spec, *parts, key="twistkit-warm-kernels", pure=False)


def execute_into(spec: RunSpec, root: str | None = None):
    """:func:`execute` ``spec`` and, if ``root`` is given, store it in ``RunCache(root)``.

    The task of the reproduction's embedded cluster: the worker that ran a simulation also
    writes its cache file (in parallel with the other workers, instead of one after the other
    in the client process).  Returns the run's ``Dataset``.
    """
    ds = execute(spec)
    if root is not None:
        RunCache(root).store(spec, ds)
    return ds


#: Format of the cached runs: bumped when :func:`dataset_to_npz` changes.
CACHE_FORMAT = 1


def dataset_to_npz(ds, path: str | os.PathLike) -> Path:
    """Write an in-memory ``xarray.Dataset`` of NumPy arrays to ``path`` (``.npz``), exactly.

    Every variable and coordinate is stored as the raw array (its bits and dtype); names,
    dimensions, the variables' and the dataset's attributes go into a JSON header stored as
    an array of bytes (no pickles: :func:`dataset_from_npz` loads with
    ``allow_pickle=False``).  An order of magnitude faster to write than NetCDF-4 through
    h5netcdf, which matters for the reproduction's run cache (one file per run).  Written
    atomically.

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np, xarray as xr
    >>> ds = xr.Dataset({"r": ("time", [0.1, 0.2], {"units": "1"})},
    ...                 coords={"time": [0.0, 1.0]}, attrs={"q": 2, "s": "x"})
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = dataset_to_npz(ds, pathlib.Path(tmp) / "run.npz")
    ...     back = dataset_from_npz(path)
    >>> back.identical(ds)
    True
    """
    import io as _io

    from twistkit.io import atomic_path

    arrays: dict[str, np.ndarray] = {}
    header: dict[str, Any] = {"format": CACHE_FORMAT, "attrs": dict(ds.attrs),
                              "coords": [], "data_vars": []}
    for kind, names in (("coords", list(ds.coords)), ("data_vars", list(ds.data_vars))):
        for i, name in enumerate(names):
            var = ds[name].variable
            key = f"{kind[0]}{i}"
            arrays[key] = np.ascontiguousarray(var.values)
            header[kind].append({"name": str(name), "key": key, "dims": list(var.dims),
                                 "attrs": dict(var.attrs)})
    # plain json (NaN stays NaN; to_json would make it null)
    text = json.dumps(header, default=json_default)
    arrays["header"] = np.frombuffer(text.encode(), dtype=np.uint8)
    path = Path(path)
    buf = _io.BytesIO()
    np.savez(buf, **arrays)  # type: ignore[arg-type]  # (numpy stubs: allow_pickle)
    with atomic_path(path, suffix=".npz.tmp") as tmp:
        tmp.write_bytes(buf.getvalue())
    return path


def dataset_from_npz(path: str | os.PathLike):
    """The ``xarray.Dataset`` written by :func:`dataset_to_npz` (in memory)."""
    import xarray as xr

    with np.load(path, allow_pickle=False) as z:
        header = json.loads(z["header"].tobytes().decode())
        if header.get("format") != CACHE_FORMAT:
            raise ValueError(f"{path}: cache format {header.get('format')!r}, "
                             f"not {CACHE_FORMAT}")
        coords = {c["name"]: xr.Variable(c["dims"], z[c["key"]], c["attrs"])
                  for c in header["coords"]}
        data = {v["name"]: xr.Variable(v["dims"], z[v["key"]], v["attrs"])
                for v in header["data_vars"]}
    return xr.Dataset(data, coords=coords, attrs=header["attrs"])


class RunCache:
    """Finished runs under ``root`` (``root/<key>.npz``, :func:`dataset_to_npz`), written
    atomically."""

    def __init__(self, root: str | os.PathLike):
        self.root = Path(root)

    def path(self, spec: RunSpec) -> Path:
        return self.root / f"{spec.key()}.npz"

    def has(self, spec: RunSpec) -> bool:
        return self.path(spec).is_file()

    def load(self, spec: RunSpec):
        return dataset_from_npz(self.path(spec))

    def store(self, spec: RunSpec, ds) -> Path:
        return dataset_to_npz(ds, self.path(spec))


def submit_runs(
    specs: list[RunSpec],
    cache: RunCache,
    client: Any,
    *,
    workers_write: bool = False,
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Load the runs of ``specs`` found in ``cache`` and submit the others to ``client``.

    Returns ``(loaded, futures)``, both by run key.  With ``workers_write`` (workers that
    share this file system, e.g. an embedded cluster) each worker writes the cache file of
    the run it computed (:func:`execute_into`); otherwise the caller stores the results
    (:meth:`RunCache.store`) as they arrive.  The longest runs are submitted first
    (``sigma != 0`` runs oscillate and take several times longer).
    """
    loaded: dict[str, Any] = {}
    todo = []
    for s in specs:
        if s.key() in loaded:
            continue
        if cache.has(s):
            try:
                loaded[s.key()] = cache.load(s)
                continue
            except Exception:  # unreadable (e.g. foreign) file: recompute it
                cache.path(s).unlink(missing_ok=True)
        todo.append(s)
    todo = list({s.key(): s for s in todo}.values())
    todo.sort(key=lambda s: (s.sigma == 0, -s.n))
    root = str(cache.root) if workers_write else None
    futures = {}
    for s in todo:
        futures[s.key()] = client.submit(execute_into, s, root, key=f"twistkit-run-{s.key()}",
                                         pure=False)
    return loaded, futures


def summary_of(ds) -> dict:
    """The run summary stored in a cached run's attributes."""
    import json

    return json.loads(ds.attrs["summary"])


def spec_json(spec: RunSpec) -> str:
    return to_json({k: v for k, v in spec.__dict__.items() if k != "extra"})
