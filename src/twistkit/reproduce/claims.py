"""The paper's numerical statements as checkable claims.

A :class:`Claim` has an ``id``, the ``statement`` (quoted or paraphrased from the paper, with
its figure or section), the ``paper`` value, ``ours``, the ``rule`` deciding agreement and the
verdict ``agrees`` (``None`` when it could not be evaluated, e.g. a needed module is missing).

Tolerance rules (module functions, tested on synthetic inputs):

* :func:`about_at_most` -- "about X at most": our maximum lies within one decade of ``X``
  (``X/10 <= ours <= 10 X``), the resolution of a statement given as a power of ten.
* :func:`at_most` -- our value does not exceed a bound derived from the statement.
* :func:`relative` -- ``|ours - ref| <= tol |ref|``.

Each claim's rule and its tolerance are printed in the report next to the verdict.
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
    "evaluate_claims",
    "theory_claims",
    "CLAIM_IDS",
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


def _e(x: float) -> str:
    return f"{x:.3g}" if x is not None and math.isfinite(x) else str(x)


# ------------------------------------------------------------------ context
@dataclass
class ClaimContext:
    """What the claims are evaluated on.

    ``panel_run(fig_id, label)`` returns the cached run ``Dataset`` of a trajectory panel;
    ``bif(fig_id)`` the bifurcation figure's dataset (``None`` if not computed);
    ``evidence`` extra runs (``{"network_target": {label: Dataset}}``); ``theory`` the
    :mod:`twistkit.theory` package or ``None``.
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


def _final(ds, name: str) -> float:
    return float(ds[name].values[-1])


def _fit_residual(ds) -> tuple[float, float]:
    """``(max_k |u_k - leading term|, r)`` of the final state."""
    from twistkit.estimators import leading_term, leading_term_profile

    u = ds["u_final"].values
    q = int(ds.attrs["q"])
    n = u.size
    fit = leading_term(u, q, offset=1)
    prof = leading_term_profile(fit, q, np.arange(1, n + 1) / n)
    return float(np.max(np.abs(u - prof))), float(fit.r)


# ------------------------------------------------------------------ the claims
def _c_deviation(ctx, cid, figs, paper, source, statement):
    vals = {}
    for f in figs:
        for p in ctx.panels(f, "left"):
            vals[f"{f}({p.label})"] = _final(ctx.panel_run(f, p.label), "shape_deviation")
    worst = max(vals.values())
    return Claim(
        cid, statement, source, f"about {paper:.0e} at most", f"max {_e(worst)}",
        "about X at most: X/10 <= max <= 10 X; deviation = max_k |v_k - mean_k v_k| "
        "(distance from the twisted family eq. (eqn:tsol0); the uniform shift is the "
        "separately reported Omega t)",
        about_at_most(worst, paper), values=vals,
    )


def _c_omega_t(ctx, cid, fig, paper, statement):
    vals = {f"{fig}({p.label})": abs(_final(ctx.panel_run(fig, p.label), "Omega_t"))
            for p in ctx.panels(fig)}
    worst = max(vals.values())
    note = ""
    net = ctx.evidence.get("network_target", {})
    if net:
        nw = max(abs(_final(ds, "Omega_t")) for ds in net.values())
        note = (f"with the exact network target Omega_D^n of eq. (eqn:ts) instead: max "
                f"|Omega t| = {_e(nw)} (contradicts the paper; see errata)")
    return Claim(
        cid, statement, "section 5, after eq. (eqn:ss1)", f"about {paper:.0e} at most",
        f"max {_e(worst)}", "about X at most: X/10 <= max |Omega t(1000)| <= 10 X "
        "(target rotating with the continuum Omega = 0)",
        about_at_most(worst, paper), note=note, values=vals,
    )


def _c_target_choice(ctx):
    net = ctx.evidence.get("network_target", {})
    if not net:
        return Claim("omega-t-target", "The paper's simulations use a target rotating with the "
                     "continuum Omega (= 0) rather than Omega_D^n", "eqs. (eqn:ts), (eqn:ss1)",
                     "Omega t about 1e-2 at most (sigma = pi/3)", "not evaluated",
                     "needs the network-target evidence runs", None)
    cont = max(abs(_final(ctx.panel_run("fig:5b2", p.label), "Omega_t"))
               for p in ctx.panels("fig:5b2"))
    nw = max(abs(_final(ds, "Omega_t")) for ds in net.values())
    ok = about_at_most(cont, 1e-2) and not about_at_most(nw, 1e-2)
    return Claim(
        "omega-t-target",
        "Which target the paper integrated: the reported Omega t (about 1e-2 at most for "
        "sigma = pi/3, kappa = 0.4) is reproduced only by one of the two targets",
        "section 5 and eq. (eqn:ts)", "about 1e-2 at most",
        f"continuum target {_e(cont)}; exact Omega_D^n target {_e(nw)}",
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
        "section 5", "no rotation", f"max drift of Omega t over [T/2, T]: {_e(worst)} rad",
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
        f"min r = {_e(rmin)}; oscillating: "
        f"{sum(v['oscillating'] for v in vals.values())}", "r > 1e-3 and not oscillating",
        ok, values=vals,
    )


