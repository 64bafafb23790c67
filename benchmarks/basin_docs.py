"""The measurements of docs/basins.md (figures and JSON in docs/img/basin_*).

Run once: ``python benchmarks/basin_docs.py ring|variance|kappa|control|spread|all``.
Timings depend on the machine and its load.
"""

from __future__ import annotations

import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import twistkit as tk
from twistkit.experiments.basin import BasinOptions, run_basin, run_basin_grid
from twistkit.io import write_text_atomic
from twistkit.viz.basin import plot_target_fraction, plot_winding_distribution

IMG = Path(__file__).resolve().parents[1] / "docs" / "img"
WORKERS = 2


def save(name: str, obj) -> None:
    write_text_atomic(IMG / f"basin_{name}.json", json.dumps(obj, indent=1, default=float))


def ring(n: int = 100, samples: int = 2000) -> dict:
    p = tk.Params(n=n, q=1, kappa=1 / n, sigma=0.0, b1=0.0, b3=0.0)
    res = run_basin(p, BasinOptions(samples=samples, seed=0), workers=WORKERS)
    s = res.summary()
    plot_winding_distribution(res, IMG / "basin_ring_n100.png")
    print(json.dumps({k: v for k, v in s.items() if k != "fractions"}))
    for f in s["fractions"]:
        if abs(f["winding"]) <= 2:
            print(f)
    save("ring_n100", s)
    return s


def variance_ci(w: np.ndarray, boot: int = 2000) -> tuple[float, float, float]:
    """Sample variance and its 95 % percentile-bootstrap interval (fixed seed)."""
    rng = np.random.default_rng(12345)
    var = float(np.var(w, ddof=1))
    bs = np.array([np.var(rng.choice(w, len(w)), ddof=1) for _ in range(boot)])
    return var, float(np.quantile(bs, 0.025)), float(np.quantile(bs, 0.975))


def variance(ns=(50, 100, 200, 400), samples=(2000, 2000, 2000, 2000)) -> dict:
    rows = []
    for n, m in zip(ns, samples, strict=True):
        p = tk.Params(n=n, q=1, kappa=1 / n, sigma=0.0, b1=0.0, b3=0.0)
        res = run_basin(p, BasinOptions(samples=m, seed=0), workers=WORKERS)
        w = res.winding[res.settled].astype(float)
        var, lo, hi = variance_ci(w)
        rows.append({"n": n, "samples": m, "unclassified": res.unclassified,
                     "mean": float(w.mean()), "var": var, "ci": [lo, hi],
                     "wall_s": res.wall_s, "t_class_median": float(np.median(res.t_class))})
        print(rows[-1], flush=True)
    n = np.array([r["n"] for r in rows], float)
    v = np.array([r["var"] for r in rows])
    se = np.array([(r["ci"][1] - r["ci"][0]) / (2 * 1.96) for r in rows])
    # weighted least squares v = a n + b, and through the origin v = a n
    wts = 1 / se**2
    A = np.stack([n, np.ones_like(n)], axis=1)
    cov = np.linalg.inv(A.T @ (A * wts[:, None]))
    a, b = cov @ (A.T @ (wts * v))
    chi2 = float(np.sum(wts * (v - a * n - b) ** 2))
    a0 = float(np.sum(wts * n * v) / np.sum(wts * n * n))
    se0 = float(1 / math.sqrt(np.sum(wts * n * n)))
    fit = {"slope": float(a), "slope_ci": [float(a - 1.96 * math.sqrt(cov[0, 0])),
                                           float(a + 1.96 * math.sqrt(cov[0, 0]))],
           "intercept": float(b), "intercept_se": float(math.sqrt(cov[1, 1])), "chi2": chi2,
           "dof": len(n) - 2, "slope_origin": a0,
           "slope_origin_ci": [a0 - 1.96 * se0, a0 + 1.96 * se0]}
    print(fit)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.4))
    ax.errorbar(n, v, yerr=[v - [r["ci"][0] for r in rows], [r["ci"][1] for r in rows] - v],
                fmt="o", capsize=3, label="measured (95% bootstrap)")
    xs = np.linspace(0, n.max() * 1.05, 50)
    ax.plot(xs, a * xs + b, "-", label=f"fit {a:.4f} n + {b:.2f}")
    ax.set_xlabel("n (1-nearest-neighbour ring)")
    ax.set_ylabel("variance of the winding number")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(IMG / "basin_variance.png", dpi=120)
    out = {"rows": rows, "fit": fit}
    save("variance", out)
    return out


