"""A validated sweep: every point's parameters and settings, and the store configuration."""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.experiments.steady import SteadyOptions, check_steady_run
from twistkit.experiments.sweep.grid import (
    INT_NAMES,
    KERNEL_NAMES,
    MAX_POINTS,
    PARAM_NAMES,
    PERTURBATION_NAMES,
    RUN_NAMES,
    normalise_grid,
)
from twistkit.graphs import GraphSpec
from twistkit.graphs.coupling_kernels import read_kernel_file
from twistkit.inputs import split_pinned
from twistkit.io import to_json
from twistkit.models.initial import from_description, read_initial_file
from twistkit.models.perturbations import Perturbations
from twistkit.models.spec import ModelSpec
from twistkit.params import Params, RunSettings
from twistkit.solve.sde import check_sde_cost

__all__ = ["SweepPlan", "plan_sweep", "plan_from_config", "input_digests", "read_inputs",
           "STORE_FORMAT"]

STORE_FORMAT = "twistkit-sweep/1"


@dataclass
class SweepPlan:
    """A validated sweep: every point's parameters, settings, stationarity options and model
    (``models``: the base ``model`` with a kernel axis applied), and the configuration (with
    its hash) that identifies the store."""

    names: tuple[str, ...]
    values: dict[str, np.ndarray]
    params: list[Params]
    settings: list[RunSettings]
    options: list[SteadyOptions]
    model: ModelSpec
    models: list[ModelSpec]
    config: dict[str, Any]
    config_hash: str

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(self.values[k]) for k in self.names)

    @property
    def size(self) -> int:
        return len(self.params)

    def point(self, index: int) -> dict[str, int | float]:
        """The grid values of point ``index`` (``{name: value}``, the first name slowest).

        Examples
        --------
        >>> import twistkit as tk
        >>> plan = plan_sweep(tk.Params(n=50, kappa=0.3), tk.RunSettings(t_end=20),
        ...                   {"b1": [0.1, 0.2], "seed": [0, 1]})
        >>> plan.point(1)
        {'b1': 0.1, 'seed': 1}
        """
        where = np.unravel_index(int(index), self.shape)
        return {k: (int(self.values[k][j]) if k in INT_NAMES else float(self.values[k][j]))
                for k, j in zip(self.names, where, strict=True)}

    def identity(self, index: int) -> dict[str, Any]:
        """What a stored record of point ``index`` must hold to be this plan's: the point's
        grid values and the configuration hash (:func:`twistkit.experiments.sweep.store.
        read_point` compares them)."""
        return {"point": self.point(index), "config_hash": self.config_hash}


def _graph_config(graph: Any) -> str | dict[str, Any]:
    """JSON form of a sweep's graph: a kind name, or the options of a ``GraphSpec``."""
    if isinstance(graph, str):
        return graph
    if not isinstance(graph, GraphSpec):
        raise ParameterError(
            "graph", type(graph).__name__, "a graph kind or a twistkit.graphs.GraphSpec "
            "(a sweep store must be able to rebuild its graph)"
        )
    if graph.graphon is not None:
        raise ParameterError("graph", "graphon", "a graph given by kind and options "
                             "(a sweep store must be able to rebuild its graph)")
    if graph.kind in ("ring", "complete"):
        return graph.kind
    return {
        "kind": graph.kind,
        "graph_seed": int(graph.graph_seed),
        "sparsity": graph.sparsity,
        "adjacency": None if graph.adjacency is None else str(graph.adjacency),
    }


def input_digests(model: ModelSpec) -> dict[str, dict[str, str]]:
    """SHA-256 of every file the model names: the adjacency file, the kernel file and the
    control set's file (``--omegas`` enters by its values, in ``perturbations``).

    The digests are those of the bytes the model's parts read when they were made
    (:func:`twistkit.inputs.read_input_file`); nothing is read again here.  A configuration
    naming a file only by its path would silently accept a file overwritten under the same
    name (or the same relative path reached from another directory); with the contents'
    digest in the configuration, such a store is refused, and every build of a point checks
    the same digest.  Arrays given in place of an adjacency file are hashed by their values.
    """
    out: dict[str, dict[str, str]] = {}
    graph = model.graph
    if isinstance(graph, GraphSpec) and graph.adjacency is not None:
        if graph.adjacency_sha256 is not None:
            out["adjacency"] = {"sha256": graph.adjacency_sha256}
        else:
            out["adjacency"] = _matrix_digest(graph.adjacency)
    kernel = model.kernel
    if kernel is not None and kernel.sha256 is not None:
        out["kernel_file"] = {"sha256": kernel.sha256}
    pert = model.perturbations
    controlled = None if pert is None else pert.controlled
    if isinstance(controlled, str) and controlled.startswith("file:"):
        digest = split_pinned(controlled[len("file:"):])[1]
        if digest is not None:
            out["controlled"] = {"sha256": digest}
    return out


