"""``reproduce``: every figure, the table and the claims of sections 3-6 into one folder.

Layout of the output folder ``DIR``::

    index.html            the report (self-contained: inline CSS, relative image links)
    claims.json           list of {id, statement, paper, ours, agrees, ...}
    table1.csv            Table 1 (tbl:4a): published against ours
    timings.json          wall time of every stage, counts of computed and reused runs
    figures/<fig>.png     one multi-panel figure per paper figure
    data/<fig>.nc         the data drawn in each figure (NetCDF)
    cache/runs/<key>.npz  finished simulations (reused by a rerun)

Everything is written atomically; a rerun with the same mode reuses the cached runs and the
figures whose inputs did not change.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import importlib
import io
import json
import math
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, is_dataclass, replace
from pathlib import Path
from types import ModuleType
from typing import Any

from twistkit.errors import ParameterError
from twistkit.experiments.cluster import Execution, dask_client, default_workers
from twistkit.io import atomic_path, provenance, to_json, write_netcdf, write_text_atomic
from twistkit.progress import ProgressArg, check_progress, report
from twistkit.reproduce import claims as claims_mod
from twistkit.reproduce.continued import continuation_version
from twistkit.reproduce.experiments import (
    MODES,
    Experiment,
    Mode,
    RunSpec,
    bifurcation_runs,
    experiments,
)
from twistkit.reproduce.experiments import trajectory_runs as _trajectory_runs
from twistkit.reproduce.figures import (
    bifurcation_branches,
    bifurcation_figure,
    fig_4a,
    trajectory_figure,
)
from twistkit.reproduce.runner import RunCache, local_writes, submit_runs, submit_warm_up

__all__ = ["reproduce", "load_theory", "TABLE1_FIELDS", "FIGURE_SCHEMA"]

#: Bumped when the drawing of figures changes (invalidates cached figures).
FIGURE_SCHEMA = 3
TABLE1_FIELDS = ("quantity", "kappa", "q", "published", "ours", "abs_diff", "flagged", "note",
                 "published_text")


@dataclass(frozen=True)
class TheoryModules:
    """The theory modules the report uses, and the figures drawn from them.

    Attributes
    ----------
    spectrum, normal_form, table1 : module
        :mod:`twistkit.theory.spectrum`, :mod:`twistkit.theory.normal_form`,
        :mod:`twistkit.theory.table1`.
    figures : module
        :mod:`twistkit.viz.theory`, the figures of sections 3 and 4.
    """

    spectrum: ModuleType
    normal_form: ModuleType
    table1: ModuleType
    figures: ModuleType


def load_theory() -> TheoryModules | None:
    """The theory modules the report needs, or ``None`` where one cannot be imported."""
    try:
        mods = {name: importlib.import_module(f"twistkit.theory.{name}")
                for name in ("spectrum", "normal_form", "table1")}
        return TheoryModules(**mods, figures=importlib.import_module("twistkit.viz.theory"))
    except ImportError:
        return None


def _row_dict(row) -> dict:
    if is_dataclass(row) and not isinstance(row, type):
        d = asdict(row)
    elif hasattr(row, "_asdict"):
        d = dict(row._asdict())
    elif isinstance(row, dict):
        d = dict(row)
    else:
        d = dict(zip(TABLE1_FIELDS, row, strict=False))
    return {k: d.get(k) for k in TABLE1_FIELDS}


def _hash(obj: Any) -> str:
    return hashlib.sha256(to_json(obj, sort_keys=True).encode()).hexdigest()[:16]


class _Figures:
    """Writes figure PNGs and data, skipping those whose key did not change.

    With ``workers_write`` (workers that share this file system: the embedded cluster) each
    figure task writes its own PNG, data file and key (:func:`render_into`) as soon as it
    is drawn, in parallel with the runs still computing; otherwise this process writes
    them as the tasks' results arrive (:meth:`finish`).  The files are the same.
    """

    def __init__(self, out: Path, workers_write: bool = False):
        self.out = out
        self.fig_dir = out / "figures"
        self.data_dir = out / "data"
        self.workers_write = workers_write
        self.reused = 0
        self.drawn = 0
        self.pending: list = []
        #: the data of the figures drawn by this reproduction, by experiment id (the
        #: claims read them from here instead of opening the files just written)
        self.data: dict[str, Any] = {}

    def paths(self, exp: Experiment) -> tuple[Path, Path, Path]:
        return (self.fig_dir / f"{exp.slug}.png", self.data_dir / f"{exp.slug}.nc",
                self.fig_dir / f".{exp.slug}.key")

    def current(self, exp: Experiment, key: str) -> bool:
        """Whether the figure of ``exp`` on disk was drawn for ``key``."""
        png, nc, keyfile = self.paths(exp)
        return (png.is_file() and nc.is_file() and keyfile.is_file()
                and keyfile.read_text() == key)

    def make(self, exp: Experiment, key: str, client, fn, *args) -> dict:
        """Entry of ``exp``: reused from disk if its key matches, else drawn on ``client``."""
        png, nc, keyfile = self.paths(exp)
        if self.current(exp, key):
            self.reused += 1
            return {"png": png, "nc": nc, "reused": True}
        task = f"twistkit-figure-{exp.slug}-{key}"
        if self.workers_write:
            # the provenance of this process (its command line), not of the worker's
            dest = (str(png), str(nc), str(keyfile), key)
            fut = client.submit(render_into, dest, _figure_attrs(exp), fn, *args, key=task,
                                pure=False)
        else:
            fut = client.submit(render, fn, *args, key=task, pure=False)
        self.pending.append((exp, key, fut))
        return {"png": png, "nc": nc, "reused": False}

    def finish(self, progress: Callable[[int], Any] | None = None) -> None:
        """Wait for the figures drawn on the workers; write them unless the workers did;
        ``progress(done)`` after each."""
        from distributed import as_completed

        by_fut = {f.key: (e, k) for e, k, f in self.pending}
        done = 0
        for fut in as_completed([f for _, _, f in self.pending]):
            exp, key = by_fut[fut.key]
            result = fut.result()
            if self.workers_write:
                ds = result
            else:
                png, nc, keyfile = self.paths(exp)
                png_bytes, ds = result
                _write_figure((str(png), str(nc), str(keyfile), key), _figure_attrs(exp),
                              png_bytes, ds)
            self.data[exp.id] = ds
            self.drawn += 1
            done += 1
            if progress is not None:
                progress(done)
        self.pending.clear()


def _figure_attrs(exp: Experiment) -> dict[str, str]:
    return provenance(figure=exp.id, caption=exp.caption)


def _write_figure(dest: tuple[str, str, str, str], attrs: dict, png_bytes: bytes, ds) -> None:
    """Write a drawn figure: its data (NetCDF, with ``attrs``), its PNG, then its key file
    (last, so that a figure whose key is on disk is complete); each file atomically."""
    png, nc, keyfile, key = dest
    ds.attrs.update(attrs)
    with local_writes():
        write_netcdf(ds, nc)
    with atomic_path(Path(png), suffix=".png") as tmp:
        tmp.write_bytes(png_bytes)
    write_text_atomic(Path(keyfile), key)


def _collect_runs(loaded: dict, futures: dict, specs: list[RunSpec], cache: RunCache,
                  stored: bool, progress: Callable[[int, int], Any] | None = None
                  ) -> dict[str, Any]:
    """The runs by key: ``loaded`` and the results of ``futures`` as they arrive.

    ``stored``: the workers wrote the cache files (:func:`~.runner.execute_into`); else
    they are written here.  ``"__stats__"`` holds the computed / reused counts and the CPU
    seconds of the new runs.
    """
    from distributed import as_completed

    by_key = {s.key(): s for s in specs}
    out = dict(loaded)
    total, done = len(by_key), len(loaded)
    if progress is not None:
        progress(done, total)
    cpu = 0.0
    for fut in as_completed(list(futures.values())):
        ds = fut.result()
        key = ds.attrs["key"]
        if not stored:
            cache.store(by_key[key], ds)
        out[key] = ds
        cpu += float(ds.attrs.get("wall_s", 0.0))
        done += 1
        if progress is not None:
            progress(done, total)
    out["__stats__"] = {"computed": len(futures), "reused": total - len(futures),
                        "run_cpu_s": cpu}
    return out


def _needs_runs(e: Experiment) -> bool:
    """Whether the figure (or table) of ``e`` is drawn from simulations."""
    return e.kind in ("time_history", "space_time", "steady_state", "deviation", "bifurcation")


def _theory_claims():
    """The claims of the theory group that need no run (a task for a worker)."""
    theory = load_theory()
    return claims_mod.theory_claims(theory) if theory is not None else None


#: Allocations between two young-generation collections while a figure is drawn (Python's
#: default is 700).
RENDER_GC_THRESHOLD = 50_000


@contextlib.contextmanager
def relaxed_gc(threshold: int = RENDER_GC_THRESHOLD) -> Iterator[None]:
    """Collect cyclic garbage less often inside the block (the previous thresholds after).

    Drawing a figure allocates hundreds of thousands of small objects (artists, paths,
    transforms), so the default thresholds run a collection every 700 of them, and now and
    then a full one over everything the worker holds (its modules, the runs it keeps): about
    a tenth of a figure's CPU time.  Nothing else changes: the garbage is freed at the next
    collection.

    Examples
    --------
    >>> import gc
    >>> before = gc.get_threshold()
    >>> with relaxed_gc(10_000):
    ...     gc.get_threshold()[0]
    10000
    >>> gc.get_threshold() == before
    True
    """
    import gc

    old = gc.get_threshold()
    gc.set_threshold(max(int(threshold), old[0]), *old[1:])
    try:
        yield
    finally:
        gc.set_threshold(*old)


def render(fn, *args):
    """Run a figure builder ``fn(*args) -> (Figure, Dataset)``; return ``(png bytes, ds)``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with relaxed_gc():
        fig, ds = fn(*args)
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
        plt.close(fig)
    return buf.getvalue(), ds


