"""The compiled SDE loop (solve/kernels/_sde.py) and the noise drawn ahead (solve/sde.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import twistkit as tk
import twistkit.solve.sde as sde
from twistkit.solve.kernels._normals import fill_normals, normal_state
from twistkit.solve.sde import SDEOptions, increments, sde_steps, solve_sde
from twistkit.theory import robustness as R


def _km(n=48, backend=None, sigma=0.3):
    return tk.KuramotoProblem(tk.Params(n=n, q=1, kappa=0.3, sigma=sigma, b1=0.6, b3=0.4),
                              backend=backend)


@pytest.mark.parametrize("scheme", sde.SCHEMES)
def test_same_increments_give_the_numpy_steppers_states(scheme):
    """Given the same (dW, dZ), the compiled loop reproduces the NumPy stepper to 1e-12."""
    n, steps, h = 48, 300, 0.02
    rng = np.random.default_rng(5)
    dW, dZ = increments(rng.standard_normal((steps, 2, n)), h)
    y0 = 0.2 * rng.standard_normal(n)
    forcing = 0.01 * rng.standard_normal(n)
    fast = sde_steps(_km(), y0, h, dW, dZ, 0.05, scheme, forcing)
    ref = sde_steps(_km(backend="numpy"), y0, h, dW, dZ, 0.05, scheme, forcing)
    assert not np.allclose(fast, y0, atol=1e-3)  # the run moved
    assert np.abs(fast - ref).max() < 1e-12


def test_normals_drawn_in_the_step_are_the_buffered_ones(monkeypatch):
    """Several chunks, the last one shorter: the compiled stepper drawing each step's normals
    gives bitwise the states of the same stepper reading them from chunk buffers."""
    monkeypatch.setattr(sde, "CHUNK_NUMBERS", 2 * 32 * 9)  # 9 steps per chunk, 100 steps
    noise = sde._Noise(7, (9, 2, 32), True, draw=False)
    drawn = [noise.next(k).copy() for k in (9, 9, 9, 4)]
    ref = np.empty((31, 2, 32))
    fill_normals(normal_state(7), ref.reshape(-1))
    assert np.array_equal(np.concatenate(drawn), ref)
    o = SDEOptions(t_end=1.0, dt=0.01, D=0.01, seed=2, save_every=0.1)
    prob = _km(32)
    inside = solve_sde(prob, np.zeros(32), o)
    monkeypatch.setattr(sde._Noise, "__init__", _buffered_init)
    buffered = solve_sde(prob, np.zeros(32), o)
    assert inside.extra["compiled"] and np.array_equal(inside.y, buffered.y)
    assert not np.allclose(inside.y[-1], 0.0, atol=1e-3)  # the noise moved the state


_ORIGINAL_INIT = sde._Noise.__init__


def _buffered_init(self, seed, shape, noisy, draw):
    _ORIGINAL_INIT(self, seed, shape, noisy, False)


def test_rms_agrees_with_the_ou_theory_at_the_benchmark_case():
    """n = 1000, sigma = 0, b1 = 0.7, D = 1e-4, dt = 0.05: rms within 3 % of the OU value."""
    p = tk.Params(n=1000, q=1, kappa=0.4, sigma=0.0, b1=0.7)
    D = 1e-4
    o = SDEOptions(t_end=150.0, dt=0.05, D=D, seed=3, save_every=0.5)
    sol = solve_sde(tk.KuramotoProblem(p), np.zeros(p.n), o)
    assert sol.success and sol.extra["compiled"]
    rms = math.sqrt(float(np.mean(sol.y[sol.t >= 15.0] ** 2)))
    pred = math.sqrt(R.noise_msd(R.twisted_spectrum(p), D))
    assert abs(rms / pred - 1) < 0.03
