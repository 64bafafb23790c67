"""Numerical continuation of twisted, modulated and oscillating branches.

BifurcationKit.jl's split: ``continuation(problem, algorithm, options)`` takes a *problem*
(a :class:`twistkit.models.base.Problem`: :class:`twistkit.KuramotoProblem`,
:class:`twistkit.ContinuumProblem`; each bifurcating branch is a
:class:`RelativeEquilibriumProblem` built from it), an *algorithm* (a
:class:`ContinuationAlgorithm`: :class:`PseudoArclength`), validated *options*
(:class:`ContinuationOptions` with :class:`StepControl`, :class:`NewtonOptions`,
:class:`EventOptions` and :class:`SwitchOptions`; the event *detectors* are objects in
``EventOptions.detectors``) and returns a *result* (:class:`Branches` of :class:`Branch`,
:class:`Event`, :class:`UserPoint`, convertible to xarray, saved atomically and read back by
:func:`open_branches`).  See ``docs/continuation.md``.
"""

import sys as _sys
import types as _types

from twistkit.continuation.base import (
    ContinuationAlgorithm,
    NewtonOptions,
    StartPoint,
    StepControl,
    Trace,
)
from twistkit.continuation.branches import (
    Branch,
    Branches,
    BranchesFileError,
    Event,
    UserPoint,
    open_branches,
)
from twistkit.continuation.detectors import (
    DEFAULT_DETECTORS,
    BifurcationDetector,
    Detector,
    FoldDetector,
    PeriodDoublingDetector,
    UserPointDetector,
)
from twistkit.continuation.driver import (
    continuation,
    continuation_model,
    km_orbit_defect,
)
from twistkit.continuation.jacobian import spectral_derivative_matrix
from twistkit.continuation.newton import bordered_newton, solve_at
from twistkit.continuation.options import (
    PARAMETERS,
    ContinuationOptions,
    EventOptions,
    SwitchOptions,
    parameter_value,
)
from twistkit.continuation.palc import PseudoArclength, pseudo_arclength
from twistkit.continuation.points import PointData, Spectrum
from twistkit.continuation.problem import RelativeEquilibriumProblem
from twistkit.continuation.switching import switch_branch, switch_secondary
from twistkit.continuation.twisted import (
    critical_points,
    first_instability,
    twisted_branch,
    twisted_spectrum,
)

__all__ = [
    "continuation",
    "continuation_model",
    "ContinuationAlgorithm",
    "PseudoArclength",
    "pseudo_arclength",
    "ContinuationOptions",
    "StepControl",
    "NewtonOptions",
    "EventOptions",
    "SwitchOptions",
    "PARAMETERS",
    "parameter_value",
    "Detector",
    "FoldDetector",
    "BifurcationDetector",
    "PeriodDoublingDetector",
    "UserPointDetector",
    "DEFAULT_DETECTORS",
    "Branch",
    "Branches",
    "Event",
    "UserPoint",
    "open_branches",
    "BranchesFileError",
    "Spectrum",
    "PointData",
    "StartPoint",
    "Trace",
    "RelativeEquilibriumProblem",
    "bordered_newton",
    "solve_at",
    "switch_branch",
    "switch_secondary",
    "km_orbit_defect",
    "spectral_derivative_matrix",
    "critical_points",
    "first_instability",
    "twisted_branch",
    "twisted_spectrum",
]


class _CallablePackage(_types.ModuleType):
    """This package, callable as its driver: ``twistkit.continuation(problem, algorithm,
    options)`` is :func:`continuation` whichever of the two ``twistkit.continuation`` names."""

    def __call__(self, *args: object, **kwargs: object) -> Branches:
        return continuation(*args, **kwargs)  # type: ignore[arg-type]


_sys.modules[__name__].__class__ = _CallablePackage
