"""Baselines twistkit is measured against (``twistkit benchmark``).

``numpy_scipy_run``
    A straightforward NumPy + SciPy implementation of eq. (1) as a user would write it
    from the paper: the state is the phases ``u`` themselves (not the deviation from the
    target), the ring coupling is computed without an ``n x n`` matrix by window sums of
    ``exp(i u)`` with ``np.cumsum``, and the system goes to ``scipy.integrate.solve_ivp``
    (DOP853) with the same tolerances.  Independent of :mod:`twistkit.models.network`, so it also
    cross-checks the physics of the fast path.
``kuramoto_package_run``
    The PyPI package ``kuramoto`` (optional extra ``baselines``): dense ``n x n`` work per
    evaluation (``meshgrid`` and ``sin`` of all phase differences) and ``scipy.odeint``.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["numpy_scipy_rhs", "numpy_scipy_run", "kuramoto_available", "kuramoto_package_run",
           "ring_adjacency"]


def numpy_scipy_rhs(n: int, q: int, kappa: float, sigma: float, omega: float, b1: float,
                    b3: float, Omega: float):
    """``du/dt`` of eq. (1) on the ``floor(n kappa)``-ring.

    The target is ``2 pi q k/n + Omega t``.
    """
    p = int(math.floor(n * kappa * (1 + 1e-12)))
    k = np.arange(1, n + 1)
    theta = 2 * np.pi * q * k / n

    def rhs(t, u):
        z = np.exp(1j * u)
        ext = np.concatenate([z[n - p:], z, z[:p]])
        cs = np.concatenate([[0], np.cumsum(ext)])
        window = cs[2 * p + 1:] - cs[:n]
        coupling = np.imag(np.exp(-1j * (u - sigma)) * window) / n
        e = theta + Omega * t - u
        return omega + coupling + b1 * e + b3 * e**3

    return rhs, theta


def numpy_scipy_run(params, t_end: float = 1000.0, rtol: float = 1e-10, atol: float = 1e-12,
                    seed: int = 0, save_every: float = 1.0, Omega: float | None = None) -> dict:
    """The paper's run done the straightforward way; returns wall time and final phases."""
    from twistkit.models.network import paper_initial_deviation

    n = params.n
    if Omega is None:
        # the exact rotation speed of the twisted state on this ring (eq. (3))
        p = int(math.floor(n * params.kappa * (1 + 1e-12)))
        d = np.arange(-p, p + 1)
        Omega = params.omega + math.fsum(np.sin(2 * np.pi * params.q * d / n + params.sigma)) / n
    rhs, theta = numpy_scipy_rhs(n, params.q, params.kappa, params.sigma, params.omega,
                                 params.b1, params.b3, Omega)
    u0 = theta + paper_initial_deviation(n, seed)
    t_eval = np.arange(0.0, t_end + 0.5 * save_every, save_every)
    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, t_end), u0, method="DOP853", t_eval=t_eval, rtol=rtol, atol=atol)
    wall = time.perf_counter() - t0
    return {"wall_s": wall, "nfev": int(sol.nfev), "t": sol.t, "u": sol.y.T,
            "success": bool(sol.success), "Omega": Omega}


def kuramoto_available() -> bool:
    try:
        import kuramoto  # noqa: F401
    except Exception:
        return False
    return True


def ring_adjacency(n: int, kappa: float) -> np.ndarray:
    """Dense 0/1 adjacency of the ``floor(n kappa)``-ring with self-loops (section 1.3)."""
    p = int(math.floor(n * kappa * (1 + 1e-12)))
    d = np.abs(np.subtract.outer(np.arange(n), np.arange(n)))
    d = np.minimum(d, n - d)
    return (d <= p).astype(float)


def kuramoto_package_run(n: int, kappa: float, u0: np.ndarray, t_end: float, dt: float,
                         omega: float = 0.0) -> dict:
    """The uncontrolled eq. (1) (``sigma = b1 = b3 = 0``) with the ``kuramoto`` package.

    The package integrates ``du_i/dt = natfreq_i + (K / M_i) sum_j A_ij sin(u_j - u_i)``
    with ``M_i`` the degree; ``K = M_i / n = (2p + 1)/n`` gives our ``1/n`` normalisation.
    Outputs on ``linspace(0, t_end, int(t_end/dt))`` as the package does.
    """
    from kuramoto import Kuramoto

    adj = ring_adjacency(n, kappa)
    deg = adj.sum(axis=0)
    model = Kuramoto(coupling=float(deg[0]) / n, dt=dt, T=t_end,
                     natfreqs=np.full(n, float(omega)))
    calls = [0]
    deriv = model.derivative

    def counted(*args):
        calls[0] += 1
        return deriv(*args)

    model.derivative = counted
    t0 = time.perf_counter()
    act = model.run(adj_mat=adj, angles_vec=np.array(u0, dtype=float))
    wall = time.perf_counter() - t0
    t = np.linspace(0, t_end, int(t_end / dt))
    return {"wall_s": wall, "nfev": calls[0], "t": t, "u": act.T}