#: Visual resolution of the paper's phase plots: 1% of their 2 pi ordinate range.
VISUAL = 0.01 * 2 * math.pi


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
        f"max change of mean r from [0.4T, 0.5T] to [0.9T, T]: {_e(worst)} rad",
        "the amplitude r of the leading term (window means) changes by at most 1% of 2 pi "
        "(the figures' visual resolution) over the second half of the run",
        at_most(worst, VISUAL), values=vals,
    )


def _c_leading_term(ctx, cid, fig, statement):
    vals = {}
    for p in ctx.panels(fig):
        res, _r = _fit_residual(ctx.panel_run(fig, p.label))
        vals[f"{fig}({p.label})"] = res
    worst = max(vals.values())
    return Claim(
        cid, statement, fig, "coincide almost completely", f"max residual {_e(worst)} rad",
        "max_k |u_k - leading term eq. (eqn:ss)| <= 1% of 2 pi = 0.0628 rad (the figure's "
        "ordinate range is 2 pi: indistinguishable)", at_most(worst, VISUAL), values=vals,
    )


def _mu_residuals(ctx, fig, labels):
    """``{panel: (max residual, |b1 - b1q|)}`` of the leading-term fit at the final time."""
    out = {}
    for p in ctx.panels(fig):
        if p.label in labels:
            res, _r = _fit_residual(ctx.panel_run(fig, p.label))
            mu = abs(p.b1 - float(ctx.theory.spectrum.b1q(p.q, p.kappa, p.sigma)))
            out[p.label] = (res, mu)
    return out


_MU_RULE = ("max_k |deviation - leading-term estimate| <= 2 |b1 - b1q|: the terms the leading "
            "term neglects are O(b1 - b1q) (eqs. (eqn:thm4a), (eqn:thm4b)), so agreement means "
            "a remainder of that order with a unit-size constant")


def _c_deviation_fit(ctx, cid, fig, labels, statement):
    if ctx.theory is None:
        return _theory_missing(cid, statement, fig, "agreement fine")
    rm = _mu_residuals(ctx, fig, labels)
    vals = {f"{fig}({k})": res / mu for k, (res, mu) in rm.items()}
    worst = max(vals.values())
    return Claim(
        cid, statement, fig, "agreement fine",
        f"max residual / |b1 - b1q| = {_e(worst)}", _MU_RULE, at_most(worst, 2.0),
        values={**vals, **{f"residual {fig}({k})": res for k, (res, _) in rm.items()}},
    )


def _c_5a3_exception(ctx):
    st = ("fig:5a3: the agreement is fine except in (a) (q = 1, kappa = 0.4), where the 2q "
          "mode is excited")
    if ctx.theory is None:
        return _theory_missing("fit-5a3-q1-exception", st, "fig:5a3", "disagreement in (a)")
    rm = _mu_residuals(ctx, "fig:5a3", "abcd")
    rel = {k: res / mu for k, (res, mu) in rm.items()}
    others = max(rel[k] for k in "bcd")
    ok = rel["a"] > 2.0 >= others
    return Claim(
        "fit-5a3-q1-exception", st, "fig:5a3 and text", "visible disagreement in (a) only",
        f"residual / |b1 - b1q|: (a) {_e(rel['a'])}, worst of (b)-(d) {_e(others)}",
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
        f"printed gains, left column (q=2-4): r = {', '.join(_e(v) for v in left.values())} "
        f"(modulated); fig:5a1 gains, left column: max r = {_e(max(ours_left))} (twisted)",
        "with the printed gains the left column would not show the twisted state (r > 1e-3), "
        "so the printed caption contradicts the figure's design; fig:5a1's gains do (r < 1e-6)",
        ok, note="see errata: fig:5a1' caption", values={**left, "fig5a1_left_max": max(ours_left)},
    )


