"""Batched ensembles: many parameter points and seeds in one call, spread over the cores.

Each member is an independent run of the compiled DOP853 (``dop853-numba``, SciPy's method
and step-size control, :mod:`twistkit.solve.kernels.integrator`) with its own step-size control.
The compiled loop releases the GIL, so members run in parallel on a thread pool; each member
has its own work rows, so results are bitwise identical to the same run done alone
(:func:`twistkit.experiments.simulate.simulate` with ``method="dop853-numba"``) whatever the
number of workers and the order of completion.

For a sweep engine (Dask): call :func:`simulate_ensemble` once per task on that task's chunk
of points with ``workers=1`` (one thread per Dask worker process/thread; use ``workers=k`` in a
Dask worker that owns ``k`` cores), or :func:`run_member` per point.  Both return plain
``dict`` summaries (JSON-serialisable) with the keys of
:meth:`twistkit.experiments.simulate.SimulationResult.summary`.
"""

from __future__ import annotations

import itertools
import os
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from twistkit.errors import ParameterError
from twistkit.experiments.perturbed import integrate_perturbed
from twistkit.experiments.simulate import SimulationResult, as_model_spec, initial_state
from twistkit.experiments.steady import SteadyOptions, SteadyState, run_to_steady_state
from twistkit.guards import MAX_WORKERS
from twistkit.models.spec import ModelSpec
from twistkit.params import Params, RunSettings
from twistkit.progress import ProgressArg, check_progress, report
from twistkit.solve.integrate import integrate

__all__ = [
    "EnsembleResult", "simulate_ensemble", "run_member", "steady_ensemble", "COMPILED_METHODS",
    "VARY_FIELDS", "MAX_SEEDS", "product_members",
]

#: Methods an ensemble member runs compiled; ``DOP853`` maps to its compiled twin.
COMPILED_METHODS = ("DOP853", "dop853-numba")

Keep = Literal["summary", "final", "trajectory"]

#: Model parameters an ensemble may vary (fields of :class:`~twistkit.params.Params`).
VARY_FIELDS = ("n", "q", "kappa", "sigma", "omega", "b1", "b3")
#: Most seeds of one ensemble call (the members are held in memory together).
MAX_SEEDS = 1_000_000


def product_members(base: Params, vary: Mapping[str, Sequence[float]],
                    seeds: Sequence[int]) -> tuple[list[Params], list[int]]:
    """The members of the cartesian product of the varied parameters and the seeds.

    Parameters
    ----------
    base : Params
        The parameters not varied.
    vary : mapping
        Fields of :data:`VARY_FIELDS` and their values (integral values for ``n`` and
        ``q``); the product runs over them in the order given, the seeds innermost.
    seeds : sequence of int
        At least one and at most :data:`MAX_SEEDS` seeds ``>= 0`` (a ``range`` is counted
        before it is expanded).

    Returns
    -------
    (list of Params, list of int)
        The members' parameters and seeds, for :func:`simulate_ensemble`.

    Examples
    --------
    >>> import twistkit as tk
    >>> params, seeds = product_members(tk.Params(n=50), {"b1": [0.1, 0.2]}, range(2))
    >>> [p.b1 for p in params], seeds
    ([0.1, 0.1, 0.2, 0.2], [0, 1, 0, 1])
    """
    if len(seeds) > MAX_SEEDS:
        raise ParameterError("seeds", seeds, f"at most {MAX_SEEDS} seeds", "too many")
    seed_list = [int(s) for s in seeds]
    if not seed_list or min(seed_list) < 0:
        raise ParameterError("seeds", seeds, "at least one integer seed >= 0")
    values: dict[str, list[Any]] = {}
    for name, vals in vary.items():
        if name not in VARY_FIELDS:
            raise ParameterError("vary", name, "one of " + ", ".join(VARY_FIELDS), "unknown")
        vals = list(vals)
        if name in ("n", "q"):
            for v in vals:
                if v != int(v):
                    raise ParameterError(name, v, f"integer values of {name}", "not an integer")
            vals = [int(v) for v in vals]
        values[name] = vals
    points: list[Params] = []
    member_seeds: list[int] = []
    names = list(values)
    for combo in itertools.product(*(values[k] for k in names)):
        p = base.replace(**dict(zip(names, combo, strict=True))) if names else base
        for s in seed_list:
            points.append(p)
            member_seeds.append(s)
    return points, member_seeds


