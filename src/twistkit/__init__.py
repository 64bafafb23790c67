"""twistkit: feedback control of twisted states in Kuramoto oscillator networks.

The public API is re-exported here; see the README for a tour.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .continuum import ContinuumProblem
from .estimators import leading_term, max_deviation, order_parameter, rotation
from .graphs import CompleteCoupling, Coupling, DenseCoupling, RingCoupling, make_graph
from .integrate import METHODS, Solution, Status, integrate
from .io import open_dataset, write_netcdf
from .model import KuramotoProblem
from .params import ParameterError, Params, RunSettings, default_omega, parse_expr
from .simulate import SimulationError, SimulationResult, simulate, wrap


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
    "simulate_ensemble",
    "EnsembleResult",
]
