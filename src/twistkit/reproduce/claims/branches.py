"""The claims about the continued branches: the continued (CL) branch against the simulated
``r``, its bifurcation point against the network's finite-n critical gain, and fig:4a's
branches against the cubic normal form.  Not statements of the paper: they check the
continuation against the simulations and the theory."""

from __future__ import annotations

import math

import numpy as np

from twistkit.reproduce.claims.base import Claim, ClaimContext, fmt, theory_missing

__all__ = ["CONT_REL", "continued_claims", "fig_4a_claims"]

#: Relative tolerance of the continued (CL) against the simulated (KM) r: the O(1/n)
#: finite-size difference reaches 4 % at n = 1000 for q = 1, kappa = 0.4 (measured).
CONT_REL = 0.05


def _c_cont_sim(ctx, fig):
    """Continued branch (CL) against the simulated ``r`` at the converged, stable points."""
    cid = f"bif-cont-{fig[4:]}"
    st = (f"{fig}: the continued branch predicts the simulated r at t_end at every converged "
          "point where it is stable (not a statement of the paper)")
    if ctx.theory is None:
        return theory_missing(cid, st, fig, "agreement with the continued branch")
    ds = ctx.bif(fig)
    if ds is None or "r_cont_at" not in ds:
        return Claim(cid, st, fig, "agreement", "not computed", "", None)
    from twistkit.theory import normal_form

    n = int(ds.attrs["n"])
    vals = {}
    for lab in ds["panel"].values:
        sel = ds.sel(panel=lab)
        b1q = float(sel["b1q"])
        q, kappa, sigma, b3 = (float(sel[k]) for k in ("q", "kappa", "sigma", "b3"))
        for b1, r, r_c, stab in zip(sel["b1"].values, sel["r"].values, sel["r_cont_at"].values,
                                    sel["stable_cont_at"].values, strict=True):
            if abs(b1 - b1q) * ctx.t_end < 10 or not stab or not np.isfinite(r_c):
                continue
            rth = float(normal_form.predicted_r(b1, int(q), kappa, sigma, b3)) \
                if b1 < b1q else 0.0
            vals[f"({lab}) b1={b1:.4g}"] = {
                "simulated": float(r), "continued": float(r_c), "theory": rth,
                "diff": abs(float(r) - float(r_c)), "diff_theory": abs(float(r) - rth),
                "tol": CONT_REL * float(r_c) + 2.0 / n}
    if not vals:
        return Claim(cid, st, fig, "agreement", "no converged stable point",
                     "needs points with |b1 - b1q| t_end >= 10", None)
    worst = max(v["diff"] for v in vals.values())
    worst_th = max(v["diff_theory"] for v in vals.values())
    ok = all(v["diff"] <= v["tol"] for v in vals.values())
    return Claim(cid, st, fig, "agreement (continuation, CL M = "
                 f"{int(ds.attrs.get('cont_modes', 0))})",
                 f"max |r_sim - r_cont| = {fmt(worst)} over {len(vals)} points "
                 f"(leading-order theory: {fmt(worst_th)})",
                 f"|r_sim - r_cont| <= {CONT_REL:g} r_cont + 2/n at every converged point "
                 "where the continued solution is stable: the KM at n nodes differs from the "
                 "CL by O(1/n), in its onset (b1c_n - b1q, up to 1.5/n) and in its cubic "
                 "coefficient", ok, values=vals)


def _c_cont_onset(ctx, fig):
    """The continuation's bifurcation point against the network's finite-n critical gain."""
    cid = f"bif-cont-onset-{fig[4:]}"
    st = (f"{fig}: the bifurcation point located by continuation (CL) is within O(1/n) of "
          "the network's finite-n critical gain b1c_n")
    if ctx.theory is None:
        return theory_missing(cid, st, fig, "|b1_cont - b1c_n| = O(1/n)")
    ds = ctx.bif(fig)
    if ds is None or "b1_event_cont" not in ds:
        return Claim(cid, st, fig, "O(1/n)", "not computed", "", None)
    from twistkit.theory import spectrum

    n = int(ds.attrs["n"])
    vals = {}
    for lab in ds["panel"].values:
        sel = ds.sel(panel=lab)
        q, kappa, sigma = int(sel["q"]), float(sel["kappa"]), float(sel["sigma"])
        b1c = float(spectrum.finite_n_critical_b1(n, q, kappa, sigma)[0])
        ev = float(sel["b1_event_cont"])
        vals[f"({lab}) q={q}"] = {"continued": ev, "b1c_n": b1c, "diff": abs(ev - b1c)}
    worst = max(v["diff"] for v in vals.values())
    ok = all(np.isfinite(v["continued"]) for v in vals.values()) and worst <= 2.0 / n
    return Claim(cid, st, fig, "O(1/n)", f"max |b1_cont - b1c_n| = {fmt(worst)}",
                 f"<= 2/n = {fmt(2.0 / n)} for every panel (measured: 1.47/n at kappa = 0.4, "
                 "q = 1 and 4, for n = 100 and 1000; 0 at kappa = 1/2)", ok, values=vals)


