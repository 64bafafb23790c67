"""The claims about the paper's simulations (sections 5 and 6): deviations, rotation,
oscillations, convergence, leading-term fits, the gains of the figures and the bifurcation
diagrams.  :func:`simulation_claims` evaluates them all, in report order."""

from __future__ import annotations

import math

import numpy as np

from twistkit.reproduce.claims.base import (
    VISUAL,
    Claim,
    ClaimContext,
    about_at_most,
    all_true,
    at_most,
    final_value,
    fit_residual,
    fmt,
    relative,
    theory_missing,
)

__all__ = ["simulation_claims"]


def _c_deviation(ctx, cid, figs, paper, source, statement):
    vals = {}
    for f in figs:
        for p in ctx.panels(f, "left"):
            vals[f"{f}({p.label})"] = final_value(ctx.panel_run(f, p.label), "shape_deviation")
    worst = max(vals.values())
    return Claim(
        cid, statement, source, f"about {paper:.0e} at most", f"max {fmt(worst)}",
        "about X at most: X/10 <= max <= 10 X; deviation = max_k |v_k - mean_k v_k| "
        "(distance from the twisted family eq. (10); the uniform shift is the "
        "separately reported Omega t)",
        about_at_most(worst, paper), values=vals,
    )


def _c_omega_t(ctx, cid, fig, paper, statement):
    vals = {f"{fig}({p.label})": abs(final_value(ctx.panel_run(fig, p.label), "Omega_t"))
            for p in ctx.panels(fig)}
    worst = max(vals.values())
    note = ""
    net = ctx.evidence.get("network_target", {})
    if net:
        nw = max(abs(final_value(ds, "Omega_t")) for ds in net.values())
        note = (f"with the exact network target Omega_D^n of eq. (3) instead: max "
                f"|Omega t| = {fmt(nw)} (contradicts the paper; see errata)")
    return Claim(
        cid, statement, "section 5, after eq. (28)", f"about {paper:.0e} at most",
        f"max {fmt(worst)}", "about X at most: X/10 <= max |Omega t(1000)| <= 10 X "
        "(target rotating with the continuum Omega = 0)",
        about_at_most(worst, paper), note=note, values=vals,
    )


def _c_target_choice(ctx):
    net = ctx.evidence.get("network_target", {})
    if not net:
        return Claim("omega-t-target", "The paper's simulations use a target rotating with the "
                     "continuum Omega (= 0) rather than Omega_D^n", "eqs. (3), (28)",
                     "Omega t about 1e-2 at most (sigma = pi/3)", "not evaluated",
                     "needs the network-target evidence runs", None)
    cont = max(abs(final_value(ctx.panel_run("fig:5b2", p.label), "Omega_t"))
               for p in ctx.panels("fig:5b2"))
    nw = max(abs(final_value(ds, "Omega_t")) for ds in net.values())
    ok = about_at_most(cont, 1e-2) and not about_at_most(nw, 1e-2)
    return Claim(
        "omega-t-target",
        "Which target the paper integrated: the reported Omega t (about 1e-2 at most for "
        "sigma = pi/3, kappa = 0.4) is reproduced only by one of the two targets",
        "section 5 and eq. (3)", "about 1e-2 at most",
        f"continuum target {fmt(cont)}; exact Omega_D^n target {fmt(nw)}",
        "the continuum-target value satisfies 'about 1e-2 at most' and the Omega_D^n one does "
        "not", ok,
        note="twistkit reproduces the paper with Params(target='continuum'); see errata",
        values={"continuum": cont, "network": nw},
    )


def _c_no_rotation(ctx):
    vals = {}
    half = ctx.t_end / 2
    for p in ctx.panels("fig:5b1"):
        ds = ctx.panel_run("fig:5b1", p.label)
        t = ds["time"].values
        om = ds["Omega_t"].values
        i = int(np.searchsorted(t, half))
        vals[f"fig:5b1({p.label})"] = float(abs(om[-1] - om[i]))
    worst = max(vals.values())
    return Claim(
        "no-rotation-5b", "No rotation is observed even when sigma = pi/3 (fig:5b1)",
        "section 5", "no rotation", f"max drift of Omega t over [T/2, T]: {fmt(worst)} rad",
        "drift of the mean phase over the second half of the run <= 1e-2 rad (the resolution "
        "of the paper's Omega t statement)", at_most(worst, 1e-2), values=vals,
    )


