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
# # Following branches by continuation
#
# Numerical continuation traces a family of states as a parameter changes, stable and
# unstable alike, and locates where stability changes. This tutorial follows the 1-twisted
# state on the complete graph (κ = 1/2) with phase lag σ = π/3 as the gain b1 falls, finds its
# Hopf point and follows the oscillating twisted states born there. It works on the
# continuum limit with 32 Fourier modes, so that it runs in seconds.

# %%
import math

import matplotlib.pyplot as plt
import numpy as np

import twistkit as tk

q, kappa, sigma, b3 = 1, 0.5, math.pi / 3, 0.5
prob = tk.ModelSpec("cl", modes=32, backend="numpy").build(
    tk.Params(q=q, kappa=kappa, sigma=sigma, b1=0.3, b3=b3))

# %% [markdown]
# ## Run the continuation
#
# `tk.continuation(problem, algorithm, options)` takes the problem, the algorithm
# (pseudo-arclength) and the options: where to start and stop in b1, and the values of b1 at
# which to report points exactly (`EventOptions(at=...)`).

# %%
opts = tk.ContinuationOptions(start=0.3, stop=0.12,
                              events=tk.EventOptions(at=(0.17, 0.21, 0.235)))
res = tk.continuation(prob, tk.PseudoArclength(), opts)
for ev in res.events:
    print(f"{ev.kind} at b1 = {ev.value:.6f} (mode {ev.mode}) on branch {ev.branch}")
for i, br in enumerate(res.branches):
    print(f"branch {i}: {br.kind}, {len(br.values)} points")

# %% [markdown]
# The twisted state (branch 0) is stable above the Hopf point and unstable below it; the
# oscillating branch (branch 1) starts at the Hopf point. Its period tends to the Hopf
# period \(2\pi/\nu_q\) at onset:

# %%
info = tk.analyse(q, kappa, sigma, b3)
for pt in res.points:
    if pt.branch == 1:
        print(f"b1 = {pt.value}: r = {pt.r:.5f}, period {pt.period:.3f}")
print(f"Hopf period 2π/ν_q = {info['hopf_period']:.3f}")

# %% [markdown]
# ## Compare with the centre-manifold prediction
#
# Near the bifurcation the amplitude follows \(r = \sqrt{(b_{1q} - b_1)/\beta}\).

# %%
nf = tk.coefficients(q, kappa, sigma, b3)
fig, ax = plt.subplots(figsize=(6.4, 3.8))
tk.plot_branches(res, ax=ax)
b1 = np.linspace(0.12, nf.b1q, 200)
ax.plot(b1, tk.predicted_r(b1, q, kappa, sigma, b3), "k:", label="centre manifold")
ax.legend(fontsize=7)
plt.show()

# %% [markdown]
# The [bifurcation-diagram guide](../howto/bifurcation-diagram.md) does the same from the
# command line and overlays a sweep of simulations.