@dataclass
class EnsembleResult:
    """Results of :func:`simulate_ensemble`, in the order of the members.

    Attributes
    ----------
    params : list of Params
    seeds : list of int
    summaries : list of dict
        :meth:`SimulationResult.summary` of each member (plus ``seed`` and ``member``).
    results : list of SimulationResult
        With ``keep="trajectory"`` the full runs; with ``keep="final"`` runs holding only the
        final state; empty with ``keep="summary"``.
    wall_s : float
        Wall-clock time of the whole ensemble.
    workers : int

    Examples
    --------
    >>> import twistkit as tk
    >>> ens = tk.simulate_ensemble(tk.Params(n=50, q=1, kappa=0.2, b1=0.5, b3=0.5),
    ...                            tk.RunSettings(t_end=20, save_every=10), seeds=[0, 1])
    >>> ens.seeds, [s["status"] for s in ens.summaries]
    ([0, 1], ['success', 'success'])
    >>> ens.to_dataset().sizes["member"]
    2
    """

    params: list[Params]
    seeds: list[int]
    summaries: list[dict[str, Any]]
    results: list[SimulationResult] = field(default_factory=list)
    wall_s: float = 0.0
    workers: int = 1

    def __len__(self) -> int:
        return len(self.summaries)

    def column(self, key: str) -> np.ndarray:
        """One summary field for every member, as an array (``nan`` where missing)."""
        vals = [s.get(key) for s in self.summaries]
        return np.array([np.nan if v is None else v for v in vals], dtype=float)

    def final_states(self) -> np.ndarray:
        """Final deviations ``v(t_end)`` stacked as ``(member, n)`` (members of equal size)."""
        if not self.results:
            raise ValueError("final states are kept only with keep='final' or 'trajectory'")
        return np.stack([r.v[-1] for r in self.results])

    def to_dataset(self):
        """Summaries as an ``xarray.Dataset`` over ``member`` with parameters as coordinates."""
        import xarray as xr

        from twistkit.io import provenance  # noqa: I001 (xarray-only path)

        num = sorted(
            {k for s in self.summaries for k, v in s.items()
             if isinstance(v, bool | int | float)} - {"member", "seed"}
        )
        data = {k: ("member", self.column(k)) for k in num}
        coords: dict[str, Any] = {"member": np.arange(len(self))}
        for f in ("n", "q", "kappa", "sigma", "omega", "b1", "b3"):
            coords[f] = ("member", np.array([getattr(p, f) for p in self.params]))
        coords["seed"] = ("member", np.array(self.seeds))
        extra: dict[str, Any] = {}
        perts = [s["perturbations"] for s in self.summaries if "perturbations" in s]
        if perts:  # the members share the model, hence its perturbations
            extra["perturbations"] = perts[0]
        return xr.Dataset(data, coords=coords, attrs=provenance(kind="ensemble",
                                                                 workers=self.workers, **extra))


def _member_settings(settings: RunSettings, seed: int) -> RunSettings:
    method = settings.method
    if method == "DOP853":
        method = "dop853-numba"
    return settings.replace(seed=seed, method=method)


