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
# # Stabilise a 2-twisted state with a delayed, noisy actuator on every other node
#
# The actuator of this tutorial reaches only every other oscillator, acts up to $\tau = 2$
# time units late and is disturbed by white noise of intensity $D = 10^{-4}$. We ask
# `twistkit.design` for the smallest gains $(b_1, b_3)$ under which the 2-twisted state of a
# ring of $n = 40$ oscillators ($\kappa = 0.15$) decays at a rate of at least
# $\alpha = 0.05$, stays stable for every delay up to 2, and keeps its stationary rms
# deviation below $0.025$; then we check the certificate by simulation. The
# [design guide](../howto/design.md) explains the method and the command line.

# %%
import matplotlib.pyplot as plt
import numpy as np

import twistkit as tk
from twistkit.design import (
    DesignProblem,
    NoiseBound,
    Requirements,
    TwistedLinear,
    VerifyOptions,
    design,
    verify_design,
)
from twistkit.viz.design import plot_design

prob = DesignProblem(tk.Params(n=40, q=2, kappa=0.15))

# %% [markdown]
# ## The exact linear theory on every other node
#
# At the twisted state the cubic gain drops out of the linearisation, so everything the
# requirements ask for is a function of $b_1$. With feedback on every other node the
# Jacobian $A - b_1 \operatorname{diag}(1, 0, 1, 0, \dots)$ is block-circulant with
# $2 \times 2$ blocks: `TwistedLinear` evaluates its decay rate, its critical delay and the
# stationary noise variance exactly.

# %%
lin = TwistedLinear(prob.params, controlled="every:2")
b1s = np.linspace(0.05, 1.5, 60)
rate = np.array([-lin.abscissa(b) for b in b1s])
tau_c = np.array([lin.critical_delay(b) for b in b1s])
rms = np.array([np.sqrt(lin.msd(b, 1e-4)) for b in b1s])

fig, axes = plt.subplots(1, 3, figsize=(10, 3))
axes[0].plot(b1s, rate)
axes[0].axhline(0.05, color="k", ls=":")
axes[0].set_title("slowest decay rate")
axes[1].plot(b1s, tau_c)
axes[1].axhline(2.0, color="k", ls=":")
axes[1].set_ylim(0, 15)
axes[1].set_title("critical delay")
axes[2].plot(b1s, rms)
axes[2].axhline(0.025, color="k", ls=":")
axes[2].set_title("predicted rms at D = 1e-4")
for ax in axes:
    ax.set_xlabel("b1")
fig.tight_layout()

# %% [markdown]
# The decay rate saturates: with half the nodes free, large gains pin the controlled nodes
# and the free ones decay at the rate of their own sub-Jacobian. The critical delay falls
# like $1/b_1$, so the delay requirement is an upper bound on the gain; the margin and the
# noise are lower bounds.

# %% [markdown]
# ## The design
#
# `design` solves each boundary by root-finding on these formulas, intersects the admitted
# intervals and returns the least gain, with a certificate and the number of model
# evaluations it needed.

# %%
req = Requirements(controlled="every:2", margin=0.05, delay_max=2.0,
                   noise=NoiseBound(1e-4, 0.025))
res = design(prob, req)
print(f"b1 = {res.b1:.6f}, b3 = {res.b3}, state {res.state}")
for r in res.requirements:
    print(f"  {r.name:>10}: value {r.value:.6g}, bound {r.bound:g}, slack {r.slack:.3g}")
print("certificate:", res.certificate)
print("evaluations:", res.evaluations)

# %%
plot_design(res)

# %% [markdown]
# The noise requirement is the one that binds: the predicted rms equals $0.025$ at the
# optimum, while the margin and the delay have slack. Asking for a longer delay tolerance
# than the gain allows makes the request infeasible, and the result says why:

# %%
bad = design(prob, Requirements(controlled="every:2", margin=0.05, delay_max=12.0,
                                noise=NoiseBound(1e-4, 0.025)))
print(bad.feasible, bad.conflicts)

# %% [markdown]
# ## Checking the certificate by simulation
#
# `verify_design` measures the slowest decay rate near the twisted state, the decay with
# the largest delay allowed, and the stationary rms deviation under the noise (here over
# two seeds; the command's `--verify` uses four).

# %%
check = verify_design(prob, req, res, VerifyOptions(seeds=2))
for name in ("decay_rate", "delayed_decay_rate", "rms"):
    c = check[name]
    print(f"{name}: measured {c['measured']:.5g}, predicted {c.get('predicted')}, ok {c['ok']}")