def _theory_missing(cid, statement, source, paper):
    return Claim(cid, statement, source, paper, "not evaluated",
                 "needs twistkit.theory (not installed in this checkout)", None)


def _c_b1_straddle(ctx, fig):
    cid = f"b1-straddle-{fig[4:]}"
    st = (f"{fig}: the b1 of the left / right columns are larger / smaller than the "
          "bifurcation point b1q")
    if ctx.theory is None:
        return _theory_missing(cid, st, "sections 5, 6", "left > b1q > right")
    vals, ok = {}, True
    ps = ctx.panels(fig)
    for left, right in zip(ps[::2], ps[1::2], strict=True):
        b1q = float(ctx.theory.spectrum.b1q(left.q, left.kappa, left.sigma))
        vals[f"q={left.q}"] = {"left": left.b1, "b1q": b1q, "right": right.b1}
        ok &= left.b1 > b1q > right.b1
    return Claim(cid, st, "sections 5, 6", "left > b1q > right",
                 "; ".join(f"{k}: {v['left']:g} > {v['b1q']:.5f} > {v['right']:g}"
                           for k, v in vals.items()),
                 "b1q of eq. (eqn:b1q) strictly between the two gains of each row", bool(ok),
                 values=vals)


def _c_period(ctx, fig):
    cid = f"period-{fig[4:]}"
    st = (f"{fig}: the oscillating states have period approximately 2 pi / nu_q "
          "(Theorem thm:4b)")
    if ctx.theory is None:
        return _theory_missing(cid, st, "Theorem thm:4b", "2 pi / nu_q")
    vals = {}
    for p in ctx.panels(fig, "right"):
        s = ctx.summary(fig, p.label)
        per = s.get("rotation_period") or math.inf
        th = float(ctx.theory.normal_form.hopf_period(p.q, p.kappa, p.sigma))
        vals[f"{fig}({p.label})"] = {"simulated": per, "theory": th}
    ok = all_true(relative(v["simulated"], v["theory"], 0.1) for v in vals.values())
    worst = max(abs(v["simulated"] - v["theory"]) / v["theory"] for v in vals.values())
    return Claim(cid, st, "Theorem thm:4b", "period ~ 2 pi / nu_q",
                 "; ".join(f"{k}: {_e(v['simulated'])} vs {_e(v['theory'])}"
                           for k, v in vals.items()),
                 "|T - 2 pi/nu_q| <= 0.1 (2 pi/nu_q) (leading order in mu = b1 - b1q)", ok,
                 note=f"max relative difference {_e(worst)}", values=vals)


def _bif_errors(ds, t_end: float, panels: str):
    """Relative errors of ``r`` against eq. (eqn:rth) below ``b1q`` (converged points)."""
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
        return _theory_missing(cid, statement, fig, "agreement with eq. (eqn:rth)")
    ds = ctx.bif(fig)
    if ds is None:
        return Claim(cid, statement, fig, "agreement", "not computed", "", None)
    errs, _ = _bif_errors(ds, ctx.t_end, panels)
    if not errs:
        return Claim(cid, statement, fig, "agreement", "no converged point below b1q",
                     "needs points with (b1q - b1) t_end >= 10", None)
    worst = max(errs.values())
    return Claim(cid, statement, fig, "agreement with eq. (eqn:rth)",
                 f"max |r - r_th|/r_th = {_e(worst)} over {len(errs)} points",
                 f"<= {tol:g} at every converged point below b1q "
                 "(points with |b1 - b1q| t_end < 10 are not converged and skipped)",
                 at_most(worst, tol), values=errs)


def _c_bif_above(ctx, fig):
    cid = f"bif-zero-{fig[4:]}"
    st = f"{fig}: above the bifurcation point the twisted state is recovered (r = 0)"
    if ctx.theory is None:
        return _theory_missing(cid, st, fig, "r = 0 for b1 > b1q")
    ds = ctx.bif(fig)
    if ds is None:
        return Claim(cid, st, fig, "r = 0", "not computed", "", None)
    _, above = _bif_errors(ds, ctx.t_end, "abcd")
    if not above:
        return Claim(cid, st, fig, "r = 0 for b1 > b1q", "no converged point above b1q",
                     "", None)
    worst = max(above.values())
    return Claim(cid, st, fig, "r = 0 for b1 > b1q", f"max r = {_e(worst)}",
                 "r <= 1e-3 at every converged point above b1q", at_most(worst, 1e-3),
                 values=above)