def _c_oscillation(ctx, cid, fig, column, expect, source):
    vals = {}
    for p in ctx.panels(fig, column):
        s = ctx.summary(fig, p.label)
        vals[f"{fig}({p.label})"] = bool(s.get("oscillating"))
    ok = all(v == expect for v in vals.values())
    what = "oscillate" if expect else "are steady (no oscillation)"
    n_osc = sum(vals.values())
    return Claim(
        cid, f"The {column} column of {fig} (b1 {'below' if column == 'right' else 'above'} "
        f"b1q) {what}", source, f"all {len(vals)} {what}",
        f"{n_osc} of {len(vals)} oscillate",
        "psi(t) of the leading-term fit turns at a steady rate > 1e-3 with r > 1e-5 over the "
        "last 20% of the run (twistkit.estimators.rotation)", ok, values=vals,
    )


def _c_modulated(ctx, cid, fig, source):
    vals = {}
    for p in ctx.panels(fig, "right"):
        s = ctx.summary(fig, p.label)
        vals[f"{fig}({p.label})"] = {"r": s["r"], "oscillating": s["oscillating"]}
    ok = all(v["r"] > 1e-3 and not v["oscillating"] for v in vals.values())
    rmin = min(v["r"] for v in vals.values())
    return Claim(
        cid, f"Right column of {fig} (b1 below b1q, sigma = 0): the response converges to a "
        "steady modulated twisted state", source, "modulated twisted states (r > 0, steady)",
        f"min r = {fmt(rmin)}; oscillating: "
        f"{sum(v['oscillating'] for v in vals.values())}", "r > 1e-3 and not oscillating",
        ok, values=vals,
    )


def _window_mean(t, x, lo: float, hi: float) -> float:
    sel = (t > lo) & (t <= hi)
    return float(np.mean(x[sel])) if sel.any() else float(x[-1])


def _c_converged(ctx, cid, fig):
    vals = {}
    T = ctx.t_end
    for p in ctx.panels(fig):
        ds = ctx.panel_run(fig, p.label)
        t, r = ds["time"].values, ds["r"].values
        vals[f"{fig}({p.label})"] = abs(_window_mean(t, r, 0.9 * T, T)
                                        - _window_mean(t, r, 0.4 * T, 0.5 * T))
    worst = max(vals.values())
    return Claim(
        cid, f"The responses in {fig} converge to their steady states rapidly",
        "sections 5, 6", "converged well before t = 1000",
        f"max change of mean r from [0.4T, 0.5T] to [0.9T, T]: {fmt(worst)} rad",
        "the amplitude r of the leading term (window means) changes by at most 1% of 2 pi "
        "(the figures' visual resolution) over the second half of the run",
        at_most(worst, VISUAL), values=vals,
    )


def _c_leading_term(ctx, cid, fig, statement):
    vals = {}
    for p in ctx.panels(fig):
        res, _r = fit_residual(ctx.panel_run(fig, p.label))
        vals[f"{fig}({p.label})"] = res
    worst = max(vals.values())
    return Claim(
        cid, statement, fig, "coincide almost completely", f"max residual {fmt(worst)} rad",
        "max_k |u_k - leading term eq. (27)| <= 1% of 2 pi = 0.0628 rad (the figure's "
        "ordinate range is 2 pi: indistinguishable)", at_most(worst, VISUAL), values=vals,
    )


def _mu_residuals(ctx, fig, labels):
    """``{panel: (max residual, |b1 - b1q|)}`` of the leading-term fit at the final time."""
    out = {}
    for p in ctx.panels(fig):
        if p.label in labels:
            res, _r = fit_residual(ctx.panel_run(fig, p.label))
            mu = abs(p.b1 - float(ctx.theory.spectrum.b1q(p.q, p.kappa, p.sigma)))
            out[p.label] = (res, mu)
    return out


_MU_RULE = ("max_k |deviation - leading-term estimate| <= 2 |b1 - b1q|: the terms the leading "
            "term neglects are O(b1 - b1q) (eqs. (20), (25)), so agreement means "
            "a remainder of that order with a unit-size constant")


def _c_deviation_fit(ctx, cid, fig, labels, statement):
    if ctx.theory is None:
        return theory_missing(cid, statement, fig, "agreement fine")
    rm = _mu_residuals(ctx, fig, labels)
    vals = {f"{fig}({k})": res / mu for k, (res, mu) in rm.items()}
    worst = max(vals.values())
    return Claim(
        cid, statement, fig, "agreement fine",
        f"max residual / |b1 - b1q| = {fmt(worst)}", _MU_RULE, at_most(worst, 2.0),
        values={**vals, **{f"residual {fig}({k})": res for k, (res, _) in rm.items()}},
    )


