"""Figures and numbers of ``docs/kernels.md``.  Run from the repository root:

    python docs/scripts/kernel_figures.py [critical|bifurcation|graphon|all]

Writes ``docs/img/kernel_*.png`` (and ``.json`` with the numbers) atomically, with provenance.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import twistkit as tk  # noqa: E402
from twistkit.io import atomic_path, provenance, write_text_atomic  # noqa: E402
from twistkit.theory import kernel_theory as kt  # noqa: E402

IMG = Path(__file__).resolve().parents[1] / "img"


def save(fig, name: str, meta: dict) -> None:
    path = IMG / name
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png", dpi=110,
                    metadata={"Software": "twistkit", "Description": json.dumps(provenance())})
    write_text_atomic(path.with_suffix(".json"), json.dumps({**meta, "provenance": provenance()},
                                                             indent=1, default=float))
    plt.close(fig)
    print("written", path)


def critical() -> None:
    ells = np.geomspace(0.02, 1.0, 60)
    amps = np.linspace(-1, 1, 81)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    meta: dict = {"sigma": 0.0}
    for name, xs, ax, fmt in (("exp", ells, axes[0], "exp:{:.6g}"),
                              ("cos", amps, axes[1], "cos:{:.6g}")):
        for q in (1, 2, 3, 4):
            vals, modes = [], []
            for v in xs:
                b, m = kt.kernel_critical_b1(q, fmt.format(v), 0.0)
                vals.append(b)
                modes.append(m)
            vals, modes = np.array(vals), np.array(modes)
            line, = ax.plot(xs, vals, "-", label=f"q = {q}")
            other = modes != q
            ax.plot(xs[other], vals[other], "x", color=line.get_color(), ms=4)
            meta[f"{name}_q{q}"] = {"param": xs.tolist(), "critical_b1": vals.tolist(),
                                    "mode": modes.tolist()}
        ax.axhline(0, color="k", lw=0.6)
        ax.grid(alpha=0.3)
        ax.set_ylabel("critical gain  sup_l chi_1^W(l, q)   (sigma = 0)")
        ax.legend(fontsize=8, title="x: critical mode l != q", title_fontsize=7)
    axes[0].set_xscale("log")
    axes[0].set_xlabel("ell  (W = exp(-x/ell))")
    axes[1].set_xlabel("A  (W = 1 + A cos 2 pi x)")
    fig.suptitle("Critical feedback gain of the q-twisted state (CL); times cos(sigma) for "
                 "sigma != 0", fontsize=9)
    fig.tight_layout()
    save(fig, "kernel_critical_gain.png", meta)


def bifurcation() -> None:
    cases = [("exp:0.2", 1, 0.0, 0.2), ("cos:0.8", 1, 0.5, 0.4)]
    n = 256
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    meta = {}
    for (spec, q, sigma, b3), ax in zip(cases, axes, strict=True):
        t0 = time.perf_counter()
        nf = kt.kernel_coefficients(q, spec, sigma, b3)
        b1c, _ = kt.kernel_finite_n_critical_b1(n, q, spec, sigma)
        mus = -np.array([0.0005, 0.001, 0.002, 0.004, 0.008, 0.015, 0.025, 0.04])
        x = np.arange(1, n + 1) / n
        rs = []
        for mu in mus:
            p = tk.Params(n=n, q=q, kappa=0.4, sigma=sigma, b1=b1c + mu, b3=b3)
            t_end = min(8 / abs(mu), 8000)
            res = tk.simulate(p, tk.RunSettings(t_end=t_end, save_every=t_end / 40), kernel=spec,
                              v0=math.sqrt(-mu / nf.beta) * np.cos(2 * np.pi * q * x))
            rs.append(float(res.fit().r[-1]))
        rs = np.array(rs)
        p = tk.Params(n=n, q=q, kappa=0.4, sigma=sigma, b1=b1c + 0.002, b3=b3)
        above = tk.simulate(p, tk.RunSettings(t_end=4000, save_every=100), kernel=spec,
                            v0=0.05 * np.cos(2 * np.pi * q * x)).fit().r[-1]
        slope = np.linalg.lstsq(np.c_[mus[:4], mus[:4] ** 2], rs[:4] ** 2, rcond=None)[0][0]
        grid = np.linspace(mus.min() * 1.05, 0.004, 200)
        ax.plot(b1c + grid, np.sqrt(np.clip(-grid / nf.beta, 0, None)), "-",
                label=f"normal form r = sqrt(-mu/beta), beta = {nf.beta:.4g}")
        ax.plot(b1c + mus, rs, "o", label=f"KM n = {n} (steady r)")
        ax.plot([b1c + 0.002], [above], "s", ms=5, color="C1",
                label=f"KM above onset (r = {above:.1e}, from 0.05)")
        ax.axvline(b1c, color="k", lw=0.6)
        ax.set_xlabel("b1")
        ax.set_ylabel("amplitude r of the leading term")
        kind = "pitchfork" if sigma == 0 else "Hopf"
        ax.set_title(f"{spec}: q = {q}, sigma = {sigma:g}, b3 = {b3:g} ({kind}); "
                     f"slope -1/beta to {abs(slope * nf.beta + 1):.1e}", fontsize=8)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        meta[spec] = {"q": q, "sigma": sigma, "b3": b3, "n": n, "b1c_n": b1c, "beta": nf.beta,
                      "mu": mus.tolist(), "r": rs.tolist(), "slope_fit": slope,
                      "slope_rel_err": abs(slope * nf.beta + 1), "r_above_onset": above,
                      "wall_s": time.perf_counter() - t0}
    fig.tight_layout()
    save(fig, "kernel_bifurcation.png", meta)


def graphon() -> None:
    from twistkit.experiments.graphon_convergence import graphon_convergence_study
    from twistkit.viz.convergence import plot_convergence

    p = tk.Params(n=512, q=1, sigma=0.3, b1=0.2, b3=0.1)
    opts = tk.ConvergenceOptions(tk.StudyNetworks(ns=(64, 128, 256, 512)),
                                 tk.StudyRuns(t_end=20.0), tk.ContinuumResolution(modes=2048))
    res = graphon_convergence_study(p, "1 - max(x, y)", opts)
    fig = plot_convergence(res)
    save(fig, "kernel_convergence_graphon.png", res.to_dict())


if __name__ == "__main__":
    which = sys.argv[1] if len(sys.argv) > 1 else "all"
    for name, fn in (("critical", critical), ("bifurcation", bifurcation), ("graphon", graphon)):
        if which in (name, "all"):
            fn()