# ------------------------------------------------------------------ continued branches
def _c_cont_sim(ctx, fig):
    """Continued branch (CL) against the simulated ``r`` at the converged, stable points."""
    cid = f"bif-cont-{fig[4:]}"
    st = (f"{fig}: the continued branch predicts the simulated r at t_end at every converged "
          "point where it is stable (issue 11; not a statement of the paper)")
    if ctx.theory is None:
        return _theory_missing(cid, st, fig, "agreement with the continued branch")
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
                 f"max |r_sim - r_cont| = {_e(worst)} over {len(vals)} points "
                 f"(leading-order theory: {_e(worst_th)})",
                 f"|r_sim - r_cont| <= {CONT_REL:g} r_cont + 2/n at every converged point "
                 "where the continued solution is stable: the KM at n nodes differs from the "
                 "CL by O(1/n), in its onset (b1c_n - b1q, up to 1.5/n) and in its cubic "
                 "coefficient", ok, values=vals)


#: Relative tolerance of the continued (CL) against the simulated (KM) r: the O(1/n)
#: finite-size difference reaches 4 % at n = 1000 for q = 1, kappa = 0.4 (measured).
CONT_REL = 0.05


def _c_cont_onset(ctx, fig):
    """The continuation's bifurcation point against the network's finite-n critical gain."""
    cid = f"bif-cont-onset-{fig[4:]}"
    st = (f"{fig}: the bifurcation point located by continuation (CL) is within O(1/n) of "
          "the network's finite-n critical gain b1c_n (issue 11)")
    if ctx.theory is None:
        return _theory_missing(cid, st, fig, "|b1_cont - b1c_n| = O(1/n)")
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
    return Claim(cid, st, fig, "O(1/n)", f"max |b1_cont - b1c_n| = {_e(worst)}",
                 f"<= 2/n = {_e(2.0 / n)} for every panel (measured: 1.47/n at kappa = 0.4, "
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
            f"r^2 beta0 / (-mu) = {ratio:.4f} at mu = {_e(float(mu[i]))}"
            + ("" if sup else f"; fold at mu = {', '.join(_e(float(f)) for f in folds)}"))
    return Claim(cid, st, "fig:4a", paper, ours,
                 "side and stability at every point with |mu| <= 0.02; "
                 "|r^2 beta0/(-mu) - 1| <= 0.05 at the point nearest onset (the normal form "
                 "holds to O(mu))" + ("" if sup else "; a fold is located"), ok,
                 values={"ratio": ratio, "beta0": beta,
                         "folds": [float(f) for f in folds]})


