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
# # Robustness of the control: noise, frequency spread, delay, partial control
#
# The paper's oscillators are identical and noiseless, every node is controlled, and the
# feedback acts instantly. This tutorial relaxes each assumption in turn for one controlled
# twisted state, and compares a simulation with the linear prediction of
# `twistkit.theory.robustness` (see [robustness](../explanation/robustness.md) for the formulas).
#
# The case is q = 1 on a κ = 0.3 ring with σ = 0.3, b1 = 0.5 and b3 = 0.5. It uses n = 200
# oscillators so that it runs in seconds on 2 cores; the acceptance runs in the test suite
# use n = 1000.

# %%
import matplotlib.pyplot as plt
import numpy as np

import twistkit as tk

p = tk.Params(n=200, q=1, kappa=0.3, sigma=0.3, b1=0.5, b3=0.5)
prob = tk.KuramotoProblem(p)
lam = tk.twisted_spectrum(p)   # the exact spectrum (circulant Jacobian)
print(f"largest real part of the spectrum: {lam.real.max():.4f} (stable)")

# %% [markdown]
# ## 1. Noise
#
# With additive white noise sqrt(2D) dW on every oscillator, the linearisation is an
# Ornstein-Uhlenbeck process. Its stationary mean-square deviation, (D/n) Σ 1/(-Re λ_m), is
# exact for this circulant (hence normal) Jacobian. `solve_sde` integrates the nonlinear
# model with Rößler's SRA1 scheme, which has strong order 1.5 for additive noise. The
# simulated mean square deviation is averaged over the second half of the run.

# %%
Ds = [1e-4, 1e-3, 1e-2]
sim_msd, pred_msd = [], []
for D in Ds:
    sde = tk.SDEOptions(t_end=200.0, dt=0.02, D=D, seed=1, save_every=0.5)
    sol = tk.solve_sde(prob, np.zeros(p.n), sde)
    sim_msd.append(tk.rms_deviation(sol.t, sol.y) ** 2)
    pred_msd.append(tk.noise_msd(lam, D))
    print(f"D = {D:g}: simulated msd {sim_msd[-1]:.3e}, "
          f"OU prediction {pred_msd[-1]:.3e} "
          f"({100 * (sim_msd[-1] / pred_msd[-1] - 1):+.1f} %)")

# %% [markdown]
# ## 2. Heterogeneous natural frequencies
#
# With ω_k = ω + δω_k, the target keeps the rotation speed of the base ω. The controlled
# state settles at the linear response v* = -J⁻¹ δω, computed by FFT because J is
# circulant. It holds for small spreads; the larger spreads show where it stops.

# %%
spreads = [0.005, 0.02, 0.08, 0.2]
sim_rms, pred_rms = [], []
st = tk.RunSettings(t_end=100, save_every=1)
for g in spreads:
    dw = tk.frequency_offsets(p.n, g, "gaussian", seed=3)
    sol = tk.integrate(tk.FunctionProblem(lambda t, v, dw=dw: prob.rhs(t, v) + dw, p.n),
                       np.zeros(p.n), st.t_eval(), st)
    sim_rms.append(float(np.sqrt(np.mean(sol.y[-1] ** 2))))
    pred_rms.append(tk.response_rms(lam, dw))
    print(f"spread {g:g}: simulated rms {sim_rms[-1]:.4e}, linear response "
          f"{pred_rms[-1]:.4e} ({100 * (sim_rms[-1] / pred_rms[-1] - 1):+.2f} %)")

# %% [markdown]
# ## 3. Delayed feedback
#
# When the controller sees the phases τ late, each mode's characteristic equation
# λ = a_l - b1 e^{-λτ} is solved exactly by the Lambert W function. The critical delay τ_c is
# the first delay at which a root crosses the imaginary axis. The stability chart in the
# (b1, τ) plane comes from the same roots. Two simulations (with `solve_dde`, from a small
# perturbation) sit on either side of τ_c.

