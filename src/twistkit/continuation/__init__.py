"""Numerical continuation of twisted, modulated and oscillating branches (issue 11).

BifurcationKit.jl's split: a *problem* (:class:`RelativeEquilibriumProblem`, built from a
:class:`twistkit.KuramotoProblem` / :class:`twistkit.ContinuumProblem`), an *algorithm*
(pseudo-arclength, :mod:`.palc`), validated *options* (:class:`ContinuationOptions`) and a
*result* (:class:`Branches`, convertible to xarray, saved atomically and read back by
:func:`open_branches`).  See ``docs/continuation.md``.
"""

from twistkit.continuation.branches import (
    Branch,
    Branches,
    Event,
    UserPoint,
    open_branches,
)
from twistkit.continuation.driver import (
    continuation,
    km_orbit_defect,
    solve_at,
    switch_branch,
)
from twistkit.continuation.jacobian import (
    spectral_derivative_matrix,
)
from twistkit.continuation.options import PARAMETERS, ContinuationOptions
from twistkit.continuation.palc import pseudo_arclength
from twistkit.continuation.problem import RelativeEquilibriumProblem
from twistkit.continuation.twisted import (
    critical_points,
    first_instability,
    twisted_branch,
    twisted_spectrum,
)

__all__ = [
    "Branch",
    "Branches",
    "Event",
    "UserPoint",
    "open_branches",
    "continuation",
    "km_orbit_defect",
    "solve_at",
    "switch_branch",
    "spectral_derivative_matrix",
    "PARAMETERS",
    "ContinuationOptions",
    "pseudo_arclength",
    "RelativeEquilibriumProblem",
    "critical_points",
    "first_instability",
    "twisted_branch",
    "twisted_spectrum",
]