def _c_theory(ctx):
    """Statements of sections 3, 4 and 6 about the theory (need twistkit.theory)."""
    out = []
    th = ctx.theory
    if th is None:
        for cid, st in (("zeta0", "phi(zeta) = 1 has the root zeta0 = 2.1391... in (0, pi)"),
                        ("b1q-kappa05", "b1q = 0.5 (sigma = 0) and 0.25 (sigma = pi/3) at "
                         "kappa = 0.5"),
                        ("beta1bar-kappa05", "beta1bar = 0 at kappa = 1/2"),
                        ("beta1sigma-kappa05", "beta1sigma-bar = 3 cos s sin^2 s / (2 (4 - 3 "
                         "cos^2 s)) at kappa = 1/2"),
                        ("b1q-positive-04", "kappa = 0.4: condition (eqn:ls) fails for l = q "
                         "at b1 = 0 (b1q > 0, q = 1-4)"),
                        ("beta1sigma-sign", "beta1sigma-bar > 0 on 0 < sigma < pi/2 for q = 2-4 "
                         "(kappa = 0.4) and kappa = 0.5; only in part of it for q = 1")):
            out.append(_theory_missing(cid, st, "sections 3-4, 6", "see statement"))
        return out
    sp, nf = th.spectrum, th.normal_form
    # zeta0 as 2 pi q kappa_q, kappa_q the root of chi1(q, q; kappa) (independent of varphi)
    from scipy.optimize import brentq

    roots = [2 * math.pi * q * brentq(lambda k, q=q: float(sp.chi1(q, q, k)),
                                      0.05 / q, 0.49 / q) for q in (1, 2, 3, 4)]
    z = float(np.mean(roots))
    out.append(Claim("zeta0", "phi(zeta) = 1 has a unique root zeta0 = 2.1391... in (0, pi); "
                     "chi1(q, q) changes sign at kappa_q = zeta0 / (2 pi q)", "section 3",
                     "2.1391...", f"{z:.6f}", "2.1391 <= zeta0 < 2.1392 (the printed digits); "
                     "computed as 2 pi q kappa_q with kappa_q the root of chi1(q,q;kappa), q=1-4",
                     2.1391 <= z < 2.1392, values={"roots": roots}))
    b0 = [float(sp.b1q(q, 0.5, 0.0)) for q in (1, 2, 3, 4)]
    b3 = [float(sp.b1q(q, 0.5, math.pi / 3)) for q in (1, 2, 3, 4)]
    out.append(Claim("b1q-kappa05", "At kappa = 0.5 the bifurcation point is b1q = 0.5 "
                     "(sigma = 0) and 0.25 (sigma = pi/3) for every q", "section 6",
                     "0.5 and 0.25", f"{[round(x, 12) for x in b0]}, "
                     f"{[round(x, 12) for x in b3]}", "|diff| <= 1e-12",
                     all(abs(x - 0.5) < 1e-12 for x in b0)
                     and all(abs(x - 0.25) < 1e-12 for x in b3)))
    bb = [float(nf.coefficients(q, 0.5, 0.0, 0.5).beta1bar) for q in (1, 2, 3, 4)]
    out.append(Claim("beta1bar-kappa05", "beta1bar = 0 when kappa = 1/2", "section 4.2",
                     "0", f"max |beta1bar| = {_e(max(map(abs, bb)))}", "|beta1bar| <= 1e-12",
                     max(map(abs, bb)) <= 1e-12))
    sig = np.linspace(0.05, math.pi / 2 - 0.05, 12)
    diffs = []
    for s in sig:
        closed = 3 * math.cos(s) * math.sin(s) ** 2 / (2 * (4 - 3 * math.cos(s) ** 2))
        for q in (1, 2, 3, 4):
            diffs.append(abs(float(nf.coefficients(q, 0.5, s, 0.5).beta1sigma) - closed))
    out.append(Claim("beta1sigma-kappa05", "At kappa = 1/2, beta1sigma-bar = 3 cos(sigma) "
                     "sin^2(sigma) / (2 (4 - 3 cos^2 sigma)), independent of q", "section 4.3",
                     "closed form", f"max |general - closed form| = {_e(max(diffs))}",
                     "<= 1e-10 on 12 sigma in (0, pi/2), q = 1-4", max(diffs) <= 1e-10))
    pos = [float(sp.b1q(q, 0.4, 0.0)) for q in (1, 2, 3, 4)]
    out.append(Claim("b1q-positive-04", "kappa = 0.4: the q-twisted solution is unstable "
                     "without control since condition (eqn:ls) fails for l = q at b1 = 0",
                     "section 5", "chi1(q,q) > 0 (Table 1)",
                     f"chi1(q,q) = {[round(x, 5) for x in pos]}", "all > 0",
                     all(x > 0 for x in pos)))
    sig = np.linspace(0.01, math.pi / 2 - 0.01, 60)

    def b1s(q, kappa):
        return np.array([float(nf.coefficients(q, kappa, s, 0.0).beta1sigma) for s in sig])

    ok = all((b1s(q, 0.4) > 0).all() for q in (2, 3, 4)) and (b1s(1, 0.5) > 0).all()
    q1 = b1s(1, 0.4)
    ok_q1 = bool((q1 > 0).any() and (q1 <= 0).any())
    out.append(Claim("beta1sigma-sign", "With b3 = 0 the oscillating family is stable "
                     "(beta1sigma-bar > 0) for all sigma in (0, pi/2) if q = 2-4 or kappa = 0.5, "
                     "and only in some range of sigma if q = 1, kappa = 0.4", "section 4.3",
                     "as stated", f"q=2-4 and kappa=0.5 positive: {ok}; q=1 mixed sign: "
                     f"{ok_q1} (positive on {int((q1 > 0).sum())}/60 sigma)",
                     "sign of beta1sigma-bar on 60 sigma in (0, pi/2)", ok and ok_q1))
    return out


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
        f"max circular difference for t >= 0.1 T: {_e(worst)} rad",
        "<= 1% of 2 pi after the initial transient (t >= 0.1 T)", at_most(worst, VISUAL),
        values=vals,
    )


