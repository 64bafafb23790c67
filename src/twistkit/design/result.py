"""The outcome of a control design: the gains, each requirement's value and slack, the
certificate, the evaluations counted, and for an infeasible request the conflicts."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["RequirementValue", "DesignResult"]


@dataclass(frozen=True)
class RequirementValue:
    """One requirement at the chosen gains: its value, its bound and the slack
    (``>= 0`` when met; how far inside the bound)."""

    name: str
    value: float | None
    bound: float
    slack: float | None

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "value": self.value, "bound": self.bound,
                "slack": self.slack}


@dataclass
class DesignResult:
    """What :func:`twistkit.design.design` found.

    Attributes
    ----------
    feasible : bool
        Whether some gains meet every requirement.
    b1, b3 : float or None
        The optimal gains (``None`` when infeasible).
    controlled : str
        The control set (``all``, ``every:m``, ``fraction:p``, ``file:PATH``).
    state : str or None
        The chosen state: ``twisted``, ``modulated`` or ``oscillating``.
    objective : float or None
        The objective at the optimum.
    requirements : list of RequirementValue
        Each requirement's value, bound and slack at the chosen gains.
    certificate : dict
        Spectral abscissa, critical delay, predicted rms, branch amplitude, basin interval
        (those the requirements ask for).
    evaluations : dict
        Model evaluations by kind (spectra, branch points, basin samples, simulations).
    conflicts : list of str
        For an infeasible request: the requirements that conflict and by how much.
    boundaries : dict
        Each requirement's boundary in the ``(b1, b3)`` plane (for the figure).
    objective_kind : str
        ``gains`` or ``effort`` (the :class:`~twistkit.design.Objective` minimised).
    verify : dict or None
        Simulations at the optimum beside the predictions.
    problem : str
        A label of the design problem.

    Examples
    --------
    >>> res = DesignResult(True, 0.6, 0.0, "all", "twisted", 0.6, "gains",
    ...                    evaluations={"spectra": 12, "simulations": 1})
    >>> res.n_evaluations
    13
    >>> res.to_dict()["gains"]
    {'b1': 0.6, 'b3': 0.0}
    """

    feasible: bool
    b1: float | None
    b3: float | None
    controlled: str
    state: str | None
    objective: float | None
    objective_kind: str
    requirements: list[RequirementValue] = field(default_factory=list)
    certificate: dict[str, Any] = field(default_factory=dict)
    evaluations: dict[str, int] = field(default_factory=dict)
    conflicts: list[str] = field(default_factory=list)
    boundaries: dict[str, Any] = field(default_factory=dict)
    verify: dict[str, Any] | None = None
    problem: str = ""

    @property
    def n_evaluations(self) -> int:
        """Every model evaluation counted."""
        return int(sum(self.evaluations.values()))

    def to_dict(self) -> dict[str, Any]:
        """The ``--json`` object."""
        return {
            "feasible": self.feasible,
            "gains": None if not self.feasible else {"b1": self.b1, "b3": self.b3},
            "controlled": self.controlled,
            "state": self.state,
            "objective": self.objective,
            "objective_kind": self.objective_kind,
            "requirements": [r.to_dict() for r in self.requirements],
            "certificate": dict(self.certificate),
            "evaluations": self.n_evaluations,
            "evaluations_by_kind": dict(self.evaluations),
            "conflicts": list(self.conflicts),
            "verify": self.verify,
            "problem": self.problem,
        }