def read_inputs(model: ModelSpec) -> ModelSpec:
    """``model`` with every input file it names read again, now, once: the plan's points
    use these contents and the configuration records their digests.

    An adjacency file is hashed again (its :class:`~twistkit.graphs.GraphSpec` records the
    digest, and every point's build checks it), a kernel file is parsed again (the kernel
    holds its samples), a control set's file is read and pinned again, and so is the file of
    ``--init file:PATH``.  A model made
    before its file was overwritten therefore plans the new contents, consistently.
    """
    changes: dict[str, Any] = {}
    graph = model.graph
    if isinstance(graph, GraphSpec) and graph.adjacency_sha256 is not None:
        changes["graph"] = dataclasses.replace(graph, adjacency_sha256=None)
    kernel = model.kernel
    if kernel is not None and kernel.sha256 is not None:
        changes["kernel"] = read_kernel_file(kernel.text[len("file:"):], kernel.name)
    pert = model.perturbations
    controlled = None if pert is None else pert.controlled
    if pert is not None and isinstance(controlled, str) and controlled.startswith("file:"):
        path = split_pinned(controlled[len("file:"):])[0]
        changes["perturbations"] = pert.replace(controlled=f"file:{path}")
    init = model.init
    if init is not None and init.kind == "file":
        changes["init"] = read_initial_file(str(init.path))
    return dataclasses.replace(model, **changes) if changes else model


def _matrix_digest(source: Any) -> dict[str, str]:
    import scipy.sparse as sp

    m = sp.csr_matrix(source, dtype=float) if not sp.issparse(source) else source.tocsr()
    h = hashlib.sha256()
    for part in (np.asarray(m.shape), m.indptr, m.indices, np.asarray(m.data, float)):
        h.update(np.ascontiguousarray(part).tobytes())
    return {"sha256": h.hexdigest()}


class _Rotations:
    """``Omega_D`` of the target at a point, built once per model and parameters apart from
    the gains (which do not change it)."""

    def __init__(self) -> None:
        self._cache: dict[Any, float] = {}

    def __call__(self, model: ModelSpec, params: Params) -> float:
        base = params.replace(b1=0.0, b3=0.0)
        try:
            key: Any = (model, base)
            hash(key)
        except TypeError:  # e.g. an adjacency given as an array
            return float(model.build(base).Omega_D)
        if key not in self._cache:
            self._cache[key] = float(model.build(base).Omega_D)
        return self._cache[key]


def _graph_from_config(cfg: str | dict[str, Any]) -> str | GraphSpec:
    """Inverse of :func:`_graph_config`: a kind name or a ``GraphSpec``."""
    return cfg if isinstance(cfg, str) else GraphSpec(**cfg)


