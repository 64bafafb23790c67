"""The claims about the theory (sections 1-4): the spectrum, the normal form's coefficients
and the exact solutions.  They need only :mod:`twistkit.theory` (no run, no figure):
:func:`theory_claims` evaluates them all."""

from __future__ import annotations

import math

import numpy as np

from twistkit.reproduce.claims.base import Claim, ClaimContext, fmt, theory_missing

__all__ = ["theory_claims"]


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
                        ("b1q-positive-04", "kappa = 0.4: condition (12) fails for l = q "
                         "at b1 = 0 (b1q > 0, q = 1-4)"),
                        ("beta1sigma-sign", "beta1sigma-bar > 0 on 0 < sigma < pi/2 for q = 2-4 "
                         "(kappa = 0.4) and kappa = 0.5; only in part of it for q = 1")):
            out.append(theory_missing(cid, st, "sections 3-4, 6", "see statement"))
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
                     "0", f"max |beta1bar| = {fmt(max(map(abs, bb)))}", "|beta1bar| <= 1e-12",
                     max(map(abs, bb)) <= 1e-12))
    sig = np.linspace(0.05, math.pi / 2 - 0.05, 12)
    diffs = []
    for s in sig:
        closed = 3 * math.cos(s) * math.sin(s) ** 2 / (2 * (4 - 3 * math.cos(s) ** 2))
        for q in (1, 2, 3, 4):
            diffs.append(abs(float(nf.coefficients(q, 0.5, s, 0.5).beta1sigma) - closed))
    out.append(Claim("beta1sigma-kappa05", "At kappa = 1/2, beta1sigma-bar = 3 cos(sigma) "
                     "sin^2(sigma) / (2 (4 - 3 cos^2 sigma)), independent of q", "section 4.3",
                     "closed form", f"max |general - closed form| = {fmt(max(diffs))}",
                     "<= 1e-10 on 12 sigma in (0, pi/2), q = 1-4", max(diffs) <= 1e-10))
    pos = [float(sp.b1q(q, 0.4, 0.0)) for q in (1, 2, 3, 4)]
    out.append(Claim("b1q-positive-04", "kappa = 0.4: the q-twisted solution is unstable "
                     "without control since condition (12) fails for l = q at b1 = 0",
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


def _c_spectrum(ctx):
    """Propositions prop:3a(i), (ii), (iv) and prop:3b on chi1, chi2 (need theory)."""
    ids = ("prop3a-i", "prop3a-ii", "prop3a-iv", "prop3b")
    sts = ("chi1(q,q) = 1/2 and chi1(l,q) = 0 (l != q) at kappa = 1/2; chi1 -> 0 as kappa -> 0",
           "chi1(q,q) < 0 on (0, kappa_q) and > 0 on (kappa_q, 1/2), kappa_q = zeta0/(2 pi q)",
           "chi1(l,q) < chi1(q,q) for l >= 2q and kappa <= kappa_q",
           "chi2(q,q) = 1/2 at kappa = 1/2 and chi2(q,q) > 0 on (0, 1/2]")
    if ctx.theory is None:
        return [theory_missing(i, s, "section 3", "as stated") for i, s in zip(ids, sts,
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
        "Section 1.2: eq. (3) is a particular solution of (1) (also on the complete "
        "graph, kappa = 1/2), whether b1, b3 = 0 or not",
        "Section 1.2: eq. (7) is a particular solution of the CL (6)",
        "Remark rmk:3a(iii): for b1 = 0 and kappa = 1/2 the q-twisted solution is unstable for "
        "every q",
    )
    if ctx.theory is None:
        return [theory_missing(i, st, "sections 1-4", "as stated") for i, st in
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
    add(0, max(small) < 0, f"max chi1 at kappa = 1e-4: {fmt(max(small))}",
        "chi1(l, q; 1e-4) < 0 for q = 1-4, l = 1-12", "prop:3a(iii)")
    kk = np.linspace(1e-3, 0.499, 300)
    gap = min(float(sp.chi1(1, 1, x)) - max(float(sp.chi1(ell, 1, x)) for ell in range(2, 60))
              for x in kk)
    add(1, gap > 0, f"min_kappa [chi1(1,1) - max_l chi1(l,1)] = {fmt(gap)}",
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
        "the CL critical b1 (sup_l chi1(l, q), eq. (12)) <= 0 on 400 kappa in "
        "(0, kappa_q), q = 1-4", "section 3, Remark rmk:3a(ii)",
        values={str(q): list(w) for q, w in worst.items()})
    m2 = max(float(nf.coefficients(q, x, 0.0, 0.5).mu2q) for q in qs
             for x in np.linspace(1e-3, 0.5, 200))
    add(3, m2 < 0, f"max mu_2q = {fmt(m2)}", "< 0 on 200 kappa in (0, 1/2], q = 1-4",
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
    add(5, spread <= 1e-12, f"max spread over q = 1-4: {fmt(spread)}",
        "<= 1e-12 on 20 sigma in [0.05, 1.5]", "fig:4c caption")
    b1b = [float(nf.coefficients(1, x, 0.0, 0.0).beta1bar) for x in np.linspace(0.4, 0.49, 10)]
    add(6, max(b1b) < 0, f"bar beta_1(q=1) on [0.4, 0.49]: max {fmt(max(b1b))}",
        "< 0 on 10 kappa in [0.4, 0.49]", "section 4.2, fig:4b")
    om = {}
    for n in (1000, 10000, 100000):
        p = Params(n=n, q=2, kappa=0.4, sigma=math.pi / 3)
        om[n] = abs(KuramotoProblem(p).Omega_network - p.Omega)
    rate = math.log(om[1000] / om[100000]) / math.log(100)
    add(7, 0.9 < rate < 1.1 and om[100000] < 1e-5,
        f"|Omega_D^n - Omega| = {fmt(om[1000])}, {fmt(om[10000])}, {fmt(om[100000])} "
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
    add(8, res <= 1e-12, f"max residual {fmt(res)}",
        "max_k |d hat u_k/dt - f_k(hat u)| <= 1e-12, n = 1000, q = 1-4, kappa = 0.4 and 0.5, "
        "sigma = 0 and pi/3, (b1, b3) = (0, 0) and (0.3, 0.5); Omega_D^n from the graph's own "
        "sum (errata E3)", "section 1.2")
    res = 0.0
    for q in qs:
        for kappa in (0.4, 0.5):
            for sg in (0.0, math.pi / 3):
                cl = ContinuumProblem(Params(q=q, kappa=kappa, sigma=sg, b1=0.3, b3=0.5), 64)
                res = max(res, float(np.max(np.abs(cl.rhs(0.0, np.zeros(64))))))
    add(9, res <= 1e-12, f"max residual {fmt(res)}", "<= 1e-12 on 64 modes, q = 1-4, "
        "kappa = 0.4 and 0.5, sigma = 0 and pi/3", "section 1.2")
    cb = [float(sp.critical_b1(q, 0.5, 0.0)[0]) for q in range(1, 9)]
    add(10, min(cb) > 0, f"CL critical b1 at kappa = 1/2: {[round(x, 12) for x in cb]}",
        "> 0 for q = 1-8 (an eigenvalue chi1(q,q) - b1 = 1/2 > 0 at b1 = 0)",
        "Remark rmk:3a(iii)")
    return out


def theory_claims(theory) -> list[Claim]:
    """The claims of sections 1-4 that need only :mod:`twistkit.theory` (no run, no figure).

    The part of :func:`evaluate_claims` that the reproduction evaluates on a worker while the
    simulations run; ``theory`` holds the theory modules
    (:class:`~twistkit.reproduce.pipeline.TheoryModules`, or ``None``: the claims are then
    missing).
    """
    ctx = ClaimContext(experiments={}, panel_run=_no_run, bif=_no_run, t_end=0.0,
                       theory=theory)
    return [*_c_spectrum(ctx), *_c_theory(ctx), *_c_theory_text(ctx)]


def _no_run(*args):
    raise LookupError("the theory claims use no run")
