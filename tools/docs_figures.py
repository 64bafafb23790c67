"""The figures of the how-to guides, the explanation pages and the home page.

``python tools/docs_figures.py OUTDIR`` writes every figure as ``OUTDIR/<name>.png``. Each is
a small computation (the theory's closed forms, a continuation on 32 Fourier modes, short
simulations of a few hundred oscillators), so the whole set takes seconds; the docs build
(``tools/docs_hooks.py``) runs this script in a subprocess and caches its output keyed on the
script and on the code under ``src/twistkit``.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import twistkit as tk  # noqa: E402

FIGURES: dict[str, Callable[[], plt.Figure]] = {}


def figure(name: str) -> Callable[[Callable[[], plt.Figure]], Callable[[], plt.Figure]]:
    def register(fn: Callable[[], plt.Figure]) -> Callable[[], plt.Figure]:
        FIGURES[name] = fn
        return fn
    return register


def _continued(q: int = 1, kappa: float = 0.5, sigma: float = math.pi / 3, b3: float = 0.5):
    prob = tk.ModelSpec("cl", modes=32, backend="numpy").build(
        tk.Params(q=q, kappa=kappa, sigma=sigma, b1=0.3, b3=b3))
    opts = tk.ContinuationOptions(start=0.3, stop=0.12)
    return tk.continuation(prob, tk.PseudoArclength(), opts)


@figure("bifurcation")
def bifurcation() -> plt.Figure:
    q, kappa, sigma, b3 = 1, 0.5, math.pi / 3, 0.5
    res = _continued(q, kappa, sigma, b3)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for i, br in enumerate(res.branches):
        b1, r = np.asarray(br.values), np.asarray(br.r)
        stable = np.asarray(br.stable, dtype=bool)
        label = "twisted state" if i == 0 else "oscillating twisted state"
        ax.plot(b1, np.where(stable, r, np.nan), "-", color=f"C{i}", lw=2,
                label=f"{label}, stable")
        ax.plot(b1, np.where(stable, np.nan, r), "--", color=f"C{i}", lw=1.2,
                label=f"{label}, unstable")
    nf = tk.coefficients(q, kappa, sigma, b3)
    b1 = np.linspace(0.12, nf.b1q, 200)
    ax.plot(b1, tk.predicted_r(b1, q, kappa, sigma, b3), "k:", label="centre manifold")
    for ev in res.events:
        ax.plot(ev.value, 0.0, "kx", ms=8)
        ax.annotate(ev.kind, (ev.value, 0.0), textcoords="offset points", xytext=(4, 6))
    ax.set_xlabel("linear gain $b_1$")
    ax.set_ylabel("amplitude $r$")
    ax.set_title("q = 1, κ = 1/2, σ = π/3, b3 = 0.5 (continuum limit, 32 modes)")
    ax.legend(fontsize=7)
    return fig


@figure("critical_gain")
def critical_gain() -> plt.Figure:
    kappa = np.linspace(0.01, 0.5, 120)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for q in range(1, 5):
        ax.plot(kappa, [tk.critical_b1(q, k, math.pi / 3)[0] for k in kappa], label=f"q = {q}")
    ks = np.linspace(0.05, 0.5, 10)
    ax.plot(ks, [tk.finite_n_critical_b1(40, 2, k, math.pi / 3)[0] for k in ks], "ko",
            mfc="none", label="q = 2, n = 40")
    ax.axhline(0, color="0.5", lw=0.7)
    ax.set_xlabel("κ")
    ax.set_ylabel("critical gain $b_{1c}$")
    ax.set_title("σ = π/3: the target is stable for $b_1 > \\max(b_{1c}, 0)$")
    ax.legend(fontsize=8)
    return fig


@figure("spectrum")
def spectrum() -> plt.Figure:
    q, kappa, sigma = 2, 0.4, math.pi / 3
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(8.8, 3.4))
    for b1 in (0.0, 0.3, 0.6):
        lam = tk.finite_n_eigenvalues(100, q, kappa, sigma, b1)
        ax.plot(lam.real, lam.imag, ".", label=f"$b_1$ = {b1}")
    ax.axvline(0, color="0.5", lw=0.7)
    ax.set_xlabel("Re λ")
    ax.set_ylabel("Im λ")
    ax.set_title("n = 100, q = 2, κ = 0.4, σ = π/3")
    ax.legend(fontsize=8)
    ls = np.arange(1, 13)
    ax2.plot(ls, [tk.cl_eigenvalues(int(m), q, kappa, sigma, 0.0).real for m in ls], "o-")
    ax2.axhline(0, color="0.5", lw=0.7)
    ax2.set_xlabel("mode l")
    ax2.set_ylabel("Re λ_l (continuum limit, $b_1$ = 0)")
    fig.tight_layout()
    return fig


@figure("normal_form")
def normal_form() -> plt.Figure:
    kappa = np.linspace(0.02, 0.5, 120)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for sigma in (0.0, math.pi / 6, math.pi / 3):
        beta = [tk.coefficients(1, k, sigma, 0.5).beta for k in kappa]
        ax.plot(kappa, beta, label=f"σ = {sigma:.3g}")
    ax.axhline(0, color="0.5", lw=0.7)
    ax.set_xlabel("κ")
    ax.set_ylabel("β (q = 1, $b_3$ = 0.5)")
    ax.set_title("β > 0: supercritical, the bifurcating state is stable")
    ax.legend(fontsize=8)
    return fig


@figure("finite_n")
def finite_n() -> plt.Figure:
    q, kappa, sigma = 2, 0.4, math.pi / 3
    ns = np.array([20, 40, 80, 160, 320, 640, 1280])
    cl = tk.critical_b1(q, kappa, sigma)[0]
    fn = np.array([tk.finite_n_critical_b1(int(n), q, kappa, sigma)[0] for n in ns])
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.loglog(ns, np.abs(fn - cl) + 1e-16, "o-", label="|b1c(n) − b1c(CL)|")
    ax.loglog(ns, 1.0 / ns, "k:", label="1/n")
    ax.set_xlabel("n")
    ax.set_ylabel("distance to the continuum limit")
    ax.set_title("q = 2, κ = 0.4, σ = π/3")
    ax.legend(fontsize=8)
    return fig


@figure("delay_chart")
def delay_chart() -> plt.Figure:
    p = tk.Params(n=200, q=1, kappa=0.3, sigma=0.3, b1=0.5, b3=0.5)
    a = tk.twisted_spectrum(p, b1=0.0)
    b1s = np.linspace(0.05, 1.5, 40)
    taus = np.linspace(0.0, 4.0, 40)
    chart = tk.delay_stability_chart(a, b1s, taus)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    pcm = ax.pcolormesh(b1s, taus, np.asarray(chart.abscissa).T, cmap="RdBu_r",
                        vmin=-0.3, vmax=0.3, shading="auto")
    fig.colorbar(pcm, ax=ax, label="spectral abscissa")
    ax.set_xlabel("$b_1$")
    ax.set_ylabel("delay τ")
    ax.set_title("delayed feedback: blue is stable (q = 1, κ = 0.3, σ = 0.3)")
    return fig


@figure("robustness")
def robustness() -> plt.Figure:
    p = tk.Params(n=200, q=1, kappa=0.3, sigma=0.3, b1=0.5, b3=0.5)
    lam = tk.twisted_spectrum(p)
    Ds = np.logspace(-5, -1, 30)
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(8.8, 3.4))
    ax.loglog(Ds, [tk.noise_msd(lam, float(D)) for D in Ds])
    ax.set_xlabel("noise intensity D")
    ax.set_ylabel("mean-square deviation")
    ax.set_title("noise (Ornstein-Uhlenbeck)")
    q = tk.Params(n=60, q=1, kappa=0.35, sigma=0.3, b1=0.5, b3=0.5)
    row = tk.jacobian_row(q)
    b1 = np.linspace(0.0, 1.5, 60)
    for m in (1, 2, 3):
        mask = tk.control_mask("all" if m == 1 else f"every:{m}", q.n)
        ax2.plot(b1, [tk.partial_control_eigenvalues(row, mask, float(b)).real.max()
                      for b in b1], label=f"every {m}. node")
    ax2.axhline(0, color="0.5", lw=0.7)
    ax2.set_xlabel("$b_1$")
    ax2.set_ylabel("largest Re λ")
    ax2.set_title("partial control")
    ax2.legend(fontsize=8)
    fig.tight_layout()
    return fig


@figure("twisted_states")
def twisted_states() -> plt.Figure:
    n = 24
    x = np.arange(n) / n
    fig, axes = plt.subplots(1, 3, figsize=(8.8, 3.0), subplot_kw={"projection": "polar"})
    for ax, q in zip(axes, (1, 2, 3), strict=True):
        theta = 2 * np.pi * q * x
        ax.scatter(theta, np.ones(n) + 0.15 * x, c=x, cmap="viridis", s=25)
        ax.set_yticklabels([])
        ax.set_xticklabels([])
        ax.set_title(f"q = {q}: $u_k = 2\\pi q k/n$", fontsize=9)
    fig.suptitle("the phases of a q-twisted state, coloured by the node's position k/n",
                 fontsize=9)
    return fig


@figure("model")
def model() -> plt.Figure:
    p = tk.Params(n=100, q=2, kappa=0.4, sigma=math.pi / 3, b1=0.6, b3=0.5)
    prob = tk.ModelSpec("km", backend="numpy").build(p)
    rng = np.random.default_rng(0)
    v0 = 0.3 * rng.standard_normal(p.n)
    st = tk.RunSettings(t_end=40, save_every=0.5)
    sol = tk.integrate(prob, v0, st.t_eval(), st)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    pcm = ax.pcolormesh(np.arange(p.n) / p.n, sol.t, np.asarray(sol.y), cmap="RdBu_r",
                        vmin=-0.6, vmax=0.6, shading="auto")
    fig.colorbar(pcm, ax=ax, label="deviation $v_k$ from the target")
    ax.set_xlabel("position k/n")
    ax.set_ylabel("time t")
    ax.set_title("n = 100, q = 2, κ = 0.4, σ = π/3, $b_1$ = 0.6: the deviation decays")
    return fig


@figure("accuracy")
def accuracy() -> plt.Figure:
    p = tk.Params(n=50, q=1, kappa=0.3, sigma=0.3, b1=0.2, b3=0.5)
    prob = tk.ModelSpec("km", backend="numpy").build(p)
    v0 = 0.2 * np.sin(2 * np.pi * np.arange(p.n) / p.n)
    ref = tk.integrate(prob, v0, np.array([0.0, 20.0]),
                       tk.RunSettings(t_end=20, rtol=1e-12, atol=1e-14)).y[-1]
    rtols = np.logspace(-3, -10, 8)
    errs = [float(np.max(np.abs(tk.integrate(prob, v0, np.array([0.0, 20.0]),
                                             tk.RunSettings(t_end=20, rtol=float(r),
                                                            atol=float(r) * 1e-2)).y[-1]
                               - ref))) for r in rtols]
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.loglog(rtols, errs, "o-", label="error at t = 20")
    ax.loglog(rtols, rtols, "k:", label="rtol")
    ax.invert_xaxis()
    ax.set_xlabel("relative tolerance rtol")
    ax.set_ylabel("max |v − v_ref|")
    ax.set_title("DOP853: the error follows the tolerance (n = 50)")
    ax.legend(fontsize=8)
    return fig


@figure("errata_beta")
def errata_beta() -> plt.Figure:
    sig = np.linspace(-1.4, 1.4, 200)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.plot(sig, [tk.beta1sigma_half(float(s)) for s in sig], label="derived (twistkit)")
    from twistkit.theory import beta1sigma_half_published
    ax.plot(sig, [beta1sigma_half_published(float(s)) for s in sig], "--",
            label="closed form as printed")
    ax.set_xlabel("σ")
    ax.set_ylabel("$\\bar\\beta_{1\\sigma}$ at κ = 1/2")
    ax.legend(fontsize=8)
    return fig


@figure("basin")
def basin() -> plt.Figure:
    p = tk.Params(n=40, q=1, kappa=1 / 40, sigma=0.0, b1=0.0, b3=0.0)
    res = tk.run_basin(p, tk.BasinOptions(samples=120, init="uniform", seed=1, t_max=2000))
    w = np.asarray(res.winding)[np.asarray(res.settled)]
    ks = np.arange(w.min(), w.max() + 1)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.bar(ks, [np.mean(w == k) for k in ks])
    ax.set_xlabel("winding number q of the final state")
    ax.set_ylabel("fraction of samples")
    ax.set_title(f"uncontrolled 1-nearest-neighbour ring, n = 40, {res.samples} samples")
    return fig


@figure("graph")
def graph() -> plt.Figure:
    n, q, sigma = 60, 1, 0.3
    ring = tk.finite_n_eigenvalues(n, q, 0.3, sigma, 0.0)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.plot(np.sort(ring.real)[::-1], ".", label="ring, κ = 0.3")
    w = np.exp(-np.minimum(np.arange(n), n - np.arange(n)) / 6.0)
    w[0] = 0.0
    from twistkit.theory.spectrum import circulant_eigenvalues
    lam = circulant_eigenvalues(w / w.sum() * 2 * 0.3, q, sigma)
    ax.plot(np.sort(lam.real)[::-1], ".", label="exponential kernel")
    ax.axhline(0, color="0.5", lw=0.7)
    ax.set_xlabel("eigenvalue index (sorted)")
    ax.set_ylabel("Re λ without feedback")
    ax.set_title("spectra of the twisted state on two circulant graphs, n = 60")
    ax.legend(fontsize=8)
    return fig


@figure("fig3a")
def fig3a() -> plt.Figure:
    kappa = np.linspace(0.005, 0.5, 150)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    from twistkit.theory import chi1
    for q in range(1, 5):
        ax.plot(kappa, [chi1(q, q, float(k)) for k in kappa], label=f"χ1(q, q), q = {q}")
    ax.axhline(0, color="0.5", lw=0.7)
    ax.set_xlabel("κ")
    ax.set_ylabel("$b_{1q}$ at σ = 0")
    ax.set_title("the critical gains of the paper's section 3")
    ax.legend(fontsize=8)
    return fig


_STORE: dict[str, Path] = {}


def _sweep_store() -> Path:
    """A small sweep store (continuum limit, 32 modes, b1 x sigma), made once per run."""
    if "path" not in _STORE:
        import tempfile

        from twistkit.experiments.cluster import Execution

        out = Path(tempfile.mkdtemp(prefix="twistkit-docs-sweep-")) / "q1.sweep"
        tk.run_sweep(tk.Params(q=1, kappa=0.5, b3=0.5), tk.RunSettings(t_end=300),
                     {"b1": np.linspace(0.05, 0.45, 9).tolist(),
                      "sigma": [0.0, math.pi / 12, math.pi / 6, math.pi / 4, math.pi / 3]},
                     out, model=tk.ModelSpec("cl", modes=32),
                     execution=Execution(processes=False, workers=1, progress=False))
        _STORE["path"] = out
    return _STORE["path"]


@figure("sweep_map")
def sweep_map() -> plt.Figure:
    """What ``twistkit plot q1.sweep`` draws for a two-parameter sweep: a heat map of r."""
    from twistkit.viz.sweep import plot_sweep

    return plot_sweep(tk.open_sweep(_sweep_store()))


@figure("store_layout")
def store_layout() -> plt.Figure:
    """The files of the sweep store above, listed from the folder itself."""
    import json

    store = _sweep_store()
    config = json.loads((store / "sweep.json").read_text())
    points = sorted((store / "points").glob("p*.json"))
    arrays = sorted(p.name for p in (store / "dataset.zarr").iterdir() if p.is_dir())
    record = json.loads(points[0].read_text())
    rows = [
        (0, f"{store.name}/", "the store: one folder", "k"),
        (1, "sweep.json", "configuration and its SHA-256: " + ", ".join(config["config"])[:60]
         + " ...", "C0"),
        (1, "points/", f"one record per finished point ({len(points)} here), "
         "written atomically with a checksum", "C2"),
        (2, points[0].name, ", ".join(list(record)[:7]) + ", ...", "C2"),
        (2, "...", "", "C2"),
        (2, points[-1].name, "", "C2"),
        (1, "dataset.zarr/", "the assembled dataset (open_sweep): one array per observable",
         "C1"),
    ]
    ds = tk.open_sweep(store)
    labels = [f"{name}({', '.join(map(str, ds[name].dims))})" if name in ds.variables
              else name for name in arrays]
    rows += [(2, "   ".join(labels[i:i + 4]), "", "C1") for i in range(0, len(labels), 4)]
    fig, ax = plt.subplots(figsize=(8.8, 0.26 * len(rows) + 0.4))
    for i, (depth, name, note, colour) in enumerate(rows):
        y = len(rows) - i
        ax.text(0.02 + 0.05 * depth, y, name, family="monospace", fontsize=9, color=colour,
                va="center", weight="bold" if name.endswith("/") else "normal")
        if note:
            ax.text(0.30, y, note, fontsize=8, color="0.25", va="center")
        if depth:
            ax.plot([0.05 * depth - 0.015, 0.05 * depth + 0.012], [y, y], color="0.6", lw=0.7)
    ax.set_xlim(0, 1.0)
    ax.set_ylim(0.3, len(rows) + 0.7)
    ax.axis("off")
    ax.set_title(f"layout of a sweep store ({len(points)} points over b1 x sigma)", fontsize=9)
    return fig
@figure("stability_map")
def stability_map() -> plt.Figure:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "docs" / "scripts"))
    from stability_map import stability_map_figure  # docs/scripts/stability_map.py

    return stability_map_figure()


@figure("design_region")
def design_region() -> plt.Figure:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "docs" / "scripts"))
    from design_region import design_region_figure  # docs/scripts/design_region.py

    return design_region_figure()


@figure("matrix_free_scaling")
def matrix_free_scaling() -> plt.Figure:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "docs" / "scripts"))
    from matrix_free_scaling import scaling_figure  # docs/scripts/matrix_free_scaling.py

    return scaling_figure()


def main(outdir: str, names: list[str] | None = None) -> None:
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    for name, fn in FIGURES.items():
        if names and name not in names:
            continue
        fig = fn()
        fig.savefig(out / f"{name}.png", dpi=110, bbox_inches="tight")
        plt.close(fig)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:] or None)
