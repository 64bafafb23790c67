"""twistkit: feedback control of twisted states in Kuramoto oscillator networks.

The public API is re-exported here (loaded on first use, so ``import twistkit`` stays
cheap); see the README for a tour and ``docs/architecture.md`` for the layers.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

#: Public name -> module that defines it.
_EXPORTS = {
    "Params": "twistkit.params",
    "RunSettings": "twistkit.params",
    "ParameterError": "twistkit.errors",
    "parse_expr": "twistkit.expressions",
    "default_omega": "twistkit.params",
    "Coupling": "twistkit.graphs",
    "RingCoupling": "twistkit.graphs",
    "CompleteCoupling": "twistkit.graphs",
    "DenseCoupling": "twistkit.graphs",
    "SparseCoupling": "twistkit.graphs",
    "SumCoupling": "twistkit.graphs",
    "WindowCoupling": "twistkit.graphs",
    "GraphSpec": "twistkit.graphs",
    "make_graph": "twistkit.graphs",
    "Graphon": "twistkit.graphs",
    "NearestNeighbourGraphon": "twistkit.graphs",
    "read_adjacency": "twistkit.graphs",
    "Problem": "twistkit.models.base",
    "KernelSpec": "twistkit.models.base",
    "ModelSpec": "twistkit.models.spec",
    "make_problem": "twistkit.models.spec",
    "KuramotoProblem": "twistkit.models.network",
    "ContinuumProblem": "twistkit.models.continuum",
    "integrate": "twistkit.solve.integrate",
    "METHODS": "twistkit.solve.integrate",
    "Solution": "twistkit.solve.solution",
    "Status": "twistkit.solve.solution",
    "leading_term": "twistkit.estimators",
    "max_deviation": "twistkit.estimators",
    "order_parameter": "twistkit.estimators",
    "rotation": "twistkit.estimators",
    "open_dataset": "twistkit.io",
    "write_netcdf": "twistkit.io",
    "simulate": "twistkit.experiments.simulate",
    "SimulationResult": "twistkit.experiments.simulate",
    "SimulationError": "twistkit.experiments.simulate",
    "wrap": "twistkit.experiments.simulate",
    "run_to_steady_state": "twistkit.experiments.steady",
    "SteadyState": "twistkit.experiments.steady",
    "SteadyOptions": "twistkit.experiments.steady",
    "simulate_ensemble": "twistkit.experiments.ensemble",
    "EnsembleResult": "twistkit.experiments.ensemble",
    "Execution": "twistkit.experiments.cluster",
    "run_sweep": "twistkit.experiments.sweep",
    "open_sweep": "twistkit.experiments.sweep",
    "SweepResult": "twistkit.experiments.sweep",
    "bifurcation_diagram": "twistkit.experiments.bifurcation",
    "convergence_study": "twistkit.experiments.convergence",
    "ConvergenceResult": "twistkit.experiments.convergence",
    "ConvergenceOptions": "twistkit.experiments.convergence_options",
    "StudyNetworks": "twistkit.experiments.convergence_options",
    "StudyRuns": "twistkit.experiments.convergence_options",
    "ContinuumResolution": "twistkit.experiments.convergence_options",
    "CriticalGain": "twistkit.experiments.convergence_options",
    "InitialProfile": "twistkit.experiments.convergence_options",
    "InitialCondition": "twistkit.models.initial",
    "parse_initial": "twistkit.models.initial",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'twistkit' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
