"""The simulation front end: parameters in, a self-describing trajectory out.

:func:`simulate` builds the problem (KM on a graph, or the CL on a Fourier grid), draws the
paper's initial condition (or takes the one given), integrates it with the chosen method and
returns a :class:`SimulationResult` whose :attr:`~SimulationResult.dataset` is an
``xarray.Dataset`` with ``u(time, node)`` (``u(time, x)`` for the CL), the estimators of
:mod:`twistkit.estimators` over time, and every parameter and the provenance as attributes.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from twistkit import estimators as est
from twistkit.errors import ParameterError
from twistkit.experiments.perturbed import integrate_perturbed
from twistkit.guards import check_phase_range, require_memory
from twistkit.io import provenance, to_json
from twistkit.models.base import Problem
from twistkit.models.initial import InitialCondition, parse_initial
from twistkit.models.perturbations import Perturbations
from twistkit.models.spec import ModelSpec
from twistkit.params import Params, RunSettings
from twistkit.progress import ProgressArg, check_progress, time_reporter
from twistkit.solve.integrate import integrate
from twistkit.solve.options import BuildPolicy
from twistkit.solve.solution import Solution
from twistkit.theory.robustness import rms_deviation

__all__ = ["SimulationError", "SimulationResult", "simulate", "as_model_spec", "wrap",
           "initial_state"]


class SimulationError(RuntimeError):
    """A run failed (solver failure or non-finite state); the message names the run.

    Parameters
    ----------
    message : str
        What failed, naming the run.
    result : SimulationResult, optional
        The failed run (its status, and the states up to the failure).

    Examples
    --------
    >>> err = SimulationError("q=2 b1=0.5: the state became non-finite")
    >>> str(err), err.result is None
    ('q=2 b1=0.5: the state became non-finite', True)
    """

    def __init__(self, message: str, result: SimulationResult | None = None):
        super().__init__(message)
        self.result = result


def wrap(u: np.ndarray) -> np.ndarray:
    """The mod-2pi view ``u mod 2 pi`` in ``[0, 2 pi)`` of unwrapped phases.

    Parameters
    ----------
    u : ndarray
        Unwrapped phases (any shape).

    Returns
    -------
    ndarray
        ``u mod 2 pi``, same shape.

    Examples
    --------
    >>> import numpy as np
    >>> wrap(np.array([-np.pi / 2, 7.0])).round(6).tolist()
    [4.712389, 0.716815]
    """
    return np.mod(u, 2 * np.pi)


def as_model_spec(model: ModelSpec | str | None) -> ModelSpec:
    """A :class:`ModelSpec` from a spec, a model name (``"km"``, ``"cl"``) or ``None``."""
    if model is None:
        return ModelSpec()
    if isinstance(model, ModelSpec):
        return model
    return ModelSpec(model)


def initial_state(problem: Problem, settings: RunSettings, v0: Any = None,
                  u0: Any = None, init: InitialCondition | None = None) -> np.ndarray:
    """The initial deviation of a run: ``v0``, ``u0`` (phases) or the initial condition
    ``init`` (default ``paper``: the model's random state) of ``settings.seed``; validated
    (length ``problem.n``, finite)."""
    if v0 is not None and u0 is not None:
        raise ParameterError("u0", "both", "give v0 or u0, not both", "ambiguous")
    if u0 is not None:
        v0 = problem.from_phase(0.0, u0)
    if v0 is None:
        v0 = parse_initial(init).deviation(problem, settings.seed)
    v0 = np.asarray(v0, dtype=float)
    if v0.shape != (problem.n,):
        raise ParameterError(
            "initial state", f"shape {v0.shape}", f"a vector of length {problem.n}", "wrong shape"
        )
    if not np.all(np.isfinite(v0)):
        raise ParameterError("initial state", "non-finite", "finite values", "not finite")
    return v0


def run_label(params: Params, problem: Problem) -> str:
    """Short description of a run for messages."""
    p = params
    size = f"n={p.n}" if problem.space == "node" else f"cl, modes={problem.n}"
    return (
        f"run ({size}, q={p.q}, kappa={p.kappa:g}, sigma={p.sigma:g}, "
        f"b1={p.b1:g}, b3={p.b3:g})"
    )


@dataclass
class SimulationResult:
    """A finished (or failed) run.

    Attributes
    ----------
    problem : Problem
        The model that ran (:class:`~twistkit.models.network.KuramotoProblem`,
        :class:`~twistkit.models.continuum.ContinuumProblem`, ...).
    params : Params
    settings : RunSettings
    solution : Solution
        Times ``t`` and deviations ``y = v`` from the target orbit, status and counters.
    wall_s : float
        Wall-clock seconds of the integration.
    perturbations : Perturbations or None
        The run's heterogeneity, noise, delay and control set (``None``: the paper's).
    init : InitialCondition or None
        Where the run started (``None``: the paper's random start, or the ``v0`` / ``u0``
        given).

    Examples
    --------
    >>> import twistkit as tk
    >>> res = tk.simulate(tk.Params(n=100, q=1, kappa=0.3, b1=0.5, b3=0.5),
    ...                   tk.RunSettings(t_end=50, save_every=10))
    >>> res.t.tolist(), res.u.shape
    ([0.0, 10.0, 20.0, 30.0, 40.0, 50.0], (6, 100))
    >>> "u" in res.dataset and "r" in res.dataset
    True
    """

    problem: Problem
    params: Params
    settings: RunSettings
    solution: Solution
    wall_s: float
    perturbations: Perturbations | None = None
    init: InitialCondition | None = None
    _memo: dict[str, Any] = field(default_factory=dict, init=False, repr=False, compare=False)

    @property
    def t(self) -> np.ndarray:
        return self.solution.t

    @property
    def v(self) -> np.ndarray:
        """Deviation from the target orbit ``u - hat u``, shape (time, node)."""
        return self.solution.y

    def _cached(self, name: str, compute):
        """``compute()`` once per (problem, solution): ``u`` and the fit are used by the
        summary and the dataset both (read-only arrays, so a caller cannot alter them)."""
        hit = self._memo.get(name)
        if hit is not None and hit[0] is self.problem and hit[1] is self.solution:
            return hit[2]
        value = compute()
        parts = vars(value).values() if hasattr(value, "__dataclass_fields__") else (value,)
        for arr in parts:
            if isinstance(arr, np.ndarray):
                arr.setflags(write=False)
        self._memo[name] = (self.problem, self.solution, value)
        return value

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_memo"] = {}  # recomputed where needed, never shipped
        return state

    @property
    def u(self) -> np.ndarray:
        """Unwrapped phases, shape (time, node) (computed once; read-only)."""
        return self._cached("u", lambda: self.problem.to_phase(self.t, self.v))

    @property
    def offset(self) -> int:
        return self.problem.node_offset

    def fit(self) -> est.LeadingTerm:
        """Leading-term fit (eq. (27) of the paper) at every output time (computed once)."""
        return self._cached("fit", lambda: est.leading_term(self.u, self.params.q,
                                                            offset=self.offset))

    def summary(self, window: float | None = None) -> dict[str, Any]:
        """Final-time observables and counters (the ``--json`` object of the CLI).

        ``window`` is the trailing time span used for the rotation estimate (default: the
        last 20% of the run, at least 8 outputs).
        """
        t, u = self.t, self.u
        p = self.params
        out: dict[str, Any] = {
            "model": self.problem.describe()["model"],
            "status": self.solution.status.value,
            "message": self.solution.message,
            "t_end": float(t[-1]) if len(t) else 0.0,
            "method": self.solution.method or self.settings.method,
            "nfev": self.solution.nfev,
            "nsteps": self.solution.nsteps,
            "wall_s": round(self.wall_s, 4),
            "Omega_D": self.problem.Omega_D,
            "target_residual": self.problem.target_residual,
        }
        if self.perturbations is not None:
            out["perturbations"] = self.perturbations.describe()
        out["init"] = parse_initial(self.init).describe()
        if not len(t):
            return out
        fit = self.fit()
        out.update(
            max_deviation=float(np.max(np.abs(self.v[-1]))),
            rms_deviation=rms_deviation(t, self.v),
            r=float(fit.r[-1]),
            psi=float(fit.psi[-1]),
            Omega_t=float(fit.Omega_t[-1]),
            order_parameter=float(est.order_parameter(u[-1], 0, offset=self.offset)),
            twisted_order_parameter=float(
                est.order_parameter(u[-1], p.q, offset=self.offset)
            ),
        )
        span = window if window is not None else 0.2 * (t[-1] - t[0])
        sel = t >= t[-1] - span
        if sel.sum() < 8:
            sel = np.zeros_like(sel)
            sel[-min(8, len(t)) :] = True
        sub = est.LeadingTerm(*(getattr(fit, f)[sel] for f in ("Omega_t", "r", "psi", "c", "s")))
        rot = est.rotation(t[sel], sub)
        out.update(
            oscillating=rot.oscillating,
            rotation_rate=rot.rate,
            rotation_period=rot.period if math.isfinite(rot.period) else None,
            r_rel_variation=rot.r_rel_variation,
        )
        return out

    @property
    def dataset(self) -> Any:
        """The run as an ``xarray.Dataset`` (built on each access): :meth:`to_dataset`."""
        return self.to_dataset()

    def to_dataset(self, *, phases: bool = True, order_parameter: bool = True) -> Any:
        """The run as an ``xarray.Dataset``, optionally without its largest parts.

        Parameters
        ----------
        phases : bool
            Include the phase history ``u(time, node)`` (a copy of :attr:`u`).
        order_parameter : bool
            Include ``order_parameter(time)`` (``cos`` and ``sin`` of every stored phase,
            the most expensive estimator; its final value is in the summary either way).

        Returns
        -------
        xarray.Dataset
            Everything else is the same (same arrays, the same attributes) either way.

        Examples
        --------
        >>> import twistkit as tk
        >>> res = tk.simulate(tk.Params(n=100, q=1, kappa=0.3, b1=0.5, b3=0.5),
        ...                   tk.RunSettings(t_end=20, save_every=10))
        >>> lean = res.to_dataset(phases=False, order_parameter=False)
        >>> sorted(set(res.dataset.data_vars) - set(lean.data_vars))
        ['order_parameter', 'u']
        """
        import xarray as xr

        p, prob = self.params, self.problem
        t, u = self.t, self.u
        fit = self.fit() if len(t) else None
        space = prob.space
        coords = {"time": t, **prob.coords()}
        # the dataset owns writable copies of the cached arrays
        data: dict[str, Any] = {}
        if phases:
            data["u"] = (("time", space), u.copy(),
                         {"long_name": "unwrapped phase", "units": "rad"})
        if fit is not None:
            data.update(
                r=("time", fit.r.copy(),
                   {"long_name": "leading-term amplitude r, eq. (28)"}),
                psi=("time", fit.psi.copy(),
                     {"long_name": "leading-term phase psi = atan2(c, s)"}),
                Omega_t=("time", fit.Omega_t.copy(),
                         {"long_name": "mean deviation (Omega t)"}),
                max_deviation=(
                    "time",
                    np.max(np.abs(self.v), axis=1),
                    {"long_name": "max_k |u_k - hat u_k|"},
                ),
            )
            if order_parameter:
                data["order_parameter"] = ("time", est.order_parameter(u, 0, offset=self.offset))
        extra = {} if self.perturbations is None else {
            "perturbations": self.perturbations.describe()}
        attrs = provenance(
            params=p.to_dict(),
            settings=self.settings.to_dict(),
            problem=prob.describe(),
            summary=self.summary(),
            **extra,
        )
        attrs.update({k: v for k, v in p.to_dict().items()})
        desc = prob.describe()
        attrs.update(
            model=desc["model"],
            seed=self.settings.seed,
            method=self.settings.method,
            rtol=self.settings.rtol,
            atol=self.settings.atol,
            Omega_D=prob.Omega_D,
            target_residual=prob.target_residual,
            status=self.solution.status.value,
            message=self.solution.message,
            init=parse_initial(self.init).text,
        )
        if self.init is not None and self.init.sha256 is not None:
            attrs["init_sha256"] = self.init.sha256
        if "modes" in desc:
            attrs["modes"] = desc["modes"]
        if "graph" in desc:
            attrs["graph"] = to_json(desc["graph"])
        if "kernel" in desc:
            attrs["kernel"] = desc["kernel"]["kernel"]
        if self.perturbations is not None:
            attrs.update({f"perturbation_{k}": (to_json(v) if isinstance(v, list) else v)
                          for k, v in self.perturbations.describe().items()})
        return xr.Dataset(data, coords=coords, attrs=attrs)


def simulate(
    params: Params,
    settings: RunSettings | None = None,
    model: ModelSpec | str | None = None,
    *,
    v0: np.ndarray | None = None,
    u0: np.ndarray | None = None,
    progress: ProgressArg = None,
    raise_on_failure: bool = True,
    build: BuildPolicy | None = None,
) -> SimulationResult:
    """Simulate the KM eq. (1) of the paper or the CL eq. (6) of the paper.

    Parameters
    ----------
    params : Params
    settings : RunSettings, optional
        Defaults to the paper's run (t_end = 1000, compiled DOP853, rtol 1e-10, atol 1e-12).
    model : ModelSpec or str, optional
        The model, its graph or resolution and its kernel backend (default: the KM on the
        ring); ``"km"`` / ``"cl"`` are shorthands for ``ModelSpec("km")`` / ``ModelSpec("cl")``.
        Its ``perturbations`` (:class:`~twistkit.models.perturbations.Perturbations`)
        choose the integrator: noise the SDE solver, a delay the DDE solver
        (:func:`twistkit.experiments.perturbed.integrate_perturbed`); frequency offsets and
        partial control are in the problem it builds.
    v0, u0 : ndarray, optional
        Initial deviation from the target, or initial phases (one of them).  Default: the
        model's initial condition (``ModelSpec.init``, default the paper's random one) drawn
        with ``settings.seed``.
    progress : callable or ProgressLike, optional
        Receives ``(t, t_end)``, the time reached of the final time, now and then
        (:func:`twistkit.progress.report`; the CLI passes a progress bar).
    raise_on_failure : bool
        Raise :class:`SimulationError` if the integration fails (default), else return the
        failed result with its status.
    build : BuildPolicy, optional
        Build policy of the compiled DOP853 (:class:`twistkit.solve.options.BuildPolicy`;
        default: use the native library and build it after a serial numba run).

    Returns
    -------
    SimulationResult

    Examples
    --------
    >>> import twistkit as tk
    >>> p = tk.Params(n=200, q=2, kappa=0.4, b1=0.6, b3=0.5)
    >>> res = tk.simulate(p, tk.RunSettings(t_end=200, save_every=10))
    >>> res.summary()["max_deviation"] < 1e-6
    True
    """
    settings = settings or RunSettings()
    spec = as_model_spec(model)
    if spec.perturbations is not None:
        spec.perturbations.check_settings(settings)
    problem = spec.build(params)  # refuses a problem that does not fit in memory
    check_phase_range(params.omega, float(problem.Omega_D), settings.t_end)
    nout = int(settings.t_end / settings.save_every) + 2
    require_memory("save_every", settings.save_every,  # stored states and their dataset
                   spec.memory_bytes(params, outputs=2 * nout),
                   f"storing {nout} states of {spec.size(params)} unknowns")
    v0_given = v0 if v0 is not None else u0
    v0 = initial_state(problem, settings, v0, u0, spec.init)
    t0 = time.perf_counter()
    pert = spec.perturbations
    tick = time_reporter(check_progress(progress), settings.t_end)
    if pert is None:
        sol = integrate(problem, v0, settings.t_eval(), settings, progress=tick, build=build)
    else:
        sol = integrate_perturbed(problem, v0, settings.t_eval(), settings, pert,
                                  progress=tick, build=build)
    init = spec.init if v0_given is None else None
    res = SimulationResult(problem, params, settings, sol, time.perf_counter() - t0, pert,
                           init)
    if not sol.success and raise_on_failure:
        raise SimulationError(f"{run_label(params, problem)} failed: {sol.message}", res)
    return res