def render_into(dest: tuple[str, str, str, str], attrs: dict, fn, *args):
    """:func:`render` and write the result where ``dest = (png, nc, keyfile, key)`` says
    (:func:`_write_figure`): the figure task of a cluster whose workers share the output
    folder's file system, so that figures are written while the runs go on.  Returns the
    figure's data (what the file holds)."""
    png_bytes, ds = render(fn, *args)
    _write_figure(dest, attrs, png_bytes, ds)
    return ds


#: Most worker processes of the reproduction's embedded cluster.
MAX_REPRODUCE_WORKERS = 64


def reproduce(
    out: str | os.PathLike = "reproduce-out",
    *,
    mode: str | Mode = "default",
    scheduler: str | None = None,
    workers: int | None = None,
    processes: bool = True,
    progress: ProgressArg = None,
) -> dict[str, Any]:
    """Reproduce the paper's sections 3-6 into the folder ``out``.

    Parameters
    ----------
    out : path
        Output folder (created); a rerun reuses its cache.
    mode : {"default", "full", "smoke"} or Mode
        ``default`` runs in minutes on two cores (fewer ``b1`` per bifurcation panel,
        listed on the report); ``full`` is the paper's resolution; ``smoke`` is a tiny
        configuration for tests.
    scheduler : str, optional
        Address of a Dask scheduler; default an embedded ``LocalCluster``.
    workers : int, optional
        Worker processes of the embedded cluster, ``1 <= workers <= 64`` (default: CPU
        count, at most 8).
    processes : bool
        Embedded cluster with worker processes (default) or threads.
    progress : callable or ProgressLike, optional
        Receives ``(done, total)`` simulations and figures finished (cached ones count as
        done; the figures join the total once the runs are submitted), with a text naming
        the stage for a :class:`~twistkit.progress.ProgressLike` object
        (:func:`twistkit.progress.report`).

    Returns
    -------
    dict
        ``index`` (path of the report), ``claims`` (list of dicts), ``agree`` / ``total``
        counts and ``timings``.
    """
    t_start = time.perf_counter()
    if isinstance(mode, str) and mode not in MODES:
        raise ParameterError("mode", mode, "one of " + ", ".join(MODES), "unknown")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or not 1 <= workers <= MAX_REPRODUCE_WORKERS):
        raise ParameterError("workers", workers, f"1 <= workers <= {MAX_REPRODUCE_WORKERS}")
    if scheduler is not None and not str(scheduler).strip():
        raise ParameterError("scheduler", scheduler, "tcp://HOST:PORT", "an empty address")
    mode = MODES[mode] if isinstance(mode, str) else mode
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    timings: dict[str, float] = {}
    theory = load_theory()
    missing = [] if theory is not None else [
        "twistkit.theory (spectrum, normal_form, table1, figures) is not installed: Table 1, "
        "fig:3a, fig:4b, fig:4c, the bifurcation diagrams and the theory claims are missing"
    ]
    exps = experiments(mode, with_b1_grids=theory is not None)
    by_id = {e.id: e for e in exps}

    traj = _trajectory_runs(exps, mode)
    bif = bifurcation_runs(exps, mode)
    evidence = [replace(s, target="network", store="point") for s in traj
                if s.kappa == 0.4 and s.sigma != 0]
    from twistkit.reproduce.experiments import FIG_5A1P_AS_PRINTED, run_spec

    printed = [(p, replace(run_spec(p, mode, "point"))) for p in FIG_5A1P_AS_PRINTED if p.q > 1]
    specs: list[RunSpec] = traj + bif + evidence + [s for _, s in printed]

    t0 = time.perf_counter()
    cache = RunCache(out / "cache" / "runs")
    progress = check_progress(progress)
    nruns = len({s.key() for s in specs})  # the distinct runs, as _collect_runs counts them
    report(progress, 0, nruns, "starting the cluster")
    # embedded cluster: single-threaded worker processes, one per core, at most 8
    execution = Execution(scheduler=scheduler, processes=processes,
                          workers=None if scheduler else (workers or min(8, default_workers())))
    with dask_client(execution) as client:
        timings["cluster_start_s"] = time.perf_counter() - t0
        nworkers = len(client.scheduler_info().get("workers", {}))
        t1 = time.perf_counter()
        # Everything is submitted as one graph: the theory claims and figures (they need no
        # run), the runs (longest first) and the figures of the runs, each a task that
        # starts as soon as its own runs are finished, so the workers stay busy to the end.
        # The workers of an embedded cluster share this file system and write the runs'
        # cache files themselves.  With runs to compute, one worker first compiles (or loads)
        # the numba kernels while the others start on the theory: with a fresh cache every
        # worker would otherwise compile the same kernels at once.  On the embedded cluster
        # (one machine, one numba cache) two workers compile its two halves at once first.
        todo = [s for s in specs if not cache.has(s)]
        warm = submit_warm_up(client, todo[0], split=scheduler is None) if todo else None
        report(progress, nruns - len({s.key() for s in todo}), nruns,
               "compiling the kernels" if todo else "runs cached")
        theory_future = (client.submit(_theory_claims, key="twistkit-theory-claims", pure=False)
                         if theory is not None else None)
        figs = _Figures(out, workers_write=scheduler is None)
        # the continued branches of the bifurcation figures need no run either: computed
        # now (with an empty numba cache, while the kernels compile), drawn with the runs
        branches: dict[str, Any] = {}
        for e in exps:
            if (e.kind == "bifurcation" and theory is not None
                    and not figs.current(e, _bifurcation_key(e, mode, theory)[0])):
                branches[e.id] = client.submit(bifurcation_branches, e, mode,
                                               key=f"twistkit-branches-{e.slug}", pure=False)
        entries: dict[str, dict] = {}
        table_rows: list[dict] | None = None
        loaded: dict[str, Any] = {}
        futures: dict[str, Any] = {}
        for needs_runs in (False, True):
            if needs_runs:
                if warm is not None:
                    warm.result()
                loaded, futures = submit_runs(specs, cache, client,
                                              workers_write=scheduler is None)
            for e in exps:
                if _needs_runs(e) != needs_runs:
                    continue
                entry: dict[str, Any] = {"exp": e, "missing": None}
                try:
                    entry.update(_figure_job(e, figs, client, {**loaded, **futures}, mode,
                                             theory, branches.get(e.id)))
                    if e.kind == "table" and theory is not None:
                        table_mod = importlib.import_module("twistkit.theory.table1")
                        table_rows = [_row_dict(r) for r in table_mod.table1()]
                        _write_table_csv(out / "table1.csv", table_rows)
                        entry["csv"] = out / "table1.csv"
                except ImportError as err:  # a theory sub-module without the expected function
                    entry["missing"] = f"needs {err}"
                except AttributeError as err:
                    entry["missing"] = f"twistkit.theory lacks {err}"
                entries[e.id] = entry
        entries = {e.id: entries[e.id] for e in exps}  # in the paper's order
        nfig = len(figs.pending)  # the figures still to draw, counted after the runs

        def runs_done(d: int, t: int) -> None:
            report(progress, d, t + nfig, f"runs {d}/{t}")

        runs = _collect_runs(loaded, futures, specs, cache, scheduler is None,
                             progress=runs_done)
        timings["simulations_s"] = time.perf_counter() - t1
        stats = runs.pop("__stats__")

        # ------------------------------------------------------------- figures and table
        t2 = time.perf_counter()
        def figures_done(d: int) -> None:
            report(progress, nruns + d, nruns + nfig, f"figures {d}/{nfig}")

        figs.finish(progress=figures_done)
        precomputed = theory_future.result() if theory_future is not None else None
    if table_rows is None:
        _write_table_csv(out / "table1.csv", [])
    timings["figures_s"] = time.perf_counter() - t2

    # ----------------------------------------------------------------- claims
    t3 = time.perf_counter()

    def panel_run(fig_id: str, label: str):
        p = next(p for p in by_id[fig_id].panels if p.label == label)
        return runs[run_spec(p, mode, "trajectory").key()]

    opened: dict[str, Any] = {}

    def bif_ds(fig_id: str):
        entry = entries.get(fig_id, {})
        if entry.get("nc") is None:
            return None
        if fig_id in figs.data:  # drawn now: the data just written
            return figs.data[fig_id]
        if fig_id not in opened:  # several claims read each figure's data: open it once
            from twistkit.io import open_dataset

            opened[fig_id] = open_dataset(entry["nc"])
        return opened[fig_id]

    net = {}
    for s in evidence:
        net[s.label()] = runs[s.key()]
    as_printed = {}
    for p, s in printed:
        ds = runs[s.key()]
        ds.attrs["left"] = int(p.column == "left")
        as_printed[f"({p.label}) q={p.q} b1={p.b1:g}"] = ds
    ctx = claims_mod.ClaimContext(experiments=by_id, panel_run=panel_run, bif=bif_ds,
                                  t_end=mode.t_end,
                                  evidence={"network_target": net,
                                            "fig5a1p_printed": as_printed},
                                  theory=theory)
    claims = [c.to_dict() for c in claims_mod.evaluate_claims(ctx, theory_claims=precomputed)]
    write_text_atomic(out / "claims.json", to_json(claims, indent=1))
    timings["claims_s"] = time.perf_counter() - t3

    agree = sum(1 for c in claims if c["agrees"] is True)
    evaluated = sum(1 for c in claims if c["agrees"] is not None)
    timings["total_s"] = time.perf_counter() - t_start
    info = {
        "mode": mode.to_dict(),
        "scheduler": scheduler or f"embedded LocalCluster ({nworkers} workers)",
        "workers": nworkers,
        "runs": {"total": len(specs), **stats},
        "figures": {"drawn": figs.drawn, "reused": figs.reused},
        "timings": {k: round(v, 2) for k, v in timings.items()},
        "missing": missing,
        "claims": {"agree": agree, "evaluated": evaluated, "total": len(claims),
                   "groups": {g: {"agree": sum(1 for c in claims if c["group"] == g
                                               and c["agrees"] is True),
                                  "evaluated": sum(1 for c in claims if c["group"] == g
                                                   and c["agrees"] is not None)}
                              for g in ("simulation", "theory")}},
        "provenance": provenance(),
        "cpu_count": os.cpu_count(),
    }
    write_text_atomic(out / "timings.json", to_json(info, indent=1))
    from twistkit.reproduce.report import write_report

    index = write_report(out, mode=mode, entries=entries, exps=exps, claims=claims,
                         table_rows=table_rows, info=info, history=_history(out, info))
    return {"index": index, "claims": claims, "agree": agree, "evaluated": evaluated,
            "total": len(claims), "timings": info["timings"], "info": info}


