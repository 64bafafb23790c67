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
# # Bring your own graph
#
# twistkit runs the controlled Kuramoto model on any weighted graph given as an adjacency file
# (SciPy `.npz`, Matrix Market `.mtx`, or a NetworkX-style edge list), and measures how fast
# networks of a graph family approach their continuum limit (CL). This tutorial writes an
# adjacency file, reads it back with `tk.read_adjacency`, computes the critical gain of that
# graph, simulates on it with `ModelSpec(graph=...)`, and runs `tk.convergence_study`.
# The [guide on other graphs](../howto/own-graph.md) has the file formats and larger studies.
#
# Sizes are small (n = 400 for the user graph, n ≤ 1024 for the convergence) so that it runs
# in seconds on 2 cores.

# %%
import math

import matplotlib.pyplot as plt
import numpy as np
import scipy.io
import scipy.sparse as sp

import twistkit as tk

# %% [markdown]
# ## An adjacency file
#
# As an example graph we take the ⌊nκ⌋-nearest-neighbour ring with κ = 0.4 and delete 5 % of
# its edges at random (symmetrically), so that it is no longer circulant. Any symmetric or
# directed, non-negative weight matrix would do.

# %%
n, kappa, q, sigma = 400, 0.4, 1, 0.0
rng = np.random.default_rng(0)
p_nb = math.floor(n * kappa)
k = np.repeat(np.arange(n), p_nb)
j = (k + np.tile(np.arange(1, p_nb + 1), n)) % n
upper = sp.coo_matrix((np.ones(k.size), (k, j)), shape=(n, n))
keep = rng.random(upper.nnz) > 0.05
upper = sp.coo_matrix((upper.data[keep], (upper.row[keep], upper.col[keep])),
                      shape=(n, n))
w = (upper + upper.T).tocsr()
scipy.io.mmwrite("my_graph.mtx", w)

W = tk.read_adjacency("my_graph.mtx", n)       # validated: square, size n, finite, >= 0
degree = np.asarray(W.sum(axis=1)).ravel()
print(f"{W.shape[0]} nodes, {W.nnz // 2} edges, "
      f"degree {degree.min():.0f} … {degree.max():.0f} (the full ring: {2 * p_nb})")

# %% [markdown]
# ## The critical gain of this graph
#
# Without control the 1-twisted state is unstable for κ = 0.4 > κ_1 ≈ 0.340. On a circulant
# graph the Jacobian's spectrum is an FFT; on this one `tk.graph_critical_b1` computes it
# densely (n ≤ 1024), after deflating the neutral direction of the rotation symmetry.

# %%
coupling = tk.make_graph("adjacency", n, kappa, adjacency="my_graph.mtx")
b1c_graph, _ = tk.graph_critical_b1(coupling, q, sigma)
b1c_ring, _ = tk.finite_n_critical_b1(n, q, kappa, sigma)
b1c_cl, _ = tk.critical_b1(q, kappa, sigma)
print(f"critical gain: this graph {b1c_graph:.5f}, full ring (n = {n}) {b1c_ring:.5f}, "
      f"CL {b1c_cl:.5f}")

# %% [markdown]
# ## Simulating on the graph
#
# `ModelSpec(graph=GraphSpec("adjacency", adjacency=PATH))` runs the network on the file's
# graph (the CLI: `twistkit simulate --adjacency my_graph.mtx --n 400`). On a non-circulant
# graph the twisted state is not an exact solution; the run reports the residual of the
# target orbit, and the controlled state settles near the target at a distance of that order.

# %%
spec = tk.ModelSpec(graph=tk.GraphSpec("adjacency", adjacency="my_graph.mtx"))
settings = tk.RunSettings(t_end=300, seed=0, save_every=1.0)
fig, ax = plt.subplots(figsize=(6, 3.2))
for b1 in (0.5 * b1c_graph, 1.5 * b1c_graph):
    params = tk.Params(n=n, q=q, kappa=kappa, sigma=sigma, b1=b1, b3=0.5)
    res = tk.simulate(params, settings, spec)
    s = res.summary()
    dev = np.abs(np.angle(np.exp(1j * res.v))).max(axis=1)
    ax.semilogy(res.t, dev, label=f"b1 = {b1:.3f}")
    print(f"b1 = {b1:.4f}: max deviation {s['max_deviation']:.3e}, "
          f"amplitude r = {s['r']:.4f}, target residual {s['target_residual']:.3e}")
ax.set_xlabel("t")
ax.set_ylabel("max_k |u_k - target_k| (mod 2π)")
ax.legend()
plt.show()

# %% [markdown]
# ## Convergence to the continuum limit
#
# For a graph *family* (ring, complete, W-random, sparse W-random) `tk.convergence_study`
# integrates networks of growing n and the CL from the same smooth initial profile, and
# measures max over t in [0, T] of the L2 distance between the step function of the network
# and the CL solution (Theorem Theorem 2b of the paper), with the fitted rate.

# %%
base = tk.Params(q=1, kappa=0.4, sigma=math.pi / 6, b1=0.3, b3=0.5)
ring = tk.convergence_study(base, "ring", tk.ConvergenceOptions(
    tk.StudyNetworks(ns=[64, 128, 256, 512, 1024]), tk.StudyRuns(t_end=20)))
for m, e in zip(ring.n, ring.error, strict=True):
    print(f"ring n = {m:5d}: max_t ||u_n - u||_L2 = {e:.3e}")
print(f"fitted rate: error ~ n^-{ring.rate:.2f}")
tk.plot_convergence(ring)
plt.show()

# %% [markdown]
# On sparse W-random graphs (edge probability scaled by n^-γ, weight n^γ) the distance falls
# much more slowly, because the random fluctuations of the coupling sums dominate; averaged
# here over two random graphs per n (the guide measures rate 0.32 with three seeds and
# n up to 4096, against about 1 on the ring):

# %%
sparse = tk.convergence_study(base, "sparse-random", tk.ConvergenceOptions(
    tk.StudyNetworks(ns=[128, 256, 512, 1024], seeds=2, sparsity=0.3),
    tk.StudyRuns(t_end=20)))
for m, e, sd in zip(sparse.n, sparse.error, sparse.error_std, strict=True):
    print(f"sparse-random n = {m:5d}: {e:.3e} ± {sd:.1e}")
print(f"fitted rate: error ~ n^-{sparse.rate:.2f}")
tk.plot_convergence(sparse)
plt.show()