def _c_5a3_exception(ctx):
    st = ("fig:5a3: the agreement is fine except in (a) (q = 1, kappa = 0.4), where the 2q "
          "mode is excited")
    if ctx.theory is None:
        return theory_missing("fit-5a3-q1-exception", st, "fig:5a3", "disagreement in (a)")
    rm = _mu_residuals(ctx, "fig:5a3", "abcd")
    rel = {k: res / mu for k, (res, mu) in rm.items()}
    others = max(rel[k] for k in "bcd")
    ok = rel["a"] > 2.0 >= others
    return Claim(
        "fit-5a3-q1-exception", st, "fig:5a3 and text", "visible disagreement in (a) only",
        f"residual / |b1 - b1q|: (a) {fmt(rel['a'])}, worst of (b)-(d) {fmt(others)}",
        "(a) exceeds and (b)-(d) satisfy the rule: " + _MU_RULE, ok,
        values={f"fig:5a3({k})": v for k, v in rel.items()},
    )


def _c_caption_5a1p(ctx):
    printed = ctx.evidence.get("fig5a1p_printed", {})
    st = ("fig:5a1' uses the gains of fig:5a1, as the text says (its caption prints the "
          "sigma = pi/3 gains of fig:5b1 for rows q = 2-4)")
    if not printed:
        return Claim("caption-5a1p", st, "fig:5a1' caption and text", "text: same b1 as fig:5a1",
                     "not evaluated", "needs the printed-gain evidence runs", None)
    left = {k: float(ds["r"].values[-1]) for k, ds in printed.items() if ds.attrs["left"]}
    ours_left = [float(ctx.panel_run("fig:5a1", p.label)["r"].values[-1])
                 for p in ctx.panels("fig:5a1", "left")]
    ok = min(left.values()) > 1e-3 and max(ours_left) < 1e-6
    return Claim(
        "caption-5a1p", st, "fig:5a1' caption and text", "text: same b1 as fig:5a1",
        f"printed gains, left column (q=2-4): r = {', '.join(fmt(v) for v in left.values())} "
        f"(modulated); fig:5a1 gains, left column: max r = {fmt(max(ours_left))} (twisted)",
        "with the printed gains the left column would not show the twisted state (r > 1e-3), "
        "so the printed caption contradicts the figure's design; fig:5a1's gains do (r < 1e-6)",
        ok, note="see errata: fig:5a1' caption", values={**left, "fig5a1_left_max": max(ours_left)},
    )


def _c_b1_straddle(ctx, fig):
    cid = f"b1-straddle-{fig[4:]}"
    st = (f"{fig}: the b1 of the left / right columns are larger / smaller than the "
          "bifurcation point b1q")
    if ctx.theory is None:
        return theory_missing(cid, st, "sections 5, 6", "left > b1q > right")
    vals, ok = {}, True
    ps = ctx.panels(fig)
    for left, right in zip(ps[::2], ps[1::2], strict=True):
        b1q = float(ctx.theory.spectrum.b1q(left.q, left.kappa, left.sigma))
        vals[f"q={left.q}"] = {"left": left.b1, "b1q": b1q, "right": right.b1}
        ok &= left.b1 > b1q > right.b1
    return Claim(cid, st, "sections 5, 6", "left > b1q > right",
                 "; ".join(f"{k}: {v['left']:g} > {v['b1q']:.5f} > {v['right']:g}"
                           for k, v in vals.items()),
                 "b1q of eq. (14) strictly between the two gains of each row", bool(ok),
                 values=vals)


def _c_period(ctx, fig):
    cid = f"period-{fig[4:]}"
    st = (f"{fig}: the oscillating states have period approximately 2 pi / nu_q "
          "(Theorem thm:4b)")
    if ctx.theory is None:
        return theory_missing(cid, st, "Theorem thm:4b", "2 pi / nu_q")
    vals = {}
    for p in ctx.panels(fig, "right"):
        s = ctx.summary(fig, p.label)
        per = s.get("rotation_period") or math.inf
        th = float(ctx.theory.normal_form.hopf_period(p.q, p.kappa, p.sigma))
        vals[f"{fig}({p.label})"] = {"simulated": per, "theory": th}
    ok = all_true(relative(v["simulated"], v["theory"], 0.1) for v in vals.values())
    worst = max(abs(v["simulated"] - v["theory"]) / v["theory"] for v in vals.values())
    return Claim(cid, st, "Theorem thm:4b", "period ~ 2 pi / nu_q",
                 "; ".join(f"{k}: {fmt(v['simulated'])} vs {fmt(v['theory'])}"
                           for k, v in vals.items()),
                 "|T - 2 pi/nu_q| <= 0.1 (2 pi/nu_q) (leading order in mu = b1 - b1q)", ok,
                 note=f"max relative difference {fmt(worst)}", values=vals)