def run_member(
    params: Params,
    settings: RunSettings | None = None,
    *,
    seed: int | None = None,
    model: ModelSpec | str | None = None,
    v0: np.ndarray | None = None,
    keep: Keep = "summary",
    window: float | None = None,
    progress: Callable[[float], None] | None = None,
) -> tuple[dict[str, Any], SimulationResult | None]:
    """One ensemble member: run, summarise, and keep what was asked for.

    ``DOP853`` and ``dop853-numba`` run compiled (GIL released; ring, complete and small
    O(n^2) kernels in the compiled loop, larger ones through SciPy with the backend's
    FFT/BLAS rhs, :func:`twistkit.solve.kernels.integrator.dop853_numba`); other methods go
    through SciPy with the model's kernel backend.  Failures are recorded in the summary's
    ``status`` and ``message`` (never raised).  ``progress`` is called with the time reached
    between chunks of steps (an exception it raises ends the member).
    """
    settings = settings or RunSettings()
    seed = settings.seed if seed is None else int(seed)
    st = _member_settings(settings, seed)
    t0 = time.perf_counter()
    spec = as_model_spec(model)
    problem = spec.build(params)
    y0 = initial_state(problem, st, v0, init=spec.init)
    if spec.perturbations is None:
        sol = integrate(problem, y0, st.t_eval(), st, progress=progress)
    else:
        sol = integrate_perturbed(problem, y0, st.t_eval(), st, spec.perturbations,
                                  progress=progress)
    res = SimulationResult(problem, params, st, sol, time.perf_counter() - t0,
                           spec.perturbations, spec.init if v0 is None else None)
    summary = res.summary(window)
    summary["seed"] = seed
    if keep == "summary":
        return summary, None
    if keep == "final" and len(sol.t):
        res = SimulationResult(problem, params, st, sol.last(), res.wall_s, spec.perturbations)
    return summary, res


