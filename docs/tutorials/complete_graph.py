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
# # Stabilising a twisted state on the complete graph
#
# On the complete graph (κ = 1/2) every q-twisted state of the uncontrolled Kuramoto model is
# unstable: the phases drift to synchrony. The linear feedback of gain b1 (and the cubic one
# of gain b3) of the paper stabilises it once b1 exceeds a critical gain b1c. This tutorial
# computes the spectrum of the twisted state, the critical gain, checks it by simulation, and
# compares the continuum limit with the finite-n network.
#
# To run in a few seconds on 2 cores it uses n = 200 oscillators and t = 300 (the paper:
# n = 1000, t = 1000); the conclusions do not depend on it.

# %%
import math

import matplotlib.pyplot as plt
import numpy as np

import twistkit as tk

q, kappa, sigma = 1, 0.5, 0.0   # the 1-twisted state, complete graph, no phase lag

# %% [markdown]
# ## The spectrum of the twisted state
#
# In the continuum limit (CL) the linearisation about the twisted state is diagonal in Fourier
# modes exp(2πilx); `tk.cl_eigenvalues` gives the eigenvalue of mode l (section 3 of the
# paper). Without control (b1 = 0) the mode l = q has a positive real part: the state is
# unstable. The feedback shifts every eigenvalue but that of the constant mode by -b1.

# %%
l = np.arange(0, 11)
fig, ax = plt.subplots(figsize=(6, 3.2))
for b1, marker in [(0.0, "o"), (0.3, "s"), (0.6, "^")]:
    lam = tk.cl_eigenvalues(l, q, kappa, sigma, b1)
    ax.plot(l, lam.real, marker, label=f"b1 = {b1}")
ax.axhline(0, color="k", lw=0.8)
ax.set_xlabel("Fourier mode l")
ax.set_ylabel("Re λ_l")
ax.set_title("CL spectrum of the 1-twisted state, κ = 1/2, σ = 0")
ax.legend()
plt.show()

# %% [markdown]
# ## The critical gain
#
# The twisted state is linearly stable iff b1 > b1c = sup_l χ1(l, q) cos σ (eq. (12) of the paper).
# `tk.critical_b1` returns b1c and the mode that attains it.

# %%
b1c, mode = tk.critical_b1(q, kappa, sigma)
print(f"CL critical gain b1c = {b1c:.6f}, attained at mode l = {mode}")
for b1 in (0.4, 0.6):
    print(f"b1 = {b1}: linearly stable in the CL? {tk.is_stable(q, kappa, sigma, b1)}")

# %% [markdown]
# ## A simulation on either side of b1c
#
# `tk.simulate` integrates the network from the paper's random initial condition (a small
# perturbation of the twisted state drawn from `seed`). Below b1c the deviation from the
# target grows; above it decays to the integration tolerance.

# %%
n = 200
settings = tk.RunSettings(t_end=300, seed=0, save_every=1.0)
fig, ax = plt.subplots(figsize=(6, 3.2))
for b1 in (0.4, 0.6):
    p = tk.Params(n=n, q=q, kappa=kappa, sigma=sigma, b1=b1, b3=0.5)
    res = tk.simulate(p, settings)
    dev = np.abs(np.angle(np.exp(1j * res.v))).max(axis=1)   # distance mod 2π
    ax.semilogy(res.t, dev, label=f"b1 = {b1}")
    summary = res.summary()
    print(f"b1 = {b1}: status {res.solution.status.name}, "
          f"final max |u - target| = {dev[-1]:.2e}, amplitude r = {summary['r']:.4f}")
ax.set_xlabel("t")
ax.set_ylabel("max_k |u_k - target_k| (mod 2π)")
ax.set_title(f"n = {n}, q = 1, κ = 1/2, σ = 0, b3 = 0.5")
ax.legend()
plt.show()

# %% [markdown]
# Below b1c the cubic feedback (b3 = 0.5) keeps the deviation bounded: the network settles on
# a state near the target, the pitchfork branch of section 4 (σ = 0), whose amplitude r is the
# leading term of eq. (27) of the paper. Above b1c the target itself is reached, to the integration
# tolerance. The centre-manifold reduction (`twistkit.theory.analyse`) predicts r below b1c:

# %%
pred = tk.analyse(q, kappa, sigma, 0.5, b1=0.4, n=n)
print(f"bifurcation: {pred['bifurcation']}, supercritical: {pred['supercritical']}")
print(f"predicted r at b1 = 0.4: {pred['predicted_r']:.4f} (simulated above)")

# %% [markdown]
#
# ## The finite-n correction
#
# For n oscillators the Jacobian at the twisted state is circulant, so its spectrum is exact by
# FFT (`tk.finite_n_eigenvalues`) and the finite-n critical gain is
# `tk.finite_n_critical_b1`. On the complete graph it equals the CL value for every n
# (to rounding): the eigenvalue of mode q is (1/2 - 1/n) + 1/n, the 1/n of the missing
# self-coupling cancelling exactly. On a ⌊nκ⌋-nearest-neighbour ring with κ < 1/2 (here the
# paper's q = 2, κ = 0.4, σ = π/3) the finite-n gain differs from the CL one by O(1/n):

# %%
ns = np.array([20, 50, 100, 200, 500, 1000, 2000, 5000])
complete = [tk.finite_n_critical_b1(int(m), q, kappa, sigma, graph="complete")[0] - b1c
            for m in ns]
ring_case = (2, 0.4, math.pi / 3)
b1c_ring = tk.critical_b1(*ring_case)[0]
ring = np.array([tk.finite_n_critical_b1(int(m), *ring_case)[0] - b1c_ring for m in ns])
print(f"ring q = 2, κ = 0.4, σ = π/3: CL b1c = {b1c_ring:.6f}")
for m, c, r in zip(ns, complete, ring, strict=True):
    print(f"n = {m:5d}: complete b1c(n) - b1c = {c:+.1e}   ring b1c(n) - b1c = {r:+.3e}"
          f"   n (b1c(n) - b1c) = {m * r:+.4f}")
fig, ax = plt.subplots(figsize=(6, 3.2))
ax.loglog(ns, np.abs(ring), "o-", label="ring κ = 0.4: |b1c(n) - b1c|")
ax.loglog(ns, np.abs(ring[0]) * ns[0] / ns, "k--", lw=0.8, label="∝ 1/n")
ax.set_xlabel("n")
ax.legend()
ax.set_title("finite-n critical gain against the CL")
plt.show()