def kappa(n: int = 100, samples: int = 500) -> dict:
    rows = []
    for kap in (0.05, 0.1, 0.2, 0.3, 0.33, 0.36, 0.4):
        p = tk.Params(n=n, q=1, kappa=kap, sigma=0.0, b1=0.0, b3=0.0)
        res = run_basin(p, BasinOptions(samples=samples, seed=0, t_max=2e4), workers=WORKERS)
        s = res.summary()
        w = res.winding[res.settled]
        rows.append({"kappa": kap, "p": int(math.floor(n * kap * (1 + 1e-12))),
                     "samples": samples, "unclassified": res.unclassified,
                     "var": float(np.var(w, ddof=1)) if len(w) > 1 else None,
                     "max_abs_winding": int(np.max(np.abs(w))) if len(w) else None,
                     "fractions": s["fractions"], "wall_s": res.wall_s})
        print({k: v for k, v in rows[-1].items() if k != "fractions"}, flush=True)
    save("kappa", rows)
    return {"rows": rows}


CASES = [(kap, sig, q) for kap in (0.4, 0.5) for sig in (0.0, math.pi / 3) for q in (1, 2, 3, 4)]
RATIOS = (0.6, 0.8, 0.9, 0.95, 1.0, 1.05, 1.1, 1.25, 1.5, 2.0)


def control(n: int = 100, samples: int = 100) -> dict:
    from twistkit.theory import finite_n_critical_b1

    old = {}
    if (IMG / "basin_control.json").exists():  # resume: keep the cases already measured
        old = {(r["kappa"], r["sigma"], r["q"]): r
               for r in json.loads((IMG / "basin_control.json").read_text())}
    rows = []
    for kap, sig, q in CASES:
        if (kap, sig, q) in old:
            rows.append(old[(kap, sig, q)])
            continue
        b1c = finite_n_critical_b1(n, q, kap, sig)[0]
        b1s = [round(r * b1c, 6) for r in RATIOS]
        p = tk.Params(n=n, q=q, kappa=kap, sigma=sig, b1=b1s[-1], b3=0.5)
        opt = BasinOptions(samples=samples, init="paper", seed=0, t_max=5000)
        t0 = time.perf_counter()
        with tempfile.TemporaryDirectory() as d:
            g = run_basin_grid(p, opt, {"b1": b1s}, out=Path(d) / "store", workers=WORKERS)
        f, lo, hi = g.target_fraction()
        row = {"kappa": kap, "sigma": sig, "q": q, "b1q_n": b1c, "b1": b1s,
               "target_fraction": f.tolist(), "ci_lo": lo.tolist(), "ci_hi": hi.tolist(),
               "unclassified": [r.unclassified for r in g.results],
               "kinds": [sorted({(int(w), str(k)) for w, k in zip(r.winding, r.kind,
                                                               strict=True)})
                         for r in g.results],
               "wall_s": time.perf_counter() - t0}
        rows.append(row)
        print({k: row[k] for k in ("kappa", "sigma", "q", "b1q_n", "target_fraction",
                                   "unclassified", "wall_s")}, flush=True)
    plot_control(rows)
    save("control", rows)
    return {"rows": rows}


