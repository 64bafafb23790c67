"""The ring rhs that recomputes cos/sin at the window's edges (solve/kernels/ring_recompute)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import twistkit as tk
from twistkit.solve.kernels.numba_backend import NumbaRHS
from twistkit.solve.kernels.ring_recompute import ring_rhs_recompute, ring_rhs_recompute_par


@pytest.mark.parametrize(("n", "kappa", "sigma"), [(300, 0.4, 0.0), (5000, 0.1, math.pi / 3),
                                                   (9000, 0.49, 1.0), (20_000, 0.02, 0.3)])
def test_recompute_design_is_the_stored_designs_field(n, kappa, sigma):
    """Several RESUM restarts, windows that wrap around the ring, a phase lag: the same
    field as the integrators' kernel to rounding, serial and threaded alike."""
    prob = tk.KuramotoProblem(tk.Params(n=n, q=2, kappa=kappa, sigma=sigma, b1=0.55, b3=0.5))
    spec = prob.kernel_spec()
    ipar, fpar, theta, _ = spec.args()
    v = 0.3 * np.random.default_rng(n).standard_normal(n)
    ref = NumbaRHS(spec, parallel=False).into(v, np.empty(n))
    bc, bs = np.empty(n // 256 + 2), np.empty(n // 256 + 2)
    one, par = np.full(n, np.nan), np.full(n, np.nan)
    ring_rhs_recompute(ipar, fpar, theta, v, one, bc, bs)
    ring_rhs_recompute_par(ipar, fpar, theta, v, par, bc, bs)
    scale = float(np.abs(ref).max())
    assert np.abs(one - ref).max() < 1e-13 * scale
    assert np.abs(par - ref).max() < 1e-13 * scale
    assert np.abs(ref - prob.rhs(0.0, v)).max() < 1e-10 * scale  # and it is the model's


def test_huge_phases_fall_back_to_libm():
    n = 2000
    prob = tk.KuramotoProblem(tk.Params(n=n, q=1, kappa=0.3, b1=0.5))
    spec = prob.kernel_spec()
    ipar, fpar, theta, _ = spec.args()
    v = np.zeros(n)
    v[700:760] = 3e6  # beyond the fast sin/cos range
    ref = NumbaRHS(spec, parallel=False).into(v, np.empty(n))
    out, bc = np.empty(n), np.empty(n // 256 + 2)
    ring_rhs_recompute(ipar, fpar, theta, v, out, bc, bc.copy())
    assert np.all(np.isfinite(out))
    assert np.abs(out[:700] - ref[:700]).max() < 1e-9 * np.abs(ref[:700]).max()
