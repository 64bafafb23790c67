"""twistkit: feedback control of twisted states in Kuramoto oscillator networks.

The public API is re-exported here (loaded on first use, so ``import twistkit`` stays
cheap); see the README for a tour and ``docs/explanation/architecture.md`` for the layers.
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
    # theory: spectrum, critical gains, centre-manifold coefficients
    "analyse": "twistkit.theory.predictions",
    "critical_b1": "twistkit.theory.spectrum",
    "b1q": "twistkit.theory.spectrum",
    "cl_eigenvalues": "twistkit.theory.spectrum",
    "finite_n_eigenvalues": "twistkit.theory.spectrum",
    "finite_n_critical_b1": "twistkit.theory.spectrum",
    "graph_critical_b1": "twistkit.theory.spectrum",
    "is_stable": "twistkit.theory.spectrum",
    "coefficients": "twistkit.theory.normal_form",
    "NormalFormCoefficients": "twistkit.theory.normal_form",
    "predicted_r": "twistkit.theory.normal_form",
    "hopf_period": "twistkit.theory.normal_form",
    "beta1sigma_half": "twistkit.theory.normal_form",
    # robustness: delay, noise, heterogeneity, partial control
    "twisted_spectrum": "twistkit.theory.robustness.spectra",
    "jacobian_row": "twistkit.theory.robustness.spectra",
    "critical_delay": "twistkit.theory.robustness.delay",
    "DelayThreshold": "twistkit.theory.robustness.delay",
    "delay_stability_chart": "twistkit.theory.robustness.delay",
    "DelayChart": "twistkit.theory.robustness.delay",
    "noise_msd": "twistkit.theory.robustness.noise",
    "frequency_offsets": "twistkit.models.perturbations",
    "response_rms": "twistkit.theory.robustness.heterogeneity",
    "heterogeneity_margin": "twistkit.theory.robustness.heterogeneity",
    "control_mask": "twistkit.models.perturbations",
    "partial_control": "twistkit.theory.robustness.partial",
    "partial_control_eigenvalues": "twistkit.theory.robustness.partial",
    "PartialControl": "twistkit.theory.robustness.partial",
    "rms_deviation": "twistkit.theory.robustness.summary",
    "robustness_predictions": "twistkit.theory.robustness.summary",
    "solve_dde": "twistkit.solve.dde",
    "DDEOptions": "twistkit.solve.dde",
    "solve_sde": "twistkit.solve.sde",
    "SDEOptions": "twistkit.solve.sde",
    # continuation
    "continuation": "twistkit.continuation.driver",
    "ContinuationOptions": "twistkit.continuation.options",
    "EventOptions": "twistkit.continuation.options",
    "SwitchOptions": "twistkit.continuation.options",
    "NewtonOptions": "twistkit.continuation.base",
    "PseudoArclength": "twistkit.continuation.palc",
    "open_branches": "twistkit.continuation.branches",
    "EventCurves": "twistkit.continuation.curves",
    "CurveOptions": "twistkit.continuation.curves",
    "curve_continuation": "twistkit.continuation.curves",
    "Curves": "twistkit.continuation.curve_results",
    "stability_map": "twistkit.continuation.maps",
    "MapOptions": "twistkit.continuation.maps",
    "StabilityMap": "twistkit.continuation.maps",
    # control design
    "design": "twistkit.design.solve",
    "run_design": "twistkit.design.run",
    "DesignProblem": "twistkit.design.requirements",
    "Requirements": "twistkit.design.requirements",
    "NoiseBound": "twistkit.design.requirements",
    "BasinBound": "twistkit.design.requirements",
    "Objective": "twistkit.design.requirements",
    "DesignOptions": "twistkit.design.solve",
    "DesignResult": "twistkit.design.result",
    "verify_design": "twistkit.design.verify",
    "VerifyOptions": "twistkit.design.verify",
    "FunctionProblem": "twistkit.solve.forms",
    "Branches": "twistkit.continuation.branches",
    "Branch": "twistkit.continuation.branches",
    "Event": "twistkit.continuation.branches",
    # basins of attraction
    "run_basin": "twistkit.experiments.basin.run",
    "run_basin_grid": "twistkit.experiments.basin.grid",
    "BasinOptions": "twistkit.experiments.basin.options",
    "Sampling": "twistkit.experiments.basin.options",
    "Schedule": "twistkit.experiments.basin.options",
    "BasinResult": "twistkit.experiments.basin.result",
    "BasinGridResult": "twistkit.experiments.basin.grid",
    "open_basin_store": "twistkit.experiments.basin.grid",
    "winding_number": "twistkit.experiments.basin.classify",
    # figures
    "plot_branches": "twistkit.viz.continuation",
    "plot_winding_distribution": "twistkit.viz.basin",
    "plot_target_fraction": "twistkit.viz.basin",
    "plot_convergence": "twistkit.viz.convergence",
    "plot_bifurcation": "twistkit.viz.bifurcation",
}

#: Names importable from the top level without an API page of their own (none at present:
#: every public name is in ``__all__`` and documented).
_ALSO: dict[str, str] = {}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name) or _ALSO.get(name)
    if module is None:
        raise AttributeError(f"module 'twistkit' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*__all__, *_ALSO])
