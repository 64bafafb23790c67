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
# # Basins of twisted states
#
# Without control the Kuramoto model on a nearest-neighbour ring is multistable: many q-twisted
# states are stable at once, and which one a random initial state reaches is a matter of
# chance (Wiley, Strogatz and Girvan 2006). With the feedback of the paper the target twisted
# state becomes the only attractor above the critical gain. This tutorial measures both with
# `twistkit.experiments.basin` (the `twistkit basin` command) and plots them with
# `twistkit.viz.basin`. See the [basins guide](../howto/basin.md) for the classifier and the
# larger runs.
#
# To stay well under a minute on 2 cores it uses n = 100 and a few hundred samples (the
# guide: 2000 samples at n = 50 … 400).

# %%
import matplotlib.pyplot as plt
import numpy as np

import twistkit as tk

# %% [markdown]
# ## Uncontrolled multistability on the 1-nearest-neighbour ring
#
# `kappa = 1/n` gives one neighbour on each side; b1 = b3 = 0 is the uncontrolled model (the
# target q only fixes the frame). Each sample starts from independent uniform phases and is
# integrated until it is classified by its winding number and kind (twisted, modulated,
# oscillating).

# %%
n = 100
p0 = tk.Params(n=n, q=1, kappa=1 / n, sigma=0.0, b1=0.0, b3=0.0)
free = tk.run_basin(p0, tk.BasinOptions(samples=600, init="uniform", seed=0), workers=2)
print(f"{free.samples} samples, {free.unclassified} unclassified")
for row in free.fractions():
    lo, hi = row["ci"]
    print(f"winding {row['winding']:+d} ({row['kind']}): {row['count']:4d}  "
          f"fraction {row['fraction']:.3f}  Wilson 95 % [{lo:.3f}, {hi:.3f}]")
tk.plot_winding_distribution(free)
plt.show()

# %% [markdown]
# Every sample ends on a twisted state, and the winding numbers spread symmetrically about 0.
# Their variance grows linearly with n (the guide measures 0.031 n); at n = 100 a discrete
# Gaussian with the measured variance roughly describes the fractions (600 samples):

# %%
w = free.winding[free.settled]
var = float(np.var(w))
ks = np.arange(-4, 5)
gauss = np.exp(-ks**2 / (2 * var))
gauss /= np.exp(-np.arange(-50, 51) ** 2 / (2 * var)).sum()
print(f"variance of the winding number: {var:.3f}")
for k, g in zip(ks, gauss, strict=True):
    print(f"w = {k:+d}: measured {np.mean(w == k):.3f}, discrete Gaussian {g:.3f}")

# %% [markdown]
# ## The target's basin under feedback
#
# Now a ring with κ = 0.4 and the 2-twisted target, σ = 0, b3 = 0.5. The linear feedback
# stabilises the target for b1 > b1q = χ1(q, q) cos σ (eq. (14) of the paper, here the critical
# gain). We sample the target's basin on either side of b1q from uniform random phases, i.e.
# far from the target.

# %%
q, kappa, sigma = 2, 0.4, 0.0
b1q = tk.b1q(q, kappa, sigma)
print(f"b1q = {b1q:.6f}, critical gain b1c = {tk.critical_b1(q, kappa, sigma)[0]:.6f}")
ratios = np.array([0.5, 0.8, 0.95, 1.05, 1.2, 1.5, 2.0])
opts = tk.BasinOptions(samples=60, init="uniform", seed=1, t_max=5000)
frac, lo, hi = [], [], []
for ratio in ratios:
    p = tk.Params(n=n, q=q, kappa=kappa, sigma=sigma, b1=ratio * b1q, b3=0.5)
    res = tk.run_basin(p, opts, workers=2)
    t = res.target()
    frac.append(t["fraction"])
    lo.append(t["ci"][0])
    hi.append(t["ci"][1])
    kinds = ", ".join(f"{r['count']} {r['kind']} w={r['winding']}"
                      for r in res.fractions())
    print(f"b1 = {ratio:4.2f} b1q: target {t['count']}/{res.samples}; all: {kinds}; "
          f"{res.unclassified} unclassified")
fig, ax = plt.subplots(figsize=(6, 3.4))
ax.plot(ratios, frac, "o-")
ax.fill_between(ratios, lo, hi, alpha=0.25, label="Wilson 95 %")
ax.axvline(1.0, color="k", lw=0.8, ls="--", label="b1 = b1q")
ax.set_xlabel("b1 / b1q")
ax.set_ylabel("fraction reaching the target")
ax.set_title(f"n = {n}, q = 2, κ = 0.4, σ = 0, b3 = 0.5, "
             f"{opts.samples} samples per point")
ax.legend()
plt.show()

# %% [markdown]
# Below b1q every sample has the target's winding number 2 but settles on the *modulated*
# state of the pitchfork branch (σ = 0); above b1q every sample reaches the target itself.
# The feedback does not shrink the other twisted states' basins gradually: their winding
# numbers disappear altogether, and the target's basin jumps from empty to the whole sampled
# set at the bifurcation.
