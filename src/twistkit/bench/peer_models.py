"""The benchmark's cases written for the peers (JiTCODE, JiTCDDE, JiTCSDE, diffrax).

Each peer integrates the same deviation equation as twistkit,

    dv_k/dt = drift + (1/n) Im(exp(-i (phi_k - sigma)) W_k) - b1 v_k - b3 v_k^3,
    phi_k = theta_k + v_k,  W_k = sum_{|d| <= p} exp(i phi_{k+d}),

(the delayed case with ``v(t - tau)`` in the feedback, the noisy one with ``sqrt(2 D) dW_k``
added), with the formulation a user of that tool would write: the O(n) window sums
``W_k``, not a dense ``n x n`` product.  The JiTC*DE tools get them as helpers (``cos phi``
and ``sin phi`` once per node, then the sliding sum ``W_k = W_{k-1} + z_{k+p} - z_{k-p-1}``
as a chain of helpers); diffrax as a cumulative sum over the periodically extended row.

Every function returns ``(setup, run)``: ``setup()`` generates and compiles what the tool
needs and returns a ``run()`` that integrates from the given start and returns the final
state (JAX: its first call compiles, so the setup calls it once).  The peers are imported
inside the functions: they are an optional extra (``pip install twistkit[peers]``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["RingCase", "jitcode_ode", "jitcdde_dde", "jitcsde_sde", "diffrax_ode",
           "diffrax_sde", "PEER_MODULES"]

#: Peer name -> the modules it needs.
PEER_MODULES = {"jitcode": ("jitcode", "symengine"), "jitcdde": ("jitcdde", "symengine"),
                "jitcsde": ("jitcsde", "symengine"), "diffrax": ("diffrax", "jax")}

Runner = Callable[[], np.ndarray]


@dataclass(frozen=True)
class RingCase:
    """One case on the ring: the equation's constants, the start and the run's length.

    Attributes
    ----------
    theta : ndarray
        The q-twisted target's phase offsets (``2 pi q k / n``, ``k = 1..n``).
    p, drift, sigma, b1, b3 : float
        Window half-width, ``omega - Omega_D``, phase lag and feedback gains.
    y0 : ndarray
        Initial deviation (the constant history of the delayed case).
    t_end, rtol, atol : float
        Length of the run and the adaptive integrators' tolerances.
    extra : dict
        ``tau`` (delay) or ``D``, ``dt``, ``seed`` (noise).
    """

    theta: np.ndarray
    p: int
    drift: float
    sigma: float
    b1: float
    b3: float
    y0: np.ndarray
    t_end: float
    tolerances: tuple[float, float]
    extra: dict[str, Any]

    @property
    def n(self) -> int:
        return int(self.theta.size)


def _symbolic_rhs(case: RingCase, y: Callable[..., Any], delayed: Callable[[int], Any] | None):
    """The helpers and right-hand sides of the JiTC*DE tools (symengine expressions)."""
    import symengine as se

    n, p = case.n, case.p
    c = [se.Symbol(f"c{i}") for i in range(n)]
    s = [se.Symbol(f"s{i}") for i in range(n)]
    wc = [se.Symbol(f"wc{i}") for i in range(n)]
    ws = [se.Symbol(f"ws{i}") for i in range(n)]
    helpers = []
    for i in range(n):
        helpers.append((c[i], se.cos(y(i) + float(case.theta[i]))))
        helpers.append((s[i], se.sin(y(i) + float(case.theta[i]))))
    helpers.append((wc[0], sum(c[d % n] for d in range(-p, p + 1))))
    helpers.append((ws[0], sum(s[d % n] for d in range(-p, p + 1))))
    for i in range(1, n):
        helpers.append((wc[i], wc[i - 1] + c[(i + p) % n] - c[(i - p - 1) % n]))
        helpers.append((ws[i], ws[i - 1] + s[(i + p) % n] - s[(i - p - 1) % n]))
    cs, ss = math.cos(case.sigma), math.sin(case.sigma)
    f = []
    for i in range(n):
        v = y(i) if delayed is None else delayed(i)
        coupling = ((c[i] * cs + s[i] * ss) * ws[i] - (s[i] * cs - c[i] * ss) * wc[i]) / n
        f.append(case.drift + coupling - case.b1 * v - case.b3 * v**3)
    return helpers, f


def jitcode_ode(case: RingCase) -> Runner:
    """JiTCODE with the window-sum helpers and SciPy's DOP853 (``scipy.integrate.ode``);
    returns ``run`` after generating and compiling the C code."""
    from jitcode import jitcode, y

    helpers, f = _symbolic_rhs(case, y, None)
    ode = jitcode(f, helpers=helpers, n=case.n, verbose=False)
    ode.compile_C(extra_compile_args=["-O2"], verbose=False)
    rtol, atol = case.tolerances

    def run() -> np.ndarray:
        ode.set_integrator("dop853", rtol=rtol, atol=atol, nsteps=10**8)
        ode.set_initial_value(np.array(case.y0, dtype=float), 0.0)
        return np.array(ode.integrate(case.t_end))

    return run


def jitcdde_dde(case: RingCase) -> Runner:
    """JiTCDDE with the window-sum helpers, the feedback on ``v(t - tau)``, constant past."""
    from jitcdde import jitcdde, t, y

    tau = float(case.extra["tau"])
    helpers, f = _symbolic_rhs(case, y, lambda i: y(i, t - tau))
    dde = jitcdde(f, helpers=helpers, n=case.n, max_delay=tau, verbose=False)
    dde.compile_C(extra_compile_args=["-O2"], verbose=False)
    rtol, atol = case.tolerances

    def run() -> np.ndarray:
        dde.purge_past()
        dde.constant_past(np.array(case.y0, dtype=float), 0.0)
        dde.set_integration_parameters(rtol=rtol, atol=atol, first_step=min(tau, 0.01),
                                       max_step=tau, min_step=1e-12)
        dde.step_on_discontinuities()
        return np.array(dde.integrate(case.t_end))

    return run


def jitcsde_sde(case: RingCase) -> Runner:
    """JiTCSDE (additive noise, its SRA scheme) with the window-sum helpers, at the fixed
    step ``dt`` (``min_step = max_step = dt`` and tolerances that accept every step);
    ``run`` returns the states every unit of time, shape ``(t_end + 1, n)``."""
    from jitcsde import jitcsde, y

    D, dt = float(case.extra["D"]), float(case.extra["dt"])
    helpers, f = _symbolic_rhs(case, y, None)
    g = [math.sqrt(2.0 * D)] * case.n
    sde = jitcsde(f, g, helpers=helpers, g_helpers=[], n=case.n, additive=True,
                  verbose=False)
    # one C function (chunk_size 0): JiTCSDE 1.6's chunked helper code does not compile
    sde.compile_C(extra_compile_args=["-O2"], verbose=False, chunk_size=0)

    def run() -> np.ndarray:
        sde.set_seed(int(case.extra["seed"]))
        sde.set_initial_value(np.array(case.y0, dtype=float), 0.0)
        sde.set_integration_parameters(atol=1e6, rtol=1e6, first_step=dt, min_step=dt,
                                       max_step=dt)
        return np.array([sde.integrate(float(t)) for t in range(int(case.t_end) + 1)])

    return run


def _jax_rhs(case: RingCase):
    import jax.numpy as jnp

    n, p = case.n, case.p
    theta = jnp.asarray(case.theta)
    cs, ss = math.cos(case.sigma), math.sin(case.sigma)

    def coupling(v):
        phi = theta + v
        c, s = jnp.cos(phi), jnp.sin(phi)

        def window(x):  # sum_{|d| <= p} x_{k+d} by a cumulative sum of the extended row
            ext = jnp.concatenate([x[n - p:], x, x[:p]])
            cum = jnp.concatenate([jnp.zeros(1), jnp.cumsum(ext)])
            return cum[2 * p + 1:] - cum[:n]

        wc, ws = window(c), window(s)
        return ((c * cs + s * ss) * ws - (s * cs - c * ss) * wc) / n

    def f(t, v, args):
        return case.drift + coupling(v) - case.b1 * v - case.b3 * v**3

    return f


def diffrax_ode(case: RingCase) -> Runner:
    """diffrax's Dopri8 with a PID step-size controller at the case's tolerances (float64,
    ``jax.jit``-compiled; the setup includes the first, compiling call)."""
    import diffrax
    import jax
    import jax.numpy as jnp

    jax.config.update("jax_enable_x64", True)
    f = _jax_rhs(case)
    rtol, atol = case.tolerances
    term = diffrax.ODETerm(f)

    @jax.jit
    def solve(y0):
        sol = diffrax.diffeqsolve(term, diffrax.Dopri8(), 0.0, case.t_end, 0.01, y0,
                                  stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol),
                                  saveat=diffrax.SaveAt(t1=True), max_steps=10**7)
        return sol.ys[-1]

    y0 = jnp.asarray(case.y0)

    def run() -> np.ndarray:
        return np.asarray(solve(y0).block_until_ready())

    run()
    return run


def diffrax_sde(case: RingCase) -> Runner:
    """diffrax's SRA1 at the fixed step ``dt`` on an ``UnsafeBrownianPath`` with space-time
    Levy area; ``run`` returns the states every unit of time, shape ``(t_end + 1, n)``."""
    import diffrax
    import jax
    import jax.numpy as jnp
    import lineax

    jax.config.update("jax_enable_x64", True)
    D, dt = float(case.extra["D"]), float(case.extra["dt"])
    n = case.n
    f = _jax_rhs(case)
    gscale = jnp.full((n,), math.sqrt(2.0 * D))
    ts = jnp.arange(0.0, case.t_end + 0.5, 1.0)

    @jax.jit
    def solve(y0, key):
        bm = diffrax.UnsafeBrownianPath(shape=(n,), key=key,
                                        levy_area=diffrax.SpaceTimeLevyArea)
        terms: Any = diffrax.MultiTerm(
            diffrax.ODETerm(f),
            diffrax.ControlTerm(lambda t, y, a: lineax.DiagonalLinearOperator(gscale), bm))
        sol = diffrax.diffeqsolve(terms, diffrax.SRA1(), 0.0, case.t_end, dt, y0,
                                  saveat=diffrax.SaveAt(ts=ts), max_steps=10**7,
                                  adjoint=diffrax.ForwardMode())
        return sol.ys

    y0 = jnp.asarray(case.y0)
    key = jax.random.PRNGKey(int(case.extra["seed"]))

    def run() -> np.ndarray:
        return np.asarray(solve(y0, key).block_until_ready())

    run()
    return run