def simulate_ensemble(
    params: Params | Sequence[Params],
    settings: RunSettings | None = None,
    *,
    seeds: int | Sequence[int] | None = None,
    model: ModelSpec | str | None = None,
    workers: int | None = None,
    keep: Keep = "summary",
    window: float | None = None,
    progress: ProgressArg = None,
) -> EnsembleResult:
    """Run many parameter points and seeds at once, in parallel.

    Parameters
    ----------
    params : Params or sequence of Params
        The members' parameters.  A single ``Params`` is repeated for every seed.
    settings : RunSettings, optional
        Shared run settings (``seed`` is overridden per member).  ``method`` ``DOP853`` (the
        default) and ``dop853-numba`` run the compiled DOP853.
    seeds : int or sequence of int, optional
        One seed per member (a sequence as long as ``params``), one for all (int), or
        ``settings.seed`` (None).
    model : ModelSpec or str, optional
        As for :func:`twistkit.experiments.simulate.simulate` (default: the KM on the ring).
    workers : int, optional
        Threads, 1 to :data:`twistkit.guards.MAX_WORKERS` (default: the number of CPUs
        available to this process; never more than there are members).
    keep : {"summary", "final", "trajectory"}
        What to keep besides the summaries.
    window : float, optional
        Trailing window of the rotation estimate (see ``SimulationResult.summary``).
    progress : callable or ProgressLike, optional
        Receives ``(done, total)`` finished members, counted as they finish
        (:func:`twistkit.progress.report`).

    Returns
    -------
    EnsembleResult

    Examples
    --------
    >>> import twistkit as tk
    >>> base = tk.Params(n=100, q=1, kappa=0.3, b3=0.5)
    >>> ens = tk.simulate_ensemble([base.replace(b1=b) for b in (0.3, 0.6)],
    ...                            tk.RunSettings(t_end=100, save_every=10), seeds=2)
    >>> len(ens.summaries), all(s["max_deviation"] < 1e-3 for s in ens.summaries)
    (2, True)
    """
    settings = settings or RunSettings()
    model = as_model_spec(model)
    if model.perturbations is not None:
        model.perturbations.check_settings(settings)
    if isinstance(params, Params):
        if seeds is None or isinstance(seeds, int | np.integer):
            plist = [params]
        else:
            plist = [params] * len(seeds)
    else:
        plist = list(params)
    if not plist:
        raise ParameterError("params", "[]", "at least one parameter point", "empty")
    if seeds is None:
        slist = [settings.seed] * len(plist)
    elif isinstance(seeds, int | np.integer):
        slist = [int(seeds)] * len(plist)
    else:
        slist = [int(s) for s in seeds]
        if len(slist) != len(plist):
            raise ParameterError("seeds", f"{len(slist)} seeds",
                                 f"one seed per parameter point ({len(plist)})",
                                 "wrong length")
    if any(s < 0 for s in slist):
        raise ParameterError("seeds", min(slist), "integer seeds >= 0")
    if keep not in ("summary", "final", "trajectory"):
        raise ParameterError("keep", keep, "summary, final or trajectory", "unknown")
    if workers is None:
        workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (
            os.cpu_count() or 1)
    if not 1 <= int(workers) <= MAX_WORKERS:
        # a thread per member (up to 1e6 of them) would be a runaway, not a speed-up
        raise ParameterError("workers", workers, f"an integer 1 <= workers <= {MAX_WORKERS}")
    workers = min(int(workers), len(plist))
    t0 = time.perf_counter()

    stop = threading.Event()

    def halt(t: float) -> None:  # between chunks of steps: a member stops when asked
        if stop.is_set():
            raise _Stopped

    def one(i: int):
        return run_member(plist[i], settings, seed=slist[i], model=model, keep=keep,
                          window=window, progress=halt)

    progress = check_progress(progress)
    report(progress, 0, len(plist))
    if workers == 1:
        outs = []
        for i in range(len(plist)):
            outs.append(one(i))
            report(progress, i + 1, len(plist))
    else:
        with ThreadPoolExecutor(max_workers=workers) as pool:
            futs = [pool.submit(one, i) for i in range(len(plist))]
            try:
                for i, f in enumerate(as_completed(futs), start=1):
                    f.result()  # a member that raised ends the ensemble at once
                    report(progress, i, len(plist))
                outs = [f.result() for f in futs]
            except BaseException:  # Ctrl-C: the running members stop at their next chunk
                stop.set()
                for f in futs:
                    f.cancel()
                raise
    summaries = []
    results = []
    for i, (summ, res) in enumerate(outs):
        summ["member"] = i
        summaries.append(summ)
        if res is not None:
            results.append(res)
    return EnsembleResult(plist, slist, summaries, results, time.perf_counter() - t0, workers)


class _Stopped(Exception):
    """Raised in a member's thread to end it when the ensemble was interrupted."""


#: One member of :func:`steady_ensemble`: its parameters, run settings, stationarity
#: options and model.
SteadyMember = tuple[Params, RunSettings, SteadyOptions, ModelSpec]


def steady_ensemble(
    members: Sequence[SteadyMember],
    *,
    workers: int = 1,
) -> list[SteadyState | Exception]:
    """Run several points to their steady state at once (the sweep engine's batched tasks).

    Each member ``(params, settings, options, model)`` is integrated by
    :func:`twistkit.experiments.steady.run_to_steady_state` with its own step-size control;
    ``workers`` threads share the members (the compiled DOP853 releases the GIL, so they
    run in parallel).  Returns, in order, a
    :class:`~twistkit.experiments.steady.SteadyState` or the exception a member raised
    (never raises itself).
    """

    def one(member: SteadyMember) -> SteadyState | Exception:
        params, settings, options, model = member
        try:
            return run_to_steady_state(params, settings, options, model)
        except Exception as err:  # noqa: BLE001 - returned to the caller, recorded there
            return err

    if workers <= 1 or len(members) <= 1:
        return [one(m) for m in members]
    with ThreadPoolExecutor(max_workers=min(workers, len(members))) as pool:
        return list(pool.map(one, members))
