# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Bifurcation analysis of one paper case
#
# Below the critical gain b1c the controlled twisted state loses stability and a family of
# *oscillating* twisted states (a Hopf bifurcation, σ ≠ 0) of amplitude r grows from it. This
# tutorial computes that family for the case q = 1, κ = 1/2 (the complete graph), σ = π/3,
# b3 = 0.5 (the paper's Fig. 6b4 set-up) in independent ways and puts them on one plot:
#
# 1. the **centre-manifold prediction** r = sqrt((b1c - b1)/β) of section 4 (eq. (29) of the paper);
# 2. a **Dask sweep** of simulations run to a steady state, `tk.bifurcation_diagram`, for the
#    continuum limit (CL) and for a network;
# 3. the branch traced by **numerical continuation** (`tk.continuation`),
#    stable and unstable parts alike, with its Hopf point located exactly.
#
# Sizes are small so that it runs in seconds: the CL on 32 modes and a network of n = 200
# (the paper: n = 1000).

# %%
import math

import matplotlib.pyplot as plt
import numpy as np

import twistkit as tk

q, kappa, sigma, b3 = 1, 0.5, math.pi / 3, 0.5
curves = {}      # every method adds its (b1, r) here; the last cell plots them together

# %% [markdown]
# ## 1. The centre-manifold prediction
#
# `tk.coefficients` evaluates the coefficients of the reduced
# equation on the centre manifold: the critical gain b1q (eq. (14) of the paper), the first Lyapunov
# coefficient β (eq. (22) of the paper, with the b̄1σ of eq. (23) of the paper) and the kind of
# bifurcation. `analyse` collects them with the Hopf period.

# %%
nf = tk.coefficients(q, kappa, sigma, b3)
info = tk.analyse(q, kappa, sigma, b3)
print(f"b1c = b1q = {nf.b1q:.6f} (mode {info['critical_mode']}), "
      f"bifurcation: {nf.bifurcation}, supercritical: {nf.supercritical}")
print(f"beta = {nf.beta:.5f}, Hopf period 2π/ν_q = {info['hopf_period']:.3f}")
b1_fine = np.linspace(0.12, 0.27, 301)
curves[f"centre manifold (β = {nf.beta:.4f})"] = (
    b1_fine, tk.predicted_r(b1_fine, q, kappa, sigma, b3))

# %% [markdown]
# ## 2. A Dask sweep of steady states
#
# `tk.bifurcation_diagram` runs one steady-state simulation per value of b1 on Dask (here an
# embedded local cluster of threads, `Execution(processes=False)`; on a cluster pass
# `Execution(scheduler=...)`, see [sweeps and clusters](../howto/cluster-sweep.md)), in a resumable store,
# and returns the dataset with the theory in its attributes. First the CL on 32 Fourier
# modes, then the network on the complete graph with n = 200 oscillators (whose critical gain
# equals the CL's at κ = 1/2, see the [complete-graph tutorial](complete_graph.md)).

# %%
ex = tk.Execution(processes=False, workers=2, progress=False)
cl = tk.bifurcation_diagram(tk.Params(n=64, q=q, kappa=kappa, sigma=sigma, b3=b3),
                            [0.15, 0.17, 0.19, 0.21, 0.225, 0.235, 0.24, 0.245,
                             0.255, 0.27],
                            tk.RunSettings(t_end=200),
                            model=tk.ModelSpec("cl", modes=32), execution=ex)
ds = cl.dataset
print(f"CL sweep: {cl.stats['points']} points, {cl.stats['converged']} converged")
for b1, r, conv, osc in zip(ds["b1"].values, ds["r"].values, ds["converged"].values,
                            ds["oscillating"].values, strict=True):
    print(f"  b1 = {b1:.3f}: r = {r:.5f}  converged {bool(conv)}  "
          f"oscillating {bool(osc)}")
curves["CL sweep (32 modes)"] = (ds["b1"].values, ds["r"].values)

# %%
km = tk.bifurcation_diagram(tk.Params(n=200, q=q, kappa=kappa, sigma=sigma, b3=b3),
                            "0.16:0.24:5", tk.RunSettings(t_end=300), execution=ex)
dk = km.dataset
print(f"network sweep (n = 200): {km.stats['converged']} of {km.stats['points']} "
      f"converged, finite-n b1c = {dk.attrs['theory_b1c_n']:.6f}")
curves["network sweep (n = 200)"] = (dk["b1"].values, dk["r"].values)

# %% [markdown]
# Near b1c the normal form predicts μ/r² → β with μ = b1c - b1 (the error is O(μ)). The swept
# points closest to b1c, and their linear extrapolation to μ = 0, measure β:

# %%
mus, ratios = [], []
for b1, r in zip(ds["b1"].values, ds["r"].values, strict=True):
    mu = nf.b1q - b1
    if 0 < mu <= 0.03 and r > 1e-3:
        mus.append(mu)
        ratios.append(mu / r**2)
        print(f"μ = {mu:.3f}: μ/r² = {mu / r**2:.4f}")
slope, intercept = np.polyfit(mus[-2:], ratios[-2:], 1)
print(f"extrapolated to μ = 0: {intercept:.4f}   (centre manifold: β = {nf.beta:.4f})")

# %% [markdown]
# ## 3. Numerical continuation
#
# `tk.continuation(problem, tk.PseudoArclength(), tk.ContinuationOptions(...))` follows the twisted
# state from b1 = 0.3 down to 0.12 with its exact spectrum, locates its first instability (a
# Hopf point: σ ≠ 0), switches onto the bifurcating branch of rotating waves V(x - c t) (the
# speed c is an extra unknown, fixed by a phase condition) and follows it, reporting
# stability, the speed and the period. `tk.EventOptions(at=...)` solves the branch exactly at
# user values of b1 (AUTO's UZR points). Here on the CL with 32 modes, the resolution of the
# sweep above, so the two are comparable.

# %%
prob = tk.ModelSpec("cl", modes=32, backend="numpy").build(
    tk.Params(q=q, kappa=kappa, sigma=sigma, b1=0.3, b3=b3))
opts = tk.ContinuationOptions(start=0.3, stop=0.12,
                              events=tk.EventOptions(at=(0.17, 0.21, 0.235)))
res = tk.continuation(prob, tk.PseudoArclength(), opts)
for ev in res.events:
    print(f"{ev.kind} at b1 = {ev.value:.6f} (mode {ev.mode}) on branch {ev.branch}")
wave = res.branches[1]
print(f"branch 1: {wave.kind}, {len(wave.values)} points, stable everywhere: "
      f"{bool(wave.stable.all())}")
for pt in res.points:
    if pt.branch == 1:
        simulated = float(ds["r"].sel(b1=pt.value, method="nearest"))
        print(f"  b1 = {pt.value}: r = {pt.r:.5f} (sweep {simulated:.5f}), period "
              f"{pt.period:.3f} (Hopf period {info['hopf_period']:.3f})")
curves["continuation (CL, 32 modes)"] = (wave.values, wave.r)

# %% [markdown]
# The continued branch agrees with the steady states of the sweep at the same resolution to
# the sweep's stationarity tolerance, and near b1c with the centre-manifold curve; the period
# of the oscillating state tends to the Hopf period 2π/ν_q as b1 → b1c.

# %% [markdown]
# ## All on one plot
#
# Left: the amplitude against b1. Far below b1c the simulated amplitudes fall below the
# leading-order prediction (the higher-order terms of the normal form, as the paper notes for
# Fig. 5b4), so their closeness to the dashed curve there is a coincidence. Right: the test
# that decides, μ/r² against μ = b1c - b1, which tends to β as μ → 0.

# %%
# Every entry of `curves` is drawn: a section inserted above (continuation) adds its
# branch to `curves` and appears here without further changes.
fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 3.8), width_ratios=[1.6, 1])
styles = {"centre manifold": "k-", "CL sweep": "o",
          "network sweep": "s"}
for label, (b1, r) in curves.items():
    style = next((s for k, s in styles.items() if label.startswith(k)), "^")
    ax.plot(b1, r, style, label=label, ms=5, mfc="none" if style == "s" else None)
ax.axvline(nf.b1q, color="0.6", lw=0.8, ls=":")
ax.set_xlabel("b1")
ax.set_ylabel("amplitude r")
ax.set_title("q = 1, κ = 1/2, σ = π/3, b3 = 0.5")
ax.legend(fontsize=8)
ax2.plot(mus, ratios, "o", label="CL sweep: μ/r²")
mu_line = np.linspace(0, max(mus), 20)
ax2.plot(mu_line, intercept + slope * mu_line, "C0:", lw=1,
         label="linear extrapolation")
ax2.axhline(nf.beta, color="k", label=f"centre manifold β = {nf.beta:.4f}")
ax2.set_xlabel("μ = b1c - b1")
ax2.set_ylabel("μ / r²")
ax2.set_xlim(left=0)
ax2.legend(fontsize=8, loc="center right")
fig.tight_layout()
plt.show()

b1c = tk.critical_b1(q, kappa, sigma)[0]
print(f"the CL critical gain from the spectrum: {b1c:.6f}")
