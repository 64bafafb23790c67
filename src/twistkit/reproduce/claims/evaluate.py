"""All the claims in report order (:func:`evaluate_claims`, :data:`CLAIM_IDS`) and why a claim
may not agree (:data:`EXPLANATIONS`)."""

from __future__ import annotations

from twistkit.reproduce.claims import analytic
from twistkit.reproduce.claims.base import Claim, ClaimContext
from twistkit.reproduce.claims.branches import continued_claims, fig_4a_claims
from twistkit.reproduce.claims.simulation import simulation_claims

__all__ = ["evaluate_claims", "EXPLANATIONS", "CLAIM_IDS"]


def evaluate_claims(ctx: ClaimContext, theory_claims: list[Claim] | None = None) -> list[Claim]:
    """Evaluate every claim on ``ctx`` (see :data:`CLAIM_IDS` for the list).

    ``theory_claims``: the result of
    :func:`~twistkit.reproduce.claims.analytic.theory_claims` for ``ctx.theory`` if already
    computed (the reproduction computes it on a worker, in parallel); else computed here.
    """
    c = simulation_claims(ctx)
    c.extend(continued_claims(ctx))
    cont_4a = fig_4a_claims(ctx)
    if theory_claims is None:
        theory_claims = analytic.theory_claims(ctx.theory)
    theory_claims = list(theory_claims)
    for claim in theory_claims + cont_4a:
        claim.group = "theory"
    c.extend(cont_4a)
    c.extend(theory_claims)
    for claim in c:
        if claim.agrees is False and claim.id in EXPLANATIONS:
            claim.note = (claim.note + " " if claim.note else "") + EXPLANATIONS[claim.id]
    return c


#: Why a claim may not agree, from the evidence collected for it (docs/errata.md has more).
EXPLANATIONS = {
    "beta1sigma-kappa05": (
        "The paper's closed form is three times too large: its own eq. (23) with the "
        "kappa = 1/2 coefficients gives cos s sin^2 s / (2 (4 - 3 cos^2 s)), confirmed by the "
        "Galerkin normal form and CL simulations (errata E5, E6)."
    ),
    "beta1sigma-sign": (
        "Fails only for q = 3, kappa = 0.4 at small sigma (< about 0.07): there beta1sigma-bar "
        "tends to beta1bar = beta1 + delta1 rho1 / mu_2q, which the paper's own Table 1 "
        "values make -0.0019 < 0 (errata R3)."
    ),
    "stable-below-kappa-q": (
        "Fails in a thin window just below kappa_q for q = 2-4: there a mode l < q turns "
        "unstable before mode q (chi1(l, q) > 0 while chi1(q, q) < 0), so the extra condition "
        "of Remark rmk:3a(ii), chi1(l, q) < 0 for l < 2q, does not hold; the exact finite-n "
        "spectrum (n = 4000) confirms it (errata R4)."
    ),
    "muj-negative-range": (
        "For q = 2-4 the hypothesis fails on all of (0, kappa_q]: there a mode l < q is less "
        "stable than mode q (chi1(l, q) > chi1(q, q); Prop. prop:3a(iv) only covers l >= 2q), "
        "so b1q is not the critical gain; confirmed by the exact finite-n spectrum and the dense "
        "Jacobian. It holds near kappa = 1/2 and for q = 1 (errata R4)."
    ),
    "dev-6a-left": (
        "Not reproduced: the slowest mode decays like exp(-(b1 - b1q) t) = exp(-0.02 * 1000) "
        "= 2e-9 from an initial amplitude of about 0.1 (the random initial condition), which "
        "predicts about 1e-10, as found for seeds 0-3 (8e-11 to 1.3e-10 for the worst q) and "
        "looser tolerances; the paper's 1e-11 is a decade below that (errata)."
    ),
}


#: Identifiers of the claims, in report order (kept in sync by a test).
CLAIM_IDS = (
    "dev-5-left", "dev-6a-left", "dev-6b-left", "omega-t-5a", "omega-t-5b", "omega-t-target",
    "no-rotation-5b", "osc-5b-right", "osc-5b-left", "osc-6b-right", "osc-6b-left",
    "modulated-5a", "modulated-6a", "pairs-5a1", "converged-5a1", "converged-5b1", "converged-6a1",
    "converged-6b1", "fit-5a2", "fit-5b2", "fit-6a2", "fit-6b2", "caption-5a1p",
    "fit-5a3-bcd", "fit-5a3-q1-exception", "fit-5b3", "fit-6a3", "fit-6b3", "b1-straddle-5a1",
    "b1-straddle-5b1", "b1-straddle-6a1", "b1-straddle-6b1", "period-5b1", "period-6b1",
    "bif-5a4-bc", "bif-5a4-ad", "bif-5b4", "bif-6a4", "bif-6b4", "bif-zero-5a4", "bif-zero-5b4",
    "bif-zero-6a4", "bif-zero-6b4", "bif-cont-5a4", "bif-cont-5b4", "bif-cont-6a4",
    "bif-cont-6b4", "bif-cont-onset-5a4", "bif-cont-onset-5b4", "bif-cont-onset-6a4",
    "bif-cont-onset-6b4", "cont-4a-super", "cont-4a-sub",
    "cont-4a-map-degenerate", "cont-4a-map-fold", "prop3a-i", "prop3a-ii",
    "prop3a-iv", "prop3b", "zeta0",
    "b1q-kappa05", "beta1bar-kappa05",
    "beta1sigma-kappa05", "b1q-positive-04", "beta1sigma-sign",
    "prop3a-iii", "chi1-11-dominant", "stable-below-kappa-q", "mu2q-negative",
    "muj-negative-range", "beta1sigma-q-independent", "beta1bar-negative-q1", "omega-d-limit",
    "ts-exact", "tsol-exact-cl", "uncontrolled-kappa05-unstable",
)