def _c_cont_4a(ctx, lab: str):
    """fig:4a: the computed branch bifurcates to the side and with the stability that the
    sign of beta0 predicts, and matches the cubic normal form at onset."""
    sup = lab == "a"
    cid = "cont-4a-super" if sup else "cont-4a-sub"
    st = ("fig:4a(a), Theorem 4.1: for beta0 > 0 the bifurcating branch exists for "
          "b1 < b1q and is stable" if sup else
          "fig:4a(b), Remark 4.2(i): for beta0 < 0 the bifurcating branch exists for "
          "b1 > b1q and is unstable (computed: it turns back at a fold)")
    paper = "mu < 0, stable" if sup else "mu > 0, unstable"
    ds = ctx.bif("fig:4a")
    if ds is None or f"mu_{lab}" not in ds:
        return Claim(cid, st, "fig:4a", paper, "not computed", "", None)
    mu, r, stab = ds[f"mu_{lab}"].values, ds[f"r_{lab}"].values, ds[f"stable_{lab}"].values
    beta = float(ds.attrs[f"beta0_{lab}"])
    near = np.abs(mu) <= 0.02
    if not near.any():
        return Claim(cid, st, "fig:4a", paper, "no branch point near onset", "", None)
    side_ok = bool(np.all(mu[near] < 0)) if sup else bool(np.all(mu[near] > 0))
    stab_ok = bool(np.all(stab[near] == 1)) if sup else bool(np.all(stab[near] == 0))
    i = int(np.argmin(np.abs(mu)))
    ratio = float(r[i] ** 2 * beta / -mu[i])
    folds = ds[f"folds_{lab}"].values
    fold_ok = sup or folds.size > 0
    ok = side_ok and stab_ok and abs(ratio - 1) <= 0.05 and fold_ok
    ours = (f"{'mu < 0' if np.all(mu[near] < 0) else 'mu > 0' if np.all(mu[near] > 0) else 'both'}"
            f", {'stable' if np.all(stab[near] == 1) else 'unstable'}; "
            f"r^2 beta0 / (-mu) = {ratio:.4f} at mu = {fmt(float(mu[i]))}"
            + ("" if sup else f"; fold at mu = {', '.join(fmt(float(f)) for f in folds)}"))
    return Claim(cid, st, "fig:4a", paper, ours,
                 "side and stability at every point with |mu| <= 0.02; "
                 "|r^2 beta0/(-mu) - 1| <= 0.05 at the point nearest onset (the normal form "
                 "holds to O(mu))" + ("" if sup else "; a fold is located"), ok,
                 values={"ratio": ratio, "beta0": beta,
                         "folds": [float(f) for f in folds]})


def _c_map_degenerate(ctx):
    """fig:4a(c, d): the degenerate pitchfork of the maps against the closed-form beta."""
    cid = "cont-4a-map-degenerate"
    st = ("fig:4a(c, d), section 4: the bifurcation turns from super- to subcritical where "
          "beta changes sign; the degenerate pitchfork located on the continued pitchfork "
          "curve in b3 lies at the closed-form zero of beta (where it has one in [0, 1.5])")
    ds = ctx.bif("fig:4a")
    if ds is None or "b3_degenerate_c" not in ds.attrs:
        return Claim(cid, st, "fig:4a", "zero of beta", "not computed", "", None)
    vals, ok, parts = {}, True, []
    for lab in "cd":
        got, ref = float(ds.attrs[f"b3_degenerate_{lab}"]), float(ds.attrs[f"b3_beta_zero_{lab}"])
        ref = ref if ref <= 1.5 else math.nan
        q = int(ds.attrs[f"q_{'ab'[lab == 'd']}"])
        both_none = math.isnan(got) and math.isnan(ref)
        diff = abs(got - ref) if not both_none else 0.0
        ok = ok and (both_none or diff <= 1e-6)
        vals[f"({lab}) q={q}"] = {"continued": got, "closed_form": ref, "diff": diff}
        parts.append(f"q={q}: " + ("none in either" if both_none else
                                   f"{fmt(got)} vs {fmt(ref)}"))
    return Claim(cid, st, "fig:4a", "b3 where beta = 0", "; ".join(parts),
                 "|b3_continued - b3_beta0| <= 1e-6 (the CL's discretisation error, "
                 "M = " + str(int(ds.attrs.get("map_modes", 0))) + "), or no zero in "
                 "either", ok, values=vals)


def _c_map_fold(ctx):
    """fig:4a(d): the fold curve at b3 = 0 against the fold of the one-parameter run."""
    cid = "cont-4a-map-fold"
    st = ("fig:4a(b, d): the fold curve of the subcritical branch, followed in b3 from the "
          "degenerate pitchfork, ends at b3 = 0 on the fold of the one-parameter continuation")
    ds = ctx.bif("fig:4a")
    if ds is None or "fold_curve_b3_0_d" not in ds.attrs:
        return Claim(cid, st, "fig:4a", "the same fold", "not computed", "", None)
    a, b = float(ds.attrs["fold_curve_b3_0_d"]), float(ds.attrs["fold_one_parameter_b3_0_d"])
    diff = abs(a - b)
    ok = bool(math.isfinite(diff) and diff <= 1e-8)
    return Claim(cid, st, "fig:4a", "the same fold", f"b1 = {fmt(a)} vs {fmt(b)} "
                 f"(|diff| = {fmt(diff)})", "|diff| <= 1e-8", ok,
                 values={"curve": a, "one_parameter": b, "diff": diff})


def continued_claims(ctx: ClaimContext) -> list[Claim]:
    """The continued branch against the simulations, then its onset against the network's
    critical gain, for each bifurcation figure."""
    figs = ("fig:5a4", "fig:5b4", "fig:6a4", "fig:6b4")
    return [*(_c_cont_sim(ctx, f) for f in figs), *(_c_cont_onset(ctx, f) for f in figs)]


def fig_4a_claims(ctx: ClaimContext) -> list[Claim]:
    """fig:4a's supercritical (a) and subcritical (b) branches."""
    return [_c_cont_4a(ctx, "a"), _c_cont_4a(ctx, "b"), _c_map_degenerate(ctx),
            _c_map_fold(ctx)]
