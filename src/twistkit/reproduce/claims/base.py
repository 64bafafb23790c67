"""What a claim is, the tolerance rules that decide it, and what claims are evaluated on.

A :class:`Claim` has an ``id``, the ``statement`` (quoted or paraphrased from the paper, with
its figure or section), the ``paper`` value, ``ours``, the ``rule`` deciding agreement and the
verdict ``agrees`` (``None`` when it could not be evaluated, e.g. a needed module is missing).

Tolerance rules (module functions, tested on synthetic inputs):

* :func:`about_at_most` -- "about X at most": our maximum lies within one decade of ``X``
  (``X/10 <= ours <= 10 X``), the resolution of a statement given as a power of ten.
* :func:`at_most` -- our value does not exceed a bound derived from the statement.
* :func:`relative` -- ``|ours - ref| <= tol |ref|``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "Claim",
    "about_at_most",
    "at_most",
    "relative",
    "all_true",
    "ClaimContext",
    "VISUAL",
    "fmt",
    "final_value",
    "fit_residual",
    "theory_missing",
]


@dataclass
class Claim:
    """One numerical statement of the paper and our verdict on it."""

    id: str
    statement: str
    source: str
    paper: str
    ours: str
    rule: str
    agrees: bool | None
    note: str = ""
    values: dict = field(default_factory=dict)
    #: "simulation" (statements about the runs of sections 5-6) or "theory" (sections 1-4).
    group: str = "simulation"

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


# ------------------------------------------------------------------ tolerance rules
def about_at_most(ours: float, paper: float) -> bool:
    """``True`` iff ``paper / 10 <= ours <= 10 paper`` ("about ``paper`` at most")."""
    if not (math.isfinite(ours) and paper > 0):
        return False
    return paper / 10.0 <= abs(ours) <= 10.0 * paper


def at_most(ours: float, bound: float) -> bool:
    """``True`` iff ``ours`` is finite and ``<= bound``."""
    return bool(math.isfinite(ours) and ours <= bound)


def relative(ours: float, ref: float, tol: float) -> bool:
    """``True`` iff ``|ours - ref| <= tol |ref|``."""
    return bool(math.isfinite(ours) and math.isfinite(ref) and abs(ours - ref) <= tol * abs(ref))


def all_true(flags) -> bool:
    flags = list(flags)
    return bool(flags) and all(bool(f) for f in flags)


def fmt(x: float) -> str:
    """``x`` to three significant digits (as given when not a finite number).

    Examples
    --------
    >>> fmt(0.000123456), fmt(float("inf"))
    ('0.000123', 'inf')
    """
    return f"{x:.3g}" if x is not None and math.isfinite(x) else str(x)


@dataclass
class ClaimContext:
    """What the claims are evaluated on.

    ``panel_run(fig_id, label)`` returns the cached run ``Dataset`` of a trajectory panel;
    ``bif(fig_id)`` the bifurcation figure's dataset (``None`` if not computed);
    ``evidence`` extra runs (``{"network_target": {label: Dataset}}``); ``theory`` the
    theory modules (``TheoryModules`` of :mod:`twistkit.reproduce.pipeline`) or ``None``.
    """

    experiments: dict
    panel_run: Callable[[str, str], Any]
    bif: Callable[[str], Any]
    t_end: float
    evidence: dict = field(default_factory=dict)
    theory: Any = None

    def panels(self, fig_id: str, column: str | None = None):
        ps = self.experiments[fig_id].panels
        return [p for p in ps if column is None or p.column == column]

    def summary(self, fig_id: str, label: str) -> dict:
        import json

        return json.loads(self.panel_run(fig_id, label).attrs["summary"])


def final_value(ds, name: str) -> float:
    """The last value of the variable ``name`` of a run's dataset."""
    return float(ds[name].values[-1])


def fit_residual(ds) -> tuple[float, float]:
    """``(max_k |u_k - leading term|, r)`` of the final state."""
    from twistkit.estimators import leading_term, leading_term_profile

    u = ds["u_final"].values
    q = int(ds.attrs["q"])
    n = u.size
    fit = leading_term(u, q, offset=1)
    prof = leading_term_profile(fit, q, np.arange(1, n + 1) / n)
    return float(np.max(np.abs(u - prof))), float(fit.r)


#: Visual resolution of the paper's phase plots: 1% of their 2 pi ordinate range.
VISUAL = 0.01 * 2 * math.pi


def theory_missing(cid, statement, source, paper):
    """The claim ``cid`` not evaluated, since :mod:`twistkit.theory` is missing."""
    return Claim(cid, statement, source, paper, "not evaluated",
                 "needs twistkit.theory (not installed in this checkout)", None)