def _bifurcation_key(e: Experiment, mode: Mode, theory) -> tuple[str, list[str]]:
    """The cache key of the bifurcation figure ``e`` and the keys of its runs."""
    from twistkit.reproduce.experiments import replace_b1, run_spec

    keys = [run_spec(replace_b1(p, b), mode, "point").key() for p in e.panels
            for b in p.b1_values]
    key = _hash([FIGURE_SCHEMA, e.id, repr(e.panels), mode.to_dict(), keys,
                 _theory_version(theory), continuation_version()])
    return key, keys


def _figure_job(e: Experiment, figs: _Figures, client, runs: dict, mode: Mode,
                theory, branches: Any = None) -> dict:
    """Submit (or reuse) the figure of experiment ``e``; ``{"missing": why}`` if impossible.

    ``branches``: for a bifurcation figure, its continued branches (or their future,
    :func:`~twistkit.reproduce.figures.bifurcation_branches`), else computed in its task.
    """
    from twistkit.reproduce.experiments import run_spec

    if e.kind in ("time_history", "space_time", "steady_state", "deviation"):
        keys = [run_spec(p, mode, "trajectory").key() for p in e.panels]
        key = _hash([FIGURE_SCHEMA, e.id, repr(e.panels), mode.to_dict(), keys])
        sub = {k: runs[k] for k in keys}
        return figs.make(e, key, client, trajectory_figure, e, sub, mode)
    if e.kind == "bifurcation":
        if theory is None:
            return {"missing": "needs twistkit.theory (b1q and eq. (29))"}
        key, keys = _bifurcation_key(e, mode, theory)
        sub = {k: runs[k] for k in keys}
        return figs.make(e, key, client, bifurcation_figure, e, sub, mode, branches)
    if e.id == "fig:4a":
        if theory is None:
            return {"missing": "needs twistkit.theory (b1q and the cubic coefficient)"}
        key = _hash([FIGURE_SCHEMA, e.id, _theory_version(theory), continuation_version()])
        return figs.make(e, key, client, fig_4a)
    if e.kind == "theory":
        if theory is None:
            return {"missing": "needs twistkit.viz.theory"}
        fn = getattr(theory.figures, e.id.replace("fig:", "fig_"))
        key = _hash([FIGURE_SCHEMA, e.id, _theory_version(theory)])
        return figs.make(e, key, client, fn)
    if e.kind == "table" and theory is None:
        return {"missing": "needs twistkit.theory.table1"}
    return {}