def _c_spectrum(ctx):
    """Propositions prop:3a(i), (ii), (iv) and prop:3b on chi1, chi2 (need theory)."""
    ids = ("prop3a-i", "prop3a-ii", "prop3a-iv", "prop3b")
    sts = ("chi1(q,q) = 1/2 and chi1(l,q) = 0 (l != q) at kappa = 1/2; chi1 -> 0 as kappa -> 0",
           "chi1(q,q) < 0 on (0, kappa_q) and > 0 on (kappa_q, 1/2), kappa_q = zeta0/(2 pi q)",
           "chi1(l,q) < chi1(q,q) for l >= 2q and kappa <= kappa_q",
           "chi2(q,q) = 1/2 at kappa = 1/2 and chi2(q,q) > 0 on (0, 1/2]")
    if ctx.theory is None:
        return [_theory_missing(i, s, "section 3", "as stated") for i, s in zip(ids, sts,
                                                                                 strict=True)]
    sp = ctx.theory.spectrum
    qs = (1, 2, 3, 4)
    ls = range(1, 13)
    k = np.linspace(1e-3, 0.5, 400)
    c1 = {(l, q): np.array([float(sp.chi1(l, q, x)) for x in k]) for q in qs for l in ls}
    ok1 = all(abs(c1[(q, q)][-1] - 0.5) < 1e-12 for q in qs) and all(
        abs(c1[(l, q)][-1]) < 1e-12 for q in qs for l in ls if l != q) and all(
        abs(c1[(l, q)][0]) < 1e-2 for q in qs for l in ls)
    kq = {q: float(sp.kappa_q(q)) for q in qs}
    ok2 = all(((c1[(q, q)] < 0) == (k < kq[q]))[np.abs(k - kq[q]) > 1e-3].all() for q in qs)
    ok4 = all((c1[(l, q)][k <= kq[q]] < c1[(q, q)][k <= kq[q]]).all()
              for q in qs for l in ls if l >= 2 * q)
    c2 = {q: np.array([float(sp.chi2(q, q, x)) for x in k]) for q in qs}
    ok3 = all(abs(c2[q][-1] - 0.5) < 1e-12 and (c2[q] > 0).all() for q in qs)
    oks = (ok1, ok2, ok4, ok3)
    rule = "on 400 kappa in (0, 1/2], q = 1-4, l = 1-12; equalities to 1e-12"
    return [Claim(i, s, "section 3", "as stated", "holds" if o else "violated", rule, bool(o))
            for i, s, o in zip(ids, sts, oks, strict=True)]

