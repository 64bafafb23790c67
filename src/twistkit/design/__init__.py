"""Control design: the least feedback ``(b1, b3)`` (and control set) that meets a
researcher's requirements on the controlled twisted state, with a certificate.

:func:`design` takes a :class:`DesignProblem`, :class:`Requirements` (with
:class:`NoiseBound`, :class:`BasinBound`), an :class:`Objective` and :class:`DesignOptions`
and returns a :class:`DesignResult`; :func:`verify_design` simulates at the optimum and
:func:`brute_force` is the grid search it is checked against.  See ``docs/howto/design.md``.
"""

from twistkit.design.brute import BruteForce, brute_force
from twistkit.design.linear import Counter, TwistedLinear
from twistkit.design.requirements import (
    OBJECTIVES,
    REQUIREMENT_NAMES,
    BasinBound,
    DesignProblem,
    NoiseBound,
    Objective,
    Requirements,
)
from twistkit.design.result import DesignResult, RequirementValue
from twistkit.design.run import run_design
from twistkit.design.solve import DesignOptions, critical_gain, design
from twistkit.design.verify import VerifyOptions, verify_design

__all__ = [
    "design", "DesignProblem", "Requirements", "NoiseBound", "BasinBound", "Objective",
    "DesignOptions", "DesignResult", "RequirementValue", "TwistedLinear", "Counter",
    "run_design", "critical_gain", "brute_force", "BruteForce", "verify_design", "VerifyOptions",
    "OBJECTIVES", "REQUIREMENT_NAMES",
]