def _theory_version(theory) -> str:
    files = []
    for name in ("spectrum", "normal_form", "table1", "figures"):
        mod = getattr(theory, name, None)
        f = getattr(mod, "__file__", None)
        if f and Path(f).is_file():
            files.append(hashlib.sha256(Path(f).read_bytes()).hexdigest()[:12])
    return ",".join(files)


def _write_table_csv(path: Path, rows: list[dict]) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(TABLE1_FIELDS), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if v is None else v) for k, v in r.items()})
    write_text_atomic(path, buf.getvalue())


def _history(out: Path, info: dict) -> list[dict]:
    """Wall times of previous reproductions into this folder (``DIR/history.json``)."""
    path = out / "history.json"
    try:
        hist = json.loads(path.read_text()) if path.is_file() else []
    except (OSError, ValueError):
        hist = []
    hist.append({"mode": info["mode"]["name"], "total_s": info["timings"]["total_s"],
                 "computed": info["runs"]["computed"], "reused": info["runs"]["reused"],
                 "created": info["provenance"]["created"], "cpu_count": info["cpu_count"]})
    write_text_atomic(path, to_json(hist[-50:], indent=1))
    return hist[-50:]


def isfinite(x) -> bool:
    return isinstance(x, int | float) and math.isfinite(x)