def _c_theory_text(ctx):
    """Further statements of sections 1, 3 and 4 (each checked on a grid; need theory)."""
    ids = ("prop3a-iii", "chi1-11-dominant", "stable-below-kappa-q", "mu2q-negative",
           "muj-negative-range", "beta1sigma-q-independent", "beta1bar-negative-q1",
           "omega-d-limit", "ts-exact", "tsol-exact-cl", "uncontrolled-kappa05-unstable")
    sts = (
        "Prop. prop:3a(iii): for any l, chi1(l, q) < 0 when kappa > 0 is sufficiently small",
        "Section 3: chi1(1,1) > chi1(l,1) on kappa in (0, 1/2) for any l > 1",
        "Section 3 (by Remark rmk:3a(ii)): for q in [4] the q-twisted solution is "
        "asymptotically stable if b1 > 0 and kappa < kappa_q",
        "Section 4.2: mu_2q = -b1q + chi1(2q, q) < 0 for kappa > 0 (sigma = 0)",
        "Sections 4.1-4.2: the hypothesis mu_j < 0 for all j != q holds near kappa = 1/2 and "
        "on a range of kappa containing (0, kappa_q] (q in [4])",
        "fig:4c caption: bar beta_1sigma is independent of q when kappa = 0.5",
        "Section 4.2: bar beta_1 is negative near kappa = 1/2 for q = 1, so b3 > 0 is needed",
        "Section 1.2: Omega = lim_{n -> infinity} Omega_D^n",
        "Section 1.2: eq. (eqn:ts) is a particular solution of (eqn:dsys) (also on the complete "
        "graph, kappa = 1/2), whether b1, b3 = 0 or not",
        "Section 1.2: eq. (eqn:tsol) is a particular solution of the CL (eqn:csys)",
        "Remark rmk:3a(iii): for b1 = 0 and kappa = 1/2 the q-twisted solution is unstable for "
        "every q",
    )
    if ctx.theory is None:
        return [_theory_missing(i, st, "sections 1-4", "as stated") for i, st in
                zip(ids, sts, strict=True)]
    from twistkit.models.continuum import ContinuumProblem
    from twistkit.models.network import KuramotoProblem
    from twistkit.params import Params

    sp, nf = ctx.theory.spectrum, ctx.theory.normal_form
    qs = (1, 2, 3, 4)
    out = []

    def add(i, ok, ours, rule, source, paper="as stated", values=None):
        out.append(Claim(ids[i], sts[i], source, paper, ours, rule, bool(ok),
                         values=values or {}, group="theory"))

    small = [float(sp.chi1(ell, q, 1e-4)) for q in qs for ell in range(1, 13)]
    add(0, max(small) < 0, f"max chi1 at kappa = 1e-4: {_e(max(small))}",
        "chi1(l, q; 1e-4) < 0 for q = 1-4, l = 1-12", "prop:3a(iii)")
    kk = np.linspace(1e-3, 0.499, 300)
    gap = min(float(sp.chi1(1, 1, x)) - max(float(sp.chi1(ell, 1, x)) for ell in range(2, 60))
              for x in kk)
    add(1, gap > 0, f"min_kappa [chi1(1,1) - max_l chi1(l,1)] = {_e(gap)}",
        "> 0 on 300 kappa in (0, 0.499], l = 2-59", "section 3")
    worst = {}
    for q in qs:
        ks = np.linspace(1e-3, float(sp.kappa_q(q)) - 1e-5, 400)
        b = [(float(sp.critical_b1(q, x, 0.0)[0]), x) for x in ks]
        worst[q] = max(b)
    bad = {q: w for q, w in worst.items() if w[0] > 0}
    add(2, not bad, "critical b1 > 0 below kappa_q for q = " + (", ".join(
        f"{q} (max {w[0]:.2g} at kappa = {w[1]:.4f}, kappa_q = {float(sp.kappa_q(q)):.4f})"
        for q, w in bad.items()) or "none"),
        "the CL critical b1 (sup_l chi1(l, q), eq. (eqn:ls)) <= 0 on 400 kappa in "
        "(0, kappa_q), q = 1-4", "section 3, Remark rmk:3a(ii)",
        values={str(q): list(w) for q, w in worst.items()})
    m2 = max(float(nf.coefficients(q, x, 0.0, 0.5).mu2q) for q in qs
             for x in np.linspace(1e-3, 0.5, 200))
    add(3, m2 < 0, f"max mu_2q = {_e(m2)}", "< 0 on 200 kappa in (0, 1/2], q = 1-4",
        "section 4.2")
    low, high = {}, {}
    for q in qs:
        kq = float(sp.kappa_q(q))
        low[q] = max(float(nf.coefficients(q, x, 0.0, 0.5).mu_max)
                     for x in np.linspace(1e-3, kq, 200))
        high[q] = max(float(nf.coefficients(q, x, 0.0, 0.5).mu_max)
                      for x in np.linspace(0.45, 0.5, 20))
    add(4, max(low.values()) < 0 and max(high.values()) < 0,
        f"max_j!=q mu_j on (0, kappa_q]: {', '.join(f'q={q}: {v:.2g}' for q, v in low.items())};"
        f" on [0.45, 0.5]: max {max(high.values()):.2g}",
        "max_{j != q} mu_j < 0 on 200 kappa in (0, kappa_q] and 20 in [0.45, 0.5], sigma = 0",
        "sections 4.1-4.2", values={"low": low, "high": high})
    spread = max(float(np.ptp([nf.coefficients(q, 0.5, sg, 0.0).beta1sigma for q in qs]))
                 for sg in np.linspace(0.05, 1.5, 20))
    add(5, spread <= 1e-12, f"max spread over q = 1-4: {_e(spread)}",
        "<= 1e-12 on 20 sigma in [0.05, 1.5]", "fig:4c caption")
    b1b = [float(nf.coefficients(1, x, 0.0, 0.0).beta1bar) for x in np.linspace(0.4, 0.49, 10)]
    add(6, max(b1b) < 0, f"bar beta_1(q=1) on [0.4, 0.49]: max {_e(max(b1b))}",
        "< 0 on 10 kappa in [0.4, 0.49]", "section 4.2, fig:4b")
    om = {}
    for n in (1000, 10000, 100000):
        p = Params(n=n, q=2, kappa=0.4, sigma=math.pi / 3)
        om[n] = abs(KuramotoProblem(p).Omega_network - p.Omega)
    rate = math.log(om[1000] / om[100000]) / math.log(100)
    add(7, 0.9 < rate < 1.1 and om[100000] < 1e-5,
        f"|Omega_D^n - Omega| = {_e(om[1000])}, {_e(om[10000])}, {_e(om[100000])} "
        f"(n = 1e3, 1e4, 1e5; rate n^-{rate:.3f})",
        "|Omega_D^n - Omega| -> 0 like 1/n (q = 2, kappa = 0.4, sigma = pi/3)", "section 1.2",
        values={str(k): v for k, v in om.items()})
    res = 0.0
    for q in qs:
        for kappa in (0.4, 0.5):
            for sg in (0.0, math.pi / 3):
                for b1, b3 in ((0.0, 0.0), (0.3, 0.5)):
                    pr = KuramotoProblem(Params(n=1000, q=q, kappa=kappa, sigma=sg, b1=b1,
                                                b3=b3))
                    res = max(res, float(np.max(np.abs(pr.rhs(0.0, np.zeros(1000))))))
    add(8, res <= 1e-12, f"max residual {_e(res)}",
        "max_k |d hat u_k/dt - f_k(hat u)| <= 1e-12, n = 1000, q = 1-4, kappa = 0.4 and 0.5, "
        "sigma = 0 and pi/3, (b1, b3) = (0, 0) and (0.3, 0.5); Omega_D^n from the graph's own "
        "sum (errata E3)", "section 1.2")
    res = 0.0
    for q in qs:
        for kappa in (0.4, 0.5):
            for sg in (0.0, math.pi / 3):
                cl = ContinuumProblem(Params(q=q, kappa=kappa, sigma=sg, b1=0.3, b3=0.5), 64)
                res = max(res, float(np.max(np.abs(cl.rhs(0.0, np.zeros(64))))))
    add(9, res <= 1e-12, f"max residual {_e(res)}", "<= 1e-12 on 64 modes, q = 1-4, "
        "kappa = 0.4 and 0.5, sigma = 0 and pi/3", "section 1.2")
    cb = [float(sp.critical_b1(q, 0.5, 0.0)[0]) for q in range(1, 9)]
    add(10, min(cb) > 0, f"CL critical b1 at kappa = 1/2: {[round(x, 12) for x in cb]}",
        "> 0 for q = 1-8 (an eigenvalue chi1(q,q) - b1 = 1/2 > 0 at b1 = 0)",
        "Remark rmk:3a(iii)")
    return out