# %%
a = tk.twisted_spectrum(p, b1=0.0)          # the spectrum without feedback
th = tk.critical_delay(a, p.b1)
print(f"tau_c = {th.tau_c:.4f}, crossing frequency {th.omega_c:.4f} (mode {th.mode})")
v0 = 1e-3 * np.random.default_rng(0).standard_normal(p.n)
for tau in (0.8 * th.tau_c, 1.2 * th.tau_c):
    sol = tk.solve_dde(prob, v0, tk.DDEOptions(tau=tau, t_end=150.0, save_every=1.0))
    print(f"tau = {tau:.3f}: max deviation {np.max(np.abs(sol.y[-1])):.2e} at t = "
          f"{sol.t[-1]:g} (predicted {'stable' if tau < th.tau_c else 'unstable'})")
b1s = np.linspace(0.05, 1.0, 40)
taus = np.linspace(0.01, 4.0, 60)
chart = tk.delay_stability_chart(a, b1s, taus)

# %% [markdown]
# ## 4. Partial (pinning) control
#
# When only every m-th node is controlled, the Jacobian is block-circulant: one m × m
# eigenproblem per wavenumber. The critical gain grows with m, and beyond some m no gain
# stabilises at all (`stabilisable` is false). In the limit b1 → ∞ the controlled nodes are
# pinned, and the others must then be stable on their own.
#
# The state above is stable even without control, so this section uses one that is not:
# n = 60, q = 1, κ = 0.35, σ = 0.3, where every node needs b1 > 0.031.

# %%
p = tk.Params(n=60, q=1, kappa=0.35, sigma=0.3, b1=0.5, b3=0.5)
row = tk.jacobian_row(p)
rows = []
for m in (1, 2, 3, 4, 5, 6):
    mask = tk.control_mask("all" if m == 1 else f"every:{m}", p.n)
    res = tk.partial_control(row, mask)
    rows.append((m, res.critical_b1, res.stabilisable))
    print(f"every {m}. node: critical b1 = {res.critical_b1:.4f}, stabilisable "
          f"{res.stabilisable} ({res.method})")
m, b1c_m, _ = rows[1]
mask = tk.control_mask("every:2", p.n)
for factor in (0.8, 1.25):
    b1 = factor * b1c_m
    rate = float(tk.partial_control_eigenvalues(row, mask, b1).real.max())
    base = tk.KuramotoProblem(p.replace(b1=0.0))
    problem = tk.FunctionProblem(
        lambda t, v, b1=b1, base=base: (base.rhs(t, v) - b1 * mask * v
                                        - p.b3 * mask * v**3),
        p.n)
    st = tk.RunSettings(t_end=600, save_every=300, rtol=1e-8, atol=1e-16)
    w0 = 1e-8 * np.random.default_rng(1).standard_normal(p.n)
    sol = tk.integrate(problem, w0, st.t_eval(), st)
    measured = np.log(np.linalg.norm(sol.y[2]) / np.linalg.norm(sol.y[1])) / 300
    print(f"b1 = {factor} x critical: growth rate {measured:+.5f}, "
          f"predicted {rate:+.5f}")

# %% [markdown]
# ## On one figure

# %%
fig, axes = plt.subplots(1, 4, figsize=(15, 3.4))
ax = axes[0]
ax.loglog(Ds, pred_msd, "k-", label="OU prediction")
ax.loglog(Ds, sim_msd, "o", color="C3", label="SDE simulation")
ax.set_xlabel("noise strength D")
ax.set_ylabel("mean-square deviation")
ax.legend(fontsize=8)
ax = axes[1]
ax.loglog(spreads, pred_rms, "k-", label="linear response")
ax.loglog(spreads, sim_rms, "o", color="C3", label="simulation")
ax.set_xlabel("frequency spread")
ax.set_ylabel("rms deviation")
ax.legend(fontsize=8)
ax = axes[2]
ax.contourf(b1s, taus, chart.stable.T, levels=[-0.5, 0.5, 1.5],
            colors=["#f4c7c3", "#c6e6c6"])
ax.plot([p.b1, p.b1], [0.8 * th.tau_c, 1.2 * th.tau_c], "o", color="k")
ax.set_xlabel("b1")
ax.set_ylabel("delay τ")
ax.set_title("stable (green) / unstable (red)", fontsize=9)
ax = axes[3]
ms = [r[0] for r in rows]
ax.plot(ms, [r[1] if r[2] else np.nan for r in rows], "o-")
ax.set_xlabel("m (every m-th node controlled)")
ax.set_ylabel("critical b1")
fig.tight_layout()
plt.show()
