"""The paper's numerical statements as checkable claims.

* :mod:`~twistkit.reproduce.claims.base` -- :class:`Claim`, the tolerance rules
  (:func:`about_at_most`, :func:`at_most`, :func:`relative`, :func:`all_true`) and
  :class:`ClaimContext`, what the claims are evaluated on;
* :mod:`~twistkit.reproduce.claims.simulation` -- the claims about the runs of sections 5-6;
* :mod:`~twistkit.reproduce.claims.branches` -- the continued branches against the runs and
  the normal form;
* :mod:`~twistkit.reproduce.claims.analytic` -- the claims about the theory (sections 1-4),
  :func:`theory_claims`;
* :mod:`~twistkit.reproduce.claims.evaluate` -- :func:`evaluate_claims`, all of them in
  report order (:data:`CLAIM_IDS`).

Each claim's rule and its tolerance are printed in the report next to the verdict.
"""

from __future__ import annotations

from twistkit.reproduce.claims.analytic import theory_claims
from twistkit.reproduce.claims.base import (
    Claim,
    ClaimContext,
    about_at_most,
    all_true,
    at_most,
    relative,
)
from twistkit.reproduce.claims.evaluate import CLAIM_IDS, evaluate_claims

__all__ = [
    "Claim",
    "about_at_most",
    "at_most",
    "relative",
    "all_true",
    "ClaimContext",
    "evaluate_claims",
    "theory_claims",
    "CLAIM_IDS",
]