def theory_claims(theory) -> list[Claim]:
    """The claims of sections 1-4 that need only :mod:`twistkit.theory` (no run, no figure).

    The part of :func:`evaluate_claims` that the reproduction evaluates on a worker while the
    simulations run; ``theory`` is the package (or ``None``: the claims are then missing).
    """
    ctx = ClaimContext(experiments={}, panel_run=_no_run, bif=_no_run, t_end=0.0,
                       theory=theory)
    return [*_c_spectrum(ctx), *_c_theory(ctx), *_c_theory_text(ctx)]


def _no_run(*args):
    raise LookupError("the theory claims use no run")


def evaluate_claims(ctx: ClaimContext, theory_claims: list[Claim] | None = None) -> list[Claim]:
    """Evaluate every claim on ``ctx`` (see :data:`CLAIM_IDS` for the list).

    ``theory_claims``: the result of :func:`theory_claims` for ``ctx.theory`` if already
    computed (the reproduction computes it on a worker, in parallel); else computed here.
    """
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
                                 "term eq. (eqn:ss) coincide almost completely"))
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
    for f in ("fig:5a4", "fig:5b4", "fig:6a4", "fig:6b4"):
        c.append(_c_cont_sim(ctx, f))
    for f in ("fig:5a4", "fig:5b4", "fig:6a4", "fig:6b4"):
        c.append(_c_cont_onset(ctx, f))
    cont_4a = [_c_cont_4a(ctx, "a"), _c_cont_4a(ctx, "b")]
    if theory_claims is None:
        theory_claims = [*_c_spectrum(ctx), *_c_theory(ctx), *_c_theory_text(ctx)]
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
        "The paper's closed form is three times too large: its own eq. (eqn:beta1s') with the "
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
    "bif-cont-onset-6b4", "cont-4a-super", "cont-4a-sub", "prop3a-i", "prop3a-ii",
    "prop3a-iv", "prop3b", "zeta0",
    "b1q-kappa05", "beta1bar-kappa05",
    "beta1sigma-kappa05", "b1q-positive-04", "beta1sigma-sign",
    "prop3a-iii", "chi1-11-dominant", "stable-below-kappa-q", "mu2q-negative",
    "muj-negative-range", "beta1sigma-q-independent", "beta1bar-negative-q1", "omega-d-limit",
    "ts-exact", "tsol-exact-cl", "uncontrolled-kappa05-unstable",
)