def _bif_errors(ds, t_end: float, panels: str):
    """Relative errors of ``r`` against eq. (29) below ``b1q`` (converged points)."""
    from twistkit.theory import normal_form

    errs, above = {}, {}
    for lab in panels:
        sel = ds.sel(panel=lab)
        b1q = float(sel["b1q"])
        q, kappa, sigma, b3 = (float(sel[k]) for k in ("q", "kappa", "sigma", "b3"))
        for b1, r in zip(sel["b1"].values, sel["r"].values, strict=True):
            # Relaxation at rate |b1 - b1q|: a point is converged at t_end only if
            # |b1 - b1q| t_end >= 10 (e^-10 of its initial distance left).
            if abs(b1 - b1q) * t_end < 10:
                continue
            if b1 < b1q:
                rth = float(normal_form.predicted_r(b1, int(q), kappa, sigma, b3))
                errs[f"({lab}) b1={b1:.4g}"] = abs(r - rth) / rth
            else:
                above[f"({lab}) b1={b1:.4g}"] = float(r)
    return errs, above


def _c_bif(ctx, fig, panels, tol, statement, cid):
    if ctx.theory is None:
        return theory_missing(cid, statement, fig, "agreement with eq. (29)")
    ds = ctx.bif(fig)
    if ds is None:
        return Claim(cid, statement, fig, "agreement", "not computed", "", None)
    errs, _ = _bif_errors(ds, ctx.t_end, panels)
    if not errs:
        return Claim(cid, statement, fig, "agreement", "no converged point below b1q",
                     "needs points with (b1q - b1) t_end >= 10", None)
    worst = max(errs.values())
    return Claim(cid, statement, fig, "agreement with eq. (29)",
                 f"max |r - r_th|/r_th = {fmt(worst)} over {len(errs)} points",
                 f"<= {tol:g} at every converged point below b1q "
                 "(points with |b1 - b1q| t_end < 10 are not converged and skipped)",
                 at_most(worst, tol), values=errs)


def _c_bif_above(ctx, fig):
    cid = f"bif-zero-{fig[4:]}"
    st = f"{fig}: above the bifurcation point the twisted state is recovered (r = 0)"
    if ctx.theory is None:
        return theory_missing(cid, st, fig, "r = 0 for b1 > b1q")
    ds = ctx.bif(fig)
    if ds is None:
        return Claim(cid, st, fig, "r = 0", "not computed", "", None)
    _, above = _bif_errors(ds, ctx.t_end, "abcd")
    if not above:
        return Claim(cid, st, fig, "r = 0 for b1 > b1q", "no converged point above b1q",
                     "", None)
    worst = max(above.values())
    return Claim(cid, st, fig, "r = 0 for b1 > b1q", f"max r = {fmt(worst)}",
                 "r <= 1e-3 at every converged point above b1q", at_most(worst, 1e-3),
                 values=above)


def _c_pairs(ctx):
    """fig:5a1 caption: node pairs k, k + n/2 coincide (mod 2 pi) for q = 2, 4."""
    vals = {}
    for p in ctx.panels("fig:5a1"):
        if p.q % 2:
            continue
        ds = ctx.panel_run("fig:5a1", p.label)
        t, u = ds["time"].values, ds["u_hist"].values
        half = u.shape[1] // 2
        d = np.angle(np.exp(1j * (u[:, :half] - u[:, half:])))  # circular difference
        sel = t >= 0.1 * ctx.t_end
        vals[f"fig:5a1({p.label})"] = float(np.max(np.abs(d[sel])))
    worst = max(vals.values())
    return Claim(
        "pairs-5a1", "fig:5a1: the five pairs of lines (nodes k and k + 500) coincide almost "
        "completely in (c), (d), (g), (h) (q = 2, 4)", "fig:5a1 caption", "coincide",
        f"max circular difference for t >= 0.1 T: {fmt(worst)} rad",
        "<= 1% of 2 pi after the initial transient (t >= 0.1 T)", at_most(worst, VISUAL),
        values=vals,
    )


