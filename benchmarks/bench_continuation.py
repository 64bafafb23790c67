"""Acceptance measurements of ``twistkit continue``; numbers go to docs/continuation.md.

Sections (``--only`` picks some):

* ``onset``: ``r^2 / (-mu / beta)`` at user points ``b1 = b1c -+ mu`` (pitchfork, Hopf,
  subcritical; CL and KM), eq. (29);
* ``sim``: continuation against long simulations (``twistkit.run_to_steady_state`` from the
  paper's random initial condition): ``|r_cont - r_sim|`` and the period;
* ``stab``: simulations started near unstable branch points (they must leave) and near stable
  ones (they must stay);
* ``phase``: evidence for the phase condition: smallest singular values of the plain
  Jacobian, the bordered (phase-condition) system and the reflection-odd restriction, the
  multiplier ``c`` at sigma = 0, the oddness of the solution, a half-node shift's residual;
* ``speed``: one fig:5a4 panel (q = 2, b3 = 0.5, 21 gains) by continuation and by
  ``twistkit.experiments.bifurcation.bifurcation_diagram`` in the same process;
* ``floquet``: period doubling and torus events of oscillating branches (q = 2, kappa = 0.4,
  b3 = 0; sigma = pi/3 and 0.5) against the resolution (CL M, KM n), with the orbit defect
  (``km_orbit_defect``) of the co-moving state at each event.

Usage::

    python benchmarks/bench_continuation.py [--only onset,sim,stab,phase,speed] [--n 200]
        [--modes 64] [--json FILE]   (sections: onset,sim,stab,phase,speed,floquet)

Timings are wall-clock on whatever machine runs it (noisy under load).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import numpy as np  # noqa: E402

import twistkit as tk  # noqa: E402
from twistkit.continuation import (  # noqa: E402
    ContinuationOptions,
    EventOptions,
    NewtonOptions,
    PseudoArclength,
    SwitchOptions,
    km_orbit_defect,
    solve_at,
)
from twistkit.continuation import continuation as _continuation  # noqa: E402
from twistkit.continuation.problem import RelativeEquilibriumProblem  # noqa: E402
from twistkit.theory import spectrum as sp  # noqa: E402
from twistkit.theory.normal_form import coefficients  # noqa: E402

PI3 = math.pi / 3


def options(at=(), amplitude0=None, **kw):
    """``ContinuationOptions`` with the user points ``at`` and the first amplitude."""
    sw = SwitchOptions() if amplitude0 is None else SwitchOptions(amplitude0=amplitude0)
    return ContinuationOptions(**kw, events=EventOptions(at=tuple(at)), switching=sw)


def continuation(prob, opts):
    """Pseudo-arclength continuation of ``prob`` with ``opts``."""
    return _continuation(prob, PseudoArclength(), opts)

CASES = {
    "pitchfork": dict(q=2, kappa=0.4, sigma=0.0, b3=0.5),
    "hopf": dict(q=2, kappa=0.4, sigma=PI3, b3=0.5),
    "subcritical": dict(q=1, kappa=0.4, sigma=0.0, b3=0.0),
}


def make(model, case, n, modes, b1=0.0):
    p = dict(CASES[case], b1=b1)
    if model == "km":
        return tk.KuramotoProblem(tk.Params(n=n, **p))
    return tk.ContinuumProblem(tk.Params(**p), modes=modes)


def b1crit(model, case, n):
    c = CASES[case]
    if model == "km":
        return sp.finite_n_critical_b1(n, c["q"], c["kappa"], c["sigma"])[0]
    return sp.b1q(c["q"], c["kappa"], c["sigma"])


def onset(n, modes):
    rows = []
    mus = (1e-2, 3e-3, 1e-3, 3e-4, 1e-4)
    for case in CASES:
        c = CASES[case]
        nf = coefficients(c["q"], c["kappa"], c["sigma"], c["b3"])
        for model in ("cl", "km"):
            b1c = b1crit(model, case, n)
            sgn = -1.0 if nf.beta > 0 else 1.0
            at = tuple(b1c + sgn * m for m in mus)
            lo, hi = (b1c - 0.02, b1c + 0.2) if sgn > 0 else (b1c - 0.2, b1c + 0.02)
            start, stop = (lo, hi) if sgn > 0 else (hi, lo)
            opts = options(start=start, stop=stop, at=at, r_max=0.5, amplitude0=0.005)
            res = continuation(make(model, case, n, modes), opts)
            for m, a in zip(mus, at, strict=True):
                pts = [p for p in res.points if p.branch == 1 and abs(p.value - a) < 1e-12]
                if not pts:
                    continue
                pt = min(pts, key=lambda p: p.r)
                ratio = pt.r**2 * nf.beta / (b1c - a)
                rows.append(dict(case=case, model=model, mu=m, r=pt.r, ratio=ratio,
                                 stable=pt.stable))
                print(f"onset {case:<11} {model} mu={m:<7g} r={pt.r:.6f} "
                      f"r^2/(-mu/beta)={ratio:.6f} stable={pt.stable}", flush=True)
    return rows


def simulate_steady(model, case, n, modes, b1):
    params = tk.Params(n=n if model == "km" else max(modes, 8), b1=b1, **CASES[case])
    v0 = None
    if model == "cl":  # the CL needs a smooth initial profile (ContinuumProblem docs)
        x = np.arange(modes) / modes
        q = CASES[case]["q"]
        v0 = 0.05 * np.sin(2 * np.pi * q * x + 0.3) + 0.02 * np.cos(2 * np.pi * x)
    from twistkit.experiments.steady import SteadyOptions

    spec = tk.ModelSpec("km") if model == "km" else tk.ModelSpec("cl", modes=modes)
    st = tk.run_to_steady_state(params, tk.RunSettings(t_end=1000, save_every=1.0),
                                SteadyOptions(t_max=20000, rtol_r=1e-9, atol_r=1e-11),
                                spec, v0=v0)
    return st


def sim(n, modes):
    rows = []
    grid = {"pitchfork": (0.42, 0.46, 0.50), "hopf": (0.16, 0.20, 0.24)}
    for case, b1s in grid.items():
        for model in ("km", "cl"):
            opts = options(start=0.6, stop=0.1, at=b1s)
            t0 = time.perf_counter()
            res = continuation(make(model, case, n, modes), opts)
            t_cont = time.perf_counter() - t0
            for b1 in b1s:
                pt = [p for p in res.points if p.branch == 1 and abs(p.value - b1) < 1e-12][0]
                t0 = time.perf_counter()
                st = simulate_steady(model, case, n, modes, b1)
                t_sim = time.perf_counter() - t0
                row = dict(case=case, model=model, b1=b1, r_cont=pt.r, r_sim=st.r,
                           dr=abs(pt.r - st.r), stable=pt.stable, converged=st.converged,
                           t_reached=st.t_reached, t_cont_s=t_cont, t_sim_s=t_sim)
                if pt.period is not None:
                    row.update(period_cont=pt.period, period_sim=st.rotation_period,
                               dperiod_rel=abs(pt.period / st.rotation_period - 1))
                rows.append(row)
                print("sim", json.dumps(row), flush=True)
    return rows


def _integrate(prob, v0, t_end):
    import scipy.integrate as sint

    sol = sint.solve_ivp(prob.rhs, (0, t_end), v0, method="DOP853", rtol=1e-10, atol=1e-12)
    return sol.y[:, -1]


def stab(n, modes):
    rows = []
    rng = np.random.default_rng(0)
    checks = [("km", "pitchfork", 0.45), ("km", "pitchfork", 0.36), ("cl", "pitchfork", 0.36),
              ("cl", "subcritical", 0.2), ("km", "subcritical", 0.2), ("cl", "hopf", 0.2)]
    for model, case, b1 in checks:
        start, stop = (0.0, 0.6) if case == "subcritical" else (0.6, 0.1)
        res = continuation(make(model, case, n, modes), options(
            start=start, stop=stop, at=(b1,)))
        br = res.branches[1]
        for pt in [p for p in res.points if p.branch == 1]:
            i = int(np.argmin(np.abs(br.values - b1) + 10 * np.abs(br.r - pt.r)))
            prob = make(model, case, n, modes, b1)
            rep = RelativeEquilibriumProblem(prob, "b1", br.mode)
            x0 = np.append(br.states[i], 0.0 if br.speed is None else br.speed[i])
            x = solve_at(rep, x0, b1, NewtonOptions())
            v0 = x[:-1] + 1e-6 * rng.standard_normal(x.size - 1)
            vend = _integrate(prob, v0, 1500.0)
            r_end = float(tk.leading_term(prob.theta + vend, prob.params.q,
                                          offset=1 if model == "km" else 0).r)
            row = dict(model=model, case=case, b1=b1, r_branch=pt.r, stable=pt.stable,
                       max_re=pt.max_re, r_after_t1500=r_end, left=abs(r_end - pt.r) > 1e-4)
            rows.append(row)
            print("stab", json.dumps(row), flush=True)
    return rows


def phase(n):
    prob = tk.KuramotoProblem(tk.Params(n=n, q=2, kappa=0.4, b3=0.5, b1=0.45))
    res = continuation(prob, options(start=0.6, stop=0.4, at=(0.45,)))
    br = res.branches[1]
    rep = RelativeEquilibriumProblem(prob, "b1", 2)
    i = int(np.argmin(np.abs(br.values - 0.45)))
    x = solve_at(rep, np.append(br.states[i], 0.0), 0.45, NewtonOptions())
    v, c = x[:-1], x[-1]
    jac = rep.field_jacobian(v, 0.45)
    gx, _ = rep.jacobian(x, 0.45)
    # reflection k -> n - k (mod n), v -> -v: orthonormal basis of the odd subspace
    k = np.arange(1, n + 1)
    refl = (n - k) % n  # index of node n - k (node n has index n - 1)
    refl = np.where(refl == 0, n, refl) - 1
    basis = []
    for j in range(n):
        e = np.zeros(n)
        e[j] += 1
        e[refl[j]] -= 1
        if np.linalg.norm(e) > 0 and j < refl[j]:
            basis.append(e / np.linalg.norm(e))
    pb = np.array(basis).T
    sv = lambda a: float(np.linalg.svd(a, compute_uv=False)[-1])  # noqa: E731
    odd_defect = float(np.max(np.abs(v + v[refl])))
    # a half-node shift by Fourier interpolation
    spec = np.fft.rfft(v)
    kk = np.arange(spec.size)
    vs = np.fft.irfft(spec * np.exp(-2j * np.pi * kk * 0.5 / n), n=n)
    out = dict(n=n, b1=0.45, r=rep.r(x), c_multiplier=float(c),
               smin_plain=sv(jac), smin_bordered=sv(gx), smin_odd=sv(pb.T @ jac @ pb),
               odd_defect=odd_defect,
               residual=float(np.max(np.abs(prob.rhs(0, v)))),
               residual_half_node_shift=float(np.max(np.abs(prob.rhs(0, vs)))))
    print("phase", json.dumps(out), flush=True)
    return out


def speed(n, repeats: int = 3):
    """One fig:5a4 panel (q = 2, kappa = 0.4, sigma = 0, b3 = 0.5, 21 gains 0.7-1.1 b1q) by
    continuation and by the steady-state sweep, in this process: one warm-up call of each,
    then ``repeats`` alternating timed calls (best and all reported)."""
    from twistkit.experiments.bifurcation import bifurcation_diagram
    from twistkit.experiments.cluster import Execution

    q, kappa, sigma, b3 = 2, 0.4, 0.0, 0.5
    b1q = sp.b1q(q, kappa, sigma)
    grid = np.round(np.linspace(0.7 * b1q, 1.1 * b1q, 21), 6)
    params = tk.Params(n=n, q=q, kappa=kappa, sigma=sigma, b3=b3)

    def cont():
        return continuation(tk.KuramotoProblem(params),
                            options(start=float(grid[-1]), stop=float(grid[0]),
                                    at=tuple(grid)))

    def bif():
        return bifurcation_diagram(params, grid, execution=Execution(
            processes=False, workers=1, progress=False)).dataset

    res, ds = cont(), bif()  # warm-up: numba's cache, imports
    t_cont, t_bif = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = cont()
        t_cont.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        ds = bif()
        t_bif.append(time.perf_counter() - t0)
    r_cont = {round(p.value, 6): p.r for p in res.points if p.stable}
    r_bif = ds["r"].values
    diffs = [abs(r_cont[round(g, 6)] - rb) for g, rb in zip(grid, r_bif, strict=True)
             if round(g, 6) in r_cont]
    out = dict(n=n, points=len(grid), t_continuation_s=min(t_cont),
               t_bifurcation_s=min(t_bif), ratio=min(t_bif) / min(t_cont),
               t_continuation_all=[round(t, 4) for t in t_cont],
               t_bifurcation_all=[round(t, 4) for t in t_bif],
               max_dr=float(max(diffs)), compared=len(diffs),
               loadavg=[round(x, 2) for x in os.getloadavg()])
    print("speed", json.dumps(out), flush=True)
    return out


def floquet():
    rows = []
    cases = [("pd", math.pi / 3, [("cl", 64), ("cl", 96), ("cl", 128), ("km", 60), ("km", 100)]),
             ("torus", 0.5, [("cl", 64), ("cl", 128), ("cl", 256)])]
    for name, sigma, grids in cases:
        for model, size in grids:
            def mk(b1, model=model, size=size, sigma=sigma):
                p = tk.Params(n=size, q=2, kappa=0.4, sigma=sigma, b3=0.0, b1=b1)
                return tk.KuramotoProblem(p) if model == "km" else \
                    tk.ContinuumProblem(p, modes=size)
            t0 = time.perf_counter()
            res = continuation(mk(0.6), options(start=0.6, stop=0.0, r_max=1.5))
            t = time.perf_counter() - t0
            br = res.branches[1]
            for e in res.events:
                if e.kind not in ("period-doubling", "torus"):
                    continue
                i = int(np.argmin(np.abs(br.values - e.value) + 10 * np.abs(br.r - e.r)))
                row = dict(case=name, model=model, size=size, sigma=sigma, kind=e.kind,
                           b1=e.value, r=e.r, period=float(br.period[i]),
                           defect=km_orbit_defect(mk(br.values[i]), br.states[i],
                                                  br.speed[i]), t_s=t)
                rows.append(row)
                print("floquet", json.dumps(row), flush=True)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", default="onset,sim,stab,phase,speed")
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--modes", type=int, default=64)
    ap.add_argument("--speed-n", default="400,1000",
                    help="network sizes of the speed section (comma-separated; the paper's "
                    "fig:5a4 is n = 1000)")
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    out = {}
    for name in a.only.split(","):
        if name == "onset":
            out[name] = onset(a.n, a.modes)
        elif name == "sim":
            out[name] = sim(a.n, a.modes)
        elif name == "stab":
            out[name] = stab(a.n, a.modes)
        elif name == "phase":
            out[name] = phase(a.n)
        elif name == "speed":
            out[name] = [speed(int(k)) for k in str(a.speed_n).split(",")]
        elif name == "floquet":
            out[name] = floquet()
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1, default=float))


if __name__ == "__main__":
    main()