def plan_sweep(
    base_params: Params,
    settings: RunSettings | None,
    grid: Mapping[str, Any] | Sequence[str],
    model: ModelSpec | None = None,
    steady: SteadyOptions | None = None,
    save_final: bool = False,
) -> SweepPlan:
    """Validate every point of a sweep (``Params``, ``RunSettings``, steady options, model).

    Raises :class:`~twistkit.errors.ParameterError` naming the first bad parameter; nothing
    is computed or written.

    Examples
    --------
    >>> import twistkit as tk
    >>> plan = plan_sweep(tk.Params(n=50, q=1, kappa=0.3), tk.RunSettings(t_end=20),
    ...                   {"b1": [0.1, 0.2], "seed": [0, 1]})
    >>> plan.shape, plan.size
    ((2, 2), 4)
    """
    settings = settings or RunSettings()
    model = read_inputs(model or ModelSpec())
    steady = steady or SteadyOptions()
    values = normalise_grid(grid)
    names = tuple(values)
    size = math.prod(len(v) for v in values.values())
    if size > MAX_POINTS:
        raise ParameterError("grid", f"{size} points", f"at most {MAX_POINTS} points")
    graph_cfg = _graph_config(model.graph)
    if save_final and ("n" in names and model.is_network):
        raise ParameterError("save_final", True, "save_final only when n is not swept")
    rotation = _Rotations()
    plist: list[Params] = []
    slist: list[RunSettings] = []
    olist: list[SteadyOptions] = []
    mlist: list[ModelSpec] = []
    kernel_axes = [k for k in names if k in KERNEL_NAMES]
    if len(kernel_axes) > 1:
        raise ParameterError("grid", ", ".join(kernel_axes), "at most one kernel parameter",
                             "repeated")
    if kernel_axes:
        family = KERNEL_NAMES[kernel_axes[0]]
        if model.kernel is None or model.kernel.kind != family:
            raise ParameterError("grid", kernel_axes[0], f"a kernel {family}:VALUE in the model "
                                 f"to vary its parameter", "inconsistent")
    for combo in itertools.product(*(values[k] for k in names)):
        point = {
            k: (int(v) if k in INT_NAMES else float(v))
            for k, v in zip(names, combo, strict=True)
        }
        pchanges = {k: v for k, v in point.items() if k in PARAM_NAMES}
        schanges = {k: v for k, v in point.items() if k in RUN_NAMES}
        p = base_params.replace(**pchanges) if pchanges else base_params
        s = settings.replace(**schanges) if schanges else settings
        tm, ch = steady.resolve(s)
        m = model
        for k in kernel_axes:
            m = dataclasses.replace(model, kernel=f"{KERNEL_NAMES[k]}:{point[k]!r}")
        pert_changes = {k: v for k, v in point.items() if k in PERTURBATION_NAMES}
        if pert_changes:
            base_pert = m.perturbations or Perturbations()
            m = dataclasses.replace(m, perturbations=base_pert.replace(**pert_changes,
                                                                       swept=tuple(pert_changes)))
        m.check(p)
        if m.perturbations is not None:
            m.perturbations.check_settings(s)
        if m.perturbations is not None and m.perturbations.noise > 0:
            check_sde_cost(m.size(p), s.t_end, m.perturbations.dt)  # at least t_end
        so = SteadyOptions(t_max=tm, chunk=ch, rtol_r=steady.rtol_r, atol_r=steady.atol_r)
        # the point's whole run, as run_to_steady_state will check it: nothing fails later
        check_steady_run(p, s, m, so, rotation=rotation(m, p))
        mlist.append(m)
        plist.append(p)
        slist.append(s)
        olist.append(so)
    config = {
        "format": STORE_FORMAT,
        "base_params": base_params.to_dict(),
        "settings": settings.to_dict(),
        "grid": {k: values[k].tolist() for k in names},
        "model": model.model,
        "graph": graph_cfg,
        "modes": model.modes if not model.is_network else None,
        "t_max": steady.t_max,
        "chunk": steady.chunk,
        "rtol_r": steady.rtol_r,
        "atol_r": steady.atol_r,
        "save_final": bool(save_final),
    }
    if model.kernel is not None:  # absent for the box of kappa: older stores keep their hash
        config["kernel"] = model.kernel.text
    if model.perturbations is not None:  # absent by default, as the kernel
        config["perturbations"] = model.perturbations.to_dict()
    if model.init is not None:  # absent for the paper's start: older stores keep their hash
        config["init"] = model.init.describe()
    inputs = input_digests(model)
    if inputs:  # absent without input files: older stores keep their hash
        config["inputs"] = inputs
    config = json.loads(to_json(config))
    digest = hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()
    return SweepPlan(names, values, plist, slist, olist, model, mlist, config, digest)


def plan_from_config(config: dict[str, Any]) -> SweepPlan:
    """The plan of a stored configuration (``sweep.json``)."""
    base = dict(config["base_params"])
    settings = dict(config["settings"])
    if settings.get("max_step") == "inf":
        settings["max_step"] = math.inf
    pert = config.get("perturbations")
    model = ModelSpec(config["model"], _graph_from_config(config["graph"]),
                      config["modes"] or 256, kernel=config.get("kernel"),
                      perturbations=None if pert is None else Perturbations.from_dict(pert),
                      init=from_description(config.get("init")))
    steady = SteadyOptions(config["t_max"], config["chunk"], config["rtol_r"], config["atol_r"])
    return plan_sweep(Params(**base), RunSettings(**settings), config["grid"], model, steady,
                      config["save_final"])