def plot_control(rows: list | None = None) -> None:
    """Figure of :func:`control` (from its JSON when ``rows`` is None): one panel per sigma."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if rows is None:
        rows = json.loads((IMG / "basin_control.json").read_text())
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), sharey=True)
    for ax, sig, title in ((axes[0], 0.0, "sigma = 0 (pitchfork)"),
                           (axes[1], math.pi / 3, "sigma = pi/3 (Hopf)")):
        for j, row in enumerate(r for r in rows if abs(r["sigma"] - sig) < 1e-12):
            x = np.array(RATIOS) + 0.003 * (j - 3.5)  # small offsets keep the lines apart
            ax.errorbar(x, row["target_fraction"],
                        yerr=[np.subtract(row["target_fraction"], row["ci_lo"]),
                              np.subtract(row["ci_hi"], row["target_fraction"])],
                        fmt="o-", ms=3, capsize=2, lw=1,
                        label=f"q={row['q']}, kappa={row['kappa']}")
        ax.axvline(1.0, color="k", ls="--", lw=0.8)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("b1 / b1q(n = 100)")
        ax.legend(fontsize=7)
    axes[0].set_ylabel("target's basin fraction (init paper, s = 1)")
    axes[0].set_ylim(-0.03, 1.03)
    fig.tight_layout()
    fig.savefig(IMG / "basin_control_b1.png", dpi=120)


def spread(n: int = 100, samples: int = 100) -> dict:
    from twistkit.theory import finite_n_critical_b1

    rows = []
    spreads = [0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.8))
    for kap, sig, q in [(0.4, 0.0, 2), (0.4, math.pi / 3, 2)]:
        b1c = finite_n_critical_b1(n, q, kap, sig)[0]
        for ratio in (1.1, 1.5, 2.0):
            p = tk.Params(n=n, q=q, kappa=kap, sigma=sig, b1=round(ratio * b1c, 6), b3=0.5)
            opt = BasinOptions(samples=samples, init="paper", seed=0, t_max=5000)
            t0 = time.perf_counter()
            with tempfile.TemporaryDirectory() as d:
                g = run_basin_grid(p, opt, {"spread": spreads}, out=Path(d) / "s",
                                   workers=WORKERS)
            f, lo, hi = g.target_fraction()
            ok = [s for s, x in zip(spreads, f, strict=True) if x >= 0.99]
            row = {"kappa": kap, "sigma": sig, "q": q, "b1": p.b1, "ratio": ratio,
                   "spread": spreads, "target_fraction": f.tolist(), "ci_lo": lo.tolist(),
                   "ci_hi": hi.tolist(), "largest_spread_99": max(ok) if ok else None,
                   "unclassified": [r.unclassified for r in g.results],
                   "wall_s": time.perf_counter() - t0}
            rows.append(row)
            print({k: row[k] for k in ("sigma", "ratio", "target_fraction",
                                       "largest_spread_99", "unclassified", "wall_s")},
                  flush=True)
            ax.plot(spreads, f, "o-", ms=3,
                    label=f"sigma={'pi/3' if sig else '0'}, b1={ratio} b1q")
            ax.fill_between(spreads, lo, hi, alpha=0.15)
    ax.set_xlabel("spread s of --init paper (v uniform on [-s pi, s pi])")
    ax.set_ylabel("target's basin fraction")
    ax.set_xscale("log")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(IMG / "basin_control_spread.png", dpi=120)
    save("spread", rows)
    return {"rows": rows}


def above(n: int = 100, samples: int = 1000) -> dict:
    from twistkit.theory import finite_n_critical_b1

    rows = []
    for kap, sig, q in [(0.4, 0.0, 2), (0.4, math.pi / 3, 2)]:
        b1c = finite_n_critical_b1(n, q, kap, sig)[0]
        p = tk.Params(n=n, q=q, kappa=kap, sigma=sig, b1=round(2 * b1c, 6), b3=0.5)
        res = run_basin(p, BasinOptions(samples=samples, init="paper", seed=0, t_max=5000),
                        workers=WORKERS)
        s = res.summary()
        rows.append({"kappa": kap, "sigma": sig, "q": q, "b1": p.b1, "b1q_n": b1c,
                     "target": s["target"], "unclassified": s["unclassified"],
                     "wall_s": s["wall_s"]})
        print(rows[-1], flush=True)
    save("above", rows)
    return {"rows": rows}


def fine(n: int = 100, samples: int = 100) -> dict:
    """b1 through the bifurcation on a fine grid (q = 2, kappa = 0.4), t_max = 2e4."""
    from twistkit.theory import finite_n_critical_b1

    rows = []
    ratios = (0.97, 0.98, 0.99, 1.0, 1.01, 1.02, 1.03)
    for sig in (0.0, math.pi / 3):
        b1c = finite_n_critical_b1(n, 2, 0.4, sig)[0]
        b1s = [round(r * b1c, 6) for r in ratios]
        p = tk.Params(n=n, q=2, kappa=0.4, sigma=sig, b1=b1s[-1], b3=0.5)
        opt = BasinOptions(samples=samples, init="paper", seed=0, t_max=2e4)
        with tempfile.TemporaryDirectory() as d:
            g = run_basin_grid(p, opt, {"b1": b1s}, out=Path(d) / "s", workers=WORKERS)
        tag = "0" if sig == 0 else "pi3"
        plot_target_fraction(g, IMG / f"basin_fine_q2_sigma{tag}.png", reference=b1c,
                             xlabel=f"b1 (q=2, kappa=0.4, sigma={tag}, n={n}; dashed: b1q)")
        f, lo, hi = g.target_fraction()
        row = {"sigma": sig, "b1q_n": b1c, "ratio": list(ratios), "b1": b1s,
               "target_fraction": f.tolist(), "ci_lo": lo.tolist(), "ci_hi": hi.tolist(),
               "unclassified": [r.unclassified for r in g.results],
               "kinds": [{f"{w}:{k}": int(np.sum((r.winding == w) & (r.kind == k)))
                          for w, k in sorted(set(zip(r.winding.tolist(), r.kind.tolist(),
                                                     strict=True)))}
                         for r in g.results],
               "t_class_median": [float(np.median(r.t_class)) for r in g.results],
               "wall_s": g.stats["wall_s"]}
        rows.append(row)
        print(row, flush=True)
    save("fine", rows)
    return {"rows": rows}


def spread_large(n: int = 100, samples: int = 400) -> dict:
    """Large spreads near the bifurcation (b1 = 1.1 b1q): 400 samples, so that 400 of 400
    puts the Wilson lower bound above 0.99."""
    from twistkit.theory import finite_n_critical_b1

    rows = []
    for kap, sig, q in [(0.4, 0.0, 2), (0.4, math.pi / 3, 2)]:
        b1c = finite_n_critical_b1(n, q, kap, sig)[0]
        for b3 in (0.5, 0.0):
            p = tk.Params(n=n, q=q, kappa=kap, sigma=sig, b1=round(1.1 * b1c, 6), b3=b3)
            for s in (1.0, 6.0, 30.0, 100.0):
                res = run_basin(p, BasinOptions(samples=samples, init="paper", spread=s,
                                                seed=0, t_max=5000), workers=WORKERS)
                rows.append({"kappa": kap, "sigma": sig, "q": q, "b1": p.b1, "b3": b3,
                             "spread": s, "target": res.target(),
                             "unclassified": res.unclassified, "wall_s": res.wall_s})
                print(rows[-1], flush=True)
    save("spread_large", rows)
    return {"rows": rows}


if __name__ == "__main__":
    which = sys.argv[1:] or ["all"]
    for name in ("ring", "variance", "kappa", "above", "control", "spread", "spread_large",
                 "fine", "plot_control"):
        if "all" in which or name in which:
            t = time.perf_counter()
            globals()[name]()
            print(f"== {name}: {time.perf_counter() - t:.1f} s", flush=True)
