"""twistkit: feedback control of twisted states in Kuramoto oscillator networks.

The public API is re-exported here; see the README for a tour.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .continuum import ContinuumProblem
from .convergence import ConvergenceResult, convergence_study
from .estimators import leading_term, max_deviation, order_parameter, rotation
from .graphons import Graphon, NearestNeighbourGraphon, read_adjacency
from .graphs import (
    CompleteCoupling,
    Coupling,
    DenseCoupling,
    GraphSpec,
    RingCoupling,
    SparseCoupling,
    SumCoupling,
    WindowCoupling,
    make_graph,
)
from .integrate import METHODS, Solution, Status, integrate
from .io import open_dataset, write_netcdf
from .model import KuramotoProblem
from .params import ParameterError, Params, RunSettings, default_omega, parse_expr
from .simulate import SimulationError, SimulationResult, simulate, wrap
from .steady import SteadyState, run_to_steady_state
from .sweep import open_sweep, run_sweep


def __getattr__(name: str):
    # numba-backed modules load on first use, so ``import twistkit`` stays cheap
    if name in ("simulate_ensemble", "EnsembleResult"):
        from . import ensemble

        return getattr(ensemble, name)
    if name == "kernels":
        import importlib

        return importlib.import_module(".kernels", __name__)
    raise AttributeError(f"module 'twistkit' has no attribute {name!r}")


__all__ = [
    "__version__",
    "Params",
    "RunSettings",
    "ParameterError",
    "parse_expr",
    "default_omega",
    "Coupling",
    "RingCoupling",
    "CompleteCoupling",
    "DenseCoupling",
    "make_graph",
    "SparseCoupling",
    "SumCoupling",
    "WindowCoupling",
    "GraphSpec",
    "Graphon",
    "NearestNeighbourGraphon",
    "read_adjacency",
    "convergence_study",
    "ConvergenceResult",
    "KuramotoProblem",
    "ContinuumProblem",
    "integrate",
    "METHODS",
    "Solution",
    "Status",
    "simulate",
    "SimulationResult",
    "SimulationError",
    "wrap",
    "leading_term",
    "max_deviation",
    "order_parameter",
    "rotation",
    "open_dataset",
    "write_netcdf",
    "run_to_steady_state",
    "SteadyState",
    "run_sweep",
    "open_sweep",
    "simulate_ensemble",
    "EnsembleResult",
]