def simulation_claims(ctx: ClaimContext) -> list[Claim]:
    """The claims of sections 5 and 6 on ``ctx``, in report order."""
    c: list[Claim] = [
        _c_deviation(ctx, "dev-5-left", ["fig:5a2", "fig:5b2"], 1e-7,
                     "fig:5a2, fig:5b2", "kappa = 0.4: the deviation from the twisted state is "
                     "about 1e-7 at most in the left column of each figure"),
        _c_deviation(ctx, "dev-6a-left", ["fig:6a2"], 1e-11, "fig:6a2",
                     "kappa = 0.5, sigma = 0, b1 = 0.52: deviation about 1e-11 at most"),
        _c_deviation(ctx, "dev-6b-left", ["fig:6b2"], 1e-6, "fig:6b2",
                     "kappa = 0.5, sigma = pi/3, b1 = 0.26: deviation about 1e-6 at most"),
        _c_omega_t(ctx, "omega-t-5a", "fig:5a2", 1e-12,
                   "Estimated Omega t at t = 1000 is about 1e-12 at most for sigma = 0"),
        _c_omega_t(ctx, "omega-t-5b", "fig:5b2", 1e-2,
                   "Estimated Omega t at t = 1000 is about 1e-2 at most for sigma = pi/3"),
        _c_target_choice(ctx),
        _c_no_rotation(ctx),
        _c_oscillation(ctx, "osc-5b-right", "fig:5b1", "right", True, "section 5, fig:5b1"),
        _c_oscillation(ctx, "osc-5b-left", "fig:5b1", "left", False, "section 5, fig:5b2"),
        _c_oscillation(ctx, "osc-6b-right", "fig:6b1", "right", True, "section 6, fig:6b1"),
        _c_oscillation(ctx, "osc-6b-left", "fig:6b1", "left", False, "section 6, fig:6b2"),
        _c_modulated(ctx, "modulated-5a", "fig:5a2", "section 5, Theorem thm:4a"),
        _c_modulated(ctx, "modulated-6a", "fig:6a2", "section 6, Theorem thm:4a"),
    ]
    c.append(_c_pairs(ctx))
    for f in ("fig:5a1", "fig:5b1", "fig:6a1", "fig:6b1"):
        c.append(_c_converged(ctx, f"converged-{f[4:]}", f))
    for f in ("fig:5a2", "fig:5b2", "fig:6a2", "fig:6b2"):
        c.append(_c_leading_term(ctx, f"fit-{f[4:]}", f, f"{f}: simulation and fitted leading "
                                 "term eq. (27) coincide almost completely"))
    c.append(_c_caption_5a1p(ctx))
    c.append(_c_deviation_fit(ctx, "fit-5a3-bcd", "fig:5a3", "bcd",
                              "fig:5a3 (b)-(d): deviation and leading-term estimate agree"))
    c.append(_c_5a3_exception(ctx))
    c.append(_c_deviation_fit(ctx, "fit-5b3", "fig:5b3", "abcd",
                              "fig:5b3: deviation and leading-term estimate agree"))
    c.append(_c_deviation_fit(ctx, "fit-6a3", "fig:6a3", "abcd",
                              "fig:6a3: both results coincide almost completely"))
    c.append(_c_deviation_fit(ctx, "fit-6b3", "fig:6b3", "abcd",
                              "fig:6b3: both results coincide almost completely"))
    for f in ("fig:5a1", "fig:5b1", "fig:6a1", "fig:6b1"):
        c.append(_c_b1_straddle(ctx, f))
    for f in ("fig:5b1", "fig:6b1"):
        c.append(_c_period(ctx, f))
    c.append(_c_bif(ctx, "fig:5a4", "bc", 0.1, "fig:5a4: good agreement with the theory "
                    "lines, especially in (b) and (c)", "bif-5a4-bc"))
    c.append(_c_bif(ctx, "fig:5a4", "ad", 0.3, "fig:5a4 (a), (d): slight differences from the "
                    "theory lines", "bif-5a4-ad"))
    c.append(_c_bif(ctx, "fig:5b4", "abcd", 0.3, "fig:5b4: agreement with slight differences",
                    "bif-5b4"))
    c.append(_c_bif(ctx, "fig:6a4", "abcd", 0.1, "fig:6a4: good agreement with the theory "
                    "lines", "bif-6a4"))
    c.append(_c_bif(ctx, "fig:6b4", "abcd", 0.3, "fig:6b4: agreement with slight differences",
                    "bif-6b4"))
    for f in ("fig:5a4", "fig:5b4", "fig:6a4", "fig:6b4"):
        c.append(_c_bif_above(ctx, f))
    return c
