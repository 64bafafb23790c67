"""Measured convergence of the network eq. (1) to its continuum limit eq. (6).

Theorem thm:2b says ``max_{t in [0, T]} ||u_n(t) - u(t)||_{L2(I)} -> 0`` when the initial
data converge, where ``u_n(t) = sum_k u_k(t) 1_{I_k}`` is the step function of the network
(section 2) and ``u`` the CL solution.  :func:`convergence_study` measures that distance for a
list of ``n`` from one smooth initial profile ``g``:

* network: ``u_k(0) = 2 pi q k/n + g(x_k)`` at the nodes ``x_k = k/n`` (the positions of the
  target eq. (3)); CL: ``u(0, x) = 2 pi q x + g(x)``;
* the CL is solved by :mod:`twistkit.models.continuum` on ``M`` points; ``M`` is doubled until the
  distance between the ``M`` and ``2M`` solutions is below ``1e-3`` times the smallest
  network error (``cl_self_error`` is reported; the ``2M`` solution is used);
* ``u(t, x)`` between grid points is the CL's trigonometric interpolant, evaluated exactly
  (Fourier sum, :func:`cl_values`), not by interpolating to the nodes;
* the ``L2(I)`` distance of the *step function* needs a quadrature inside each cell, because
  ``u(t, .)`` is not constant on ``I_k`` (it contains ``2 pi q x``): ``u_n - u`` on ``I_k`` is
  ``u_k - u(t, x)``, whose square is integrated by ``quad_points``-point Gauss-Legendre in every
  cell (error ``O(n^(-2 quad_points))``, negligible; the tests compare 4 and 8 points).
  This step-function distance has an ``O(1/n)`` floor that no network can beat,
  ``||u(t) - sum_k u(t, x_k) 1_{I_k}|| ~ |u_x| / (sqrt(3) n)``, reported separately as
  ``error_projection``; ``error_nodal = (1/n sum_k |u_k(t) - u(t, x_k)|^2)^(1/2)`` is the
  distance at the nodes, which isolates the dynamical error of the network;
* the maxima over ``t`` are taken over the output times ``0, save_every, ..., T``;
* random graphs are averaged over ``seeds`` graph seeds (``graph_seed, graph_seed+1, ...``);
* ``rate`` is minus the least-squares slope of ``log error`` against ``log n``.

It also reports the finite-``n`` critical ``b1`` of the twisted state against ``n``: the
value of ``b1`` below which the linearisation of eq. (1) at the target has an
eigenvalue with positive real part (the neutral mode ``1`` excluded), and its CL limit
``max_l chi_1(l, q) cos(sigma)`` (eq. (12)).  On a non-circulant graph the target is not
an exact solution, and the number is the one of the linearisation at the target.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.experiments.convergence_options import (
    ConvergenceOptions,
    InitialProfile,
    check_initial,
    check_ns,
    check_options,
    default_profile,
    finite_n_critical_gain,
)
from twistkit.experiments.simulate import simulate
from twistkit.graphs import GraphSpec
from twistkit.graphs.coupling_kernels import kernel_graph, parse_kernel
from twistkit.models.spec import ModelSpec
from twistkit.params import Params
from twistkit.progress import ProgressArg, check_progress, report
from twistkit.theory import spectrum
from twistkit.theory.kernel_theory import kernel_critical_b1

__all__ = [
    "ConvergenceResult",
    "ConvergenceOptions",
    "InitialProfile",
    "convergence_study",
    "finite_n_critical_gain",
    "default_profile",
    "cl_values",
    "step_l2_distance",
    "fit_rate",
    "check_ns",
    "CONVERGENCE_GRAPHS",
    "DEFAULT_NS",
]

#: Graph kinds the study supports (their CL is the paper's eq. (6)).
CONVERGENCE_GRAPHS = ("ring", "complete", "w-random", "sparse-random")
DEFAULT_NS = (128, 256, 512, 1024, 2048, 4096, 8192, 16384)


# --------------------------------------------------------------------------- CL evaluation
def _spectrum(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fourier coefficients ``c_f`` and frequencies ``f`` of samples on ``x_m = m/M``.

    The Nyquist coefficient of an even ``M`` is split between ``+M/2`` and ``-M/2`` so the
    interpolant is real.
    """
    v = np.asarray(v, dtype=float)
    m = v.shape[-1]
    c = np.fft.fft(v, axis=-1) / m
    f = np.rint(np.fft.fftfreq(m, 1.0 / m)).astype(np.int64)
    if m % 2 == 0:
        c = np.concatenate([c, c[..., m // 2 : m // 2 + 1]], axis=-1)
        c[..., m // 2] *= 0.5
        c[..., -1] *= 0.5
        f = np.concatenate([f, [m // 2]])
    return c, f


def cl_values(v: np.ndarray, n: int, shift: float) -> np.ndarray:
    """The CL's trigonometric interpolant at ``x = (k - 1 + shift)/n``, ``k = 1..n``.

    ``v`` holds samples on ``x_m = m/M`` (last axis).  Exact Fourier evaluation by one FFT of
    length ``n`` (frequencies folded modulo ``n`` when ``n < M``).  ``shift = 1`` gives the
    node positions ``x_k = k/n``.
    """
    c, f = _spectrum(v)
    c2 = c.reshape(-1, c.shape[-1])
    arr = np.zeros((c2.shape[0], n), dtype=complex)
    vals = c2 * np.exp(2j * np.pi * f * shift / n)
    np.add.at(arr, (slice(None), f % n), vals)  # type: ignore[arg-type]
    out = np.real(np.fft.ifft(arr, axis=-1)) * n
    return out.reshape(c.shape[:-1] + (n,))


def step_l2_distance(
    nodal: np.ndarray,
    v_cl: np.ndarray,
    *,
    q: int,
    phase_offset: np.ndarray | float,
    quad_points: int = 4,
) -> np.ndarray:
    """``||sum_k U_k 1_{I_k} - u||_{L2(I)}`` for ``u(x) = 2 pi q x + phase_offset + v(x)``.

    Parameters
    ----------
    nodal : ndarray (..., n)
        Unwrapped network phases ``U_k``, ``k = 1..n``.
    v_cl : ndarray (..., M)
        CL periodic part on ``x_m = m/M`` (same leading shape).
    q : int
        Twist.
    phase_offset : float or ndarray (...)
        ``Omega t`` of the CL at each time.
    quad_points : int
        Gauss-Legendre points per cell.
    """
    nodal = np.asarray(nodal, dtype=float)
    n = nodal.shape[-1]
    s, w = np.polynomial.legendre.leggauss(quad_points)
    s, w = (s + 1) / 2, w / 2
    off = np.asarray(phase_offset, dtype=float)[..., None]
    k0 = np.arange(n)
    total = np.zeros(nodal.shape[:-1])
    for sj, wj in zip(s, w, strict=True):
        x = (k0 + sj) / n
        u = 2 * np.pi * q * x + off + cl_values(v_cl, n, sj)
        total += wj * np.mean((nodal - u) ** 2, axis=-1)
    return np.sqrt(total)


def fit_rate(n: Sequence[float], err: Sequence[float]) -> tuple[float, float]:
    """Least-squares fit ``err ~ C n^(-rate)`` on log-log axes; returns ``(rate, C)``."""
    na = np.asarray(n, dtype=float)
    e = np.asarray(err, dtype=float)
    ok = np.isfinite(e) & (e > 0)
    if ok.sum() < 2:
        return math.nan, math.nan
    slope, icpt = np.polyfit(np.log(na[ok]), np.log(e[ok]), 1)
    return float(-slope), float(np.exp(icpt))


# --------------------------------------------------------------------------- critical b1
# The finite-n gain of each network is finite_n_critical_gain (convergence_options, shared
# with the graphon study); both come from twistkit.theory.spectrum (graph_critical_b1:
# FFT for circulant graphs, deflated dense Jacobian otherwise; critical_b1: eq. (12)).


# --------------------------------------------------------------------------- the study
@dataclass
class ConvergenceResult:
    """Result of :func:`convergence_study` (see the module docstring for the quantities).

    Attributes
    ----------
    graph : str
        The graph family.
    params : Params
        The parameters (``n`` replaced by each size).
    n : list of int
        The network sizes.
    error, error_std : list of float
        ``max_t ||u_n(t) - u(t)||_L2`` per size (mean and standard deviation over the random
        graphs).
    error_nodal, error_nodal_std, error_projection : list of float
        The same distance measured at the nodes, and that of the CL's projection.
    errors : list of list of float
        Every graph's distance, per size.
    rate, prefactor, rate_nodal : float
        The fit ``error ~ prefactor * n^-rate`` (and the nodal rate).
    critical_b1, critical_mode : list
        Finite-n critical gain and mode per size (``None`` when not computed).
    critical_b1_cl, critical_mode_cl : float or None, int or None
        The CL's.
    target_residual : list of float
        The residual of the target orbit per size (0 on circulant graphs).
    t_end, save_every, seeds, modes, cl_self_error, quad_points, graph_info, wall_s
        The settings used, the CL's own resolution error, and the wall time.
    initial : dict
        The initial profile's :meth:`InitialProfile.describe` (provenance).

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.experiments.convergence_options import (
    ...     CriticalGain, StudyNetworks, StudyRuns)
    >>> opts = tk.ConvergenceOptions(StudyNetworks(ns=[64, 128]), StudyRuns(t_end=2),
    ...                              critical_gain=CriticalGain(critical=False))
    >>> res = tk.convergence_study(tk.Params(q=1, kappa=0.4, b1=0.3, b3=0.5), "ring", opts)
    >>> res.graph, len(res.error), sorted(res.to_dict())[:3]
    ('ring', 2, ['cl_self_error', 'critical_b1', 'critical_b1_cl'])
    """

    graph: str
    params: Params
    n: list[int]
    error: list[float]
    error_std: list[float]
    error_nodal: list[float]
    error_nodal_std: list[float]
    error_projection: list[float]
    errors: list[list[float]]
    rate: float
    prefactor: float
    rate_nodal: float
    t_end: float
    save_every: float
    seeds: int
    modes: int
    cl_self_error: float
    quad_points: int
    critical_b1: list[float | None]
    critical_mode: list[int | None]
    critical_b1_cl: float | None
    critical_mode_cl: int | None
    target_residual: list[float]
    graph_info: dict = field(default_factory=dict)
    wall_s: float = 0.0
    initial: dict = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable summary (with provenance)."""
        from twistkit.io import provenance

        d = {
            k: getattr(self, k)
            for k in (
                "graph", "n", "error", "rate", "prefactor", "error_std", "error_nodal",
                "error_nodal_std", "rate_nodal", "error_projection", "errors", "t_end",
                "save_every", "seeds", "modes", "cl_self_error", "quad_points", "critical_b1",
                "critical_mode", "critical_b1_cl", "critical_mode_cl", "target_residual",
                "graph_info", "initial", "wall_s",
            )
        }
        d["params"] = self.params.to_dict()
        d["provenance"] = provenance()
        return d


def convergence_study(
    params: Params,
    graph: str | GraphSpec = "ring",
    options: ConvergenceOptions | None = None,
    *,
    kernel: Any = None,
    initial: InitialProfile | None = None,
    progress: ProgressArg = None,
) -> ConvergenceResult:
    """Measure ``max_t ||u_n(t) - u(t)||_{L2(I)}`` against ``n`` (see the module docstring).

    Parameters
    ----------
    params : Params
        Model parameters; ``params.n`` is replaced by each size of ``options.networks.ns``.
    graph : {"ring", "complete", "w-random", "sparse-random"} or GraphSpec
        Graph family (its CL is eq. (6) of the paper with the paper's nearest-neighbour ``W``).  A
        name takes ``graph_seed`` of ``options.networks`` (and ``sparsity`` for
        ``sparse-random``); a ``GraphSpec`` carries its own.
    options : ConvergenceOptions, optional
        The numerics: sizes (default :data:`DEFAULT_NS`), ``T``, graph seeds, the CL's
        resolution (initial ``modes``, default 256, doubled up to ``max_modes``),
        integrator, ``quad_points``, and whether to compute the critical gains.
    kernel : CouplingKernel or str, optional
        A translation-invariant coupling kernel (:mod:`twistkit.graphs.coupling_kernels`) instead
        of the box: the networks are its weighted rings (``graph`` must be ``"ring"``), the CL
        uses its multipliers, the CL critical gain is
        :func:`twistkit.theory.kernel_theory.kernel_critical_b1`.
    initial : InitialProfile, optional
        The smooth periodic initial deviation ``g(x)`` (default :func:`default_profile`).
    progress : callable or ProgressLike, optional
        Receives ``(done, total)`` runs finished: the network runs, then the CL runs (two,
        one more per doubling of its resolution; :func:`twistkit.progress.report`).

    Returns
    -------
    ConvergenceResult

    Examples
    --------
    >>> import math, twistkit as tk
    >>> p = tk.Params(q=1, kappa=0.4, sigma=math.pi / 6, b1=0.3, b3=0.5)
    >>> from twistkit.experiments.convergence_options import StudyNetworks, StudyRuns
    >>> opts = tk.ConvergenceOptions(StudyNetworks(ns=[64, 128, 256]), StudyRuns(t_end=5))
    >>> res = tk.convergence_study(p, "ring", opts)
    >>> res.n, res.error[0] > res.error[1] > res.error[2]
    ([64, 128, 256], True)
    >>> 0.5 < res.rate < 1.5            # the distance falls like 1/n on the ring
    True
    """
    t0 = time.perf_counter()
    options = check_options(options)
    g = check_initial(initial)
    if isinstance(graph, GraphSpec):
        spec = graph
    else:
        if graph not in CONVERGENCE_GRAPHS:
            raise ParameterError("graph", graph, "one of " + ", ".join(CONVERGENCE_GRAPHS),
                                 "unsupported by the convergence study")
        sparsity = options.networks.sparsity if graph == "sparse-random" else None
        spec = GraphSpec(graph, graph_seed=options.networks.graph_seed, sparsity=sparsity)
    if spec.kind not in CONVERGENCE_GRAPHS or spec.graphon is not None:
        raise ParameterError("graph", spec.kind, "ring, complete, w-random or sparse-random "
                             "with the paper's graphon (the CL solver's kernel)", "unsupported")
    if kernel is not None:
        kernel = parse_kernel(kernel)
        if spec.kind != "ring":
            raise ParameterError("graph", spec.kind, "ring (the kernel's weighted ring) with a "
                                 "kernel", "inconsistent")
    ns = options.sizes(DEFAULT_NS, params)
    seeds = options.networks.seeds_for(spec.kind)
    quad_points = options.resolution.quad_points
    max_modes = options.resolution.max_modes
    settings = options.settings()
    m0 = 256 if options.resolution.modes is None else options.resolution.modes
    t = settings.t_eval()

    progress = check_progress(progress)
    total = len(ns) * seeds + 2  # the network runs and at least two CL runs
    done = 0
    report(progress, done, total)

    def run_cl(m: int):
        nonlocal done
        grid = np.arange(m) / m
        res = simulate(params, settings, ModelSpec("cl", modes=m, kernel=kernel),
                       v0=np.asarray(g(grid), float))
        done += 1
        report(progress, done, total, f"CL, {m} modes")
        return res.v, res.problem.Omega_D

    # ---- network runs
    errs = np.zeros((len(ns), seeds))
    nodal_v: list[list[np.ndarray]] = []
    nodal_err_inputs = []
    residuals = []
    crit_b1: list[float | None] = []
    crit_mode: list[int | None] = []
    for n in ns:
        p_n = params.replace(n=n)
        xk = np.arange(1, n + 1) / n
        v0 = np.asarray(g(xk), dtype=float)
        runs = []
        res_n = []
        for s in range(seeds):
            sp = GraphSpec(spec.kind, graph_seed=spec.graph_seed + s, sparsity=spec.sparsity)
            cpl = sp.build(n, params.kappa) if kernel is None else kernel_graph(kernel, n)
            res = simulate(p_n, settings, ModelSpec("km", graph=cpl), v0=v0)
            runs.append(res.u)
            res_n.append(res.problem.target_residual)
            if s == 0:
                b, mode = finite_n_critical_gain(cpl, params, options)
                crit_b1.append(b)
                crit_mode.append(mode)
            done += 1
            report(progress, done, total, f"n = {n}")
        nodal_v.append(runs)
        residuals.append(float(np.mean(res_n)))
        nodal_err_inputs.append(xk)

    # ---- CL, with the doubling check on its own error
    m = int(m0)
    v_m, omega = run_cl(m)
    while True:
        v_2m, _ = run_cl(2 * m)
        fine = 4 * m
        diff = cl_values(v_m, fine, 0.0) - cl_values(v_2m, fine, 0.0)
        self_err = float(np.max(np.sqrt(np.mean(diff**2, axis=-1))))
        errors_now = [
            step_l2_distance(u, v_2m, q=params.q, phase_offset=omega * t,
                             quad_points=quad_points).max()
            for runs in nodal_v for u in runs
        ]
        if self_err <= 1e-3 * min(errors_now) or 2 * m >= max_modes:
            break
        m *= 2
        v_m = v_2m
        total += 1
    modes_used = 2 * m

    err_mean, err_std, err_nodal, err_nodal_std, err_proj = [], [], [], [], []
    for i, (n, runs) in enumerate(zip(ns, nodal_v, strict=True)):
        off = omega * t
        for s, u in enumerate(runs):
            errs[i, s] = step_l2_distance(u, v_2m, q=params.q, phase_offset=off,
                                          quad_points=quad_points).max()
        xk = nodal_err_inputs[i]
        u_cl_nodes = 2 * np.pi * params.q * xk + off[:, None] + cl_values(v_2m, n, 1.0)
        nod = [np.max(np.sqrt(np.mean((u - u_cl_nodes) ** 2, axis=-1))) for u in runs]
        err_nodal.append(float(np.mean(nod)))
        err_nodal_std.append(float(np.std(nod, ddof=1)) if seeds > 1 else 0.0)
        err_proj.append(float(step_l2_distance(u_cl_nodes, v_2m, q=params.q, phase_offset=off,
                                               quad_points=quad_points).max()))
        err_mean.append(float(errs[i].mean()))
        err_std.append(float(errs[i].std(ddof=1)) if seeds > 1 else 0.0)
    rate, pref = fit_rate(ns, err_mean)
    rate_nodal, _ = fit_rate(ns, err_nodal)
    if kernel is None:
        b1_cl, l_cl = spectrum.critical_b1(params.q, params.kappa, params.sigma)
    else:
        b1_cl, l_cl = kernel_critical_b1(params.q, kernel, params.sigma)
    return ConvergenceResult(
        graph=spec.kind,
        params=params,
        n=ns,
        error=err_mean,
        error_std=err_std,
        error_nodal=err_nodal,
        error_nodal_std=err_nodal_std,
        error_projection=err_proj,
        errors=errs.tolist(),
        rate=rate,
        prefactor=pref,
        rate_nodal=rate_nodal,
        t_end=float(settings.t_end),
        save_every=float(settings.save_every),
        seeds=seeds,
        modes=modes_used,
        cl_self_error=self_err,
        quad_points=int(quad_points),
        critical_b1=crit_b1,
        critical_mode=crit_mode,
        critical_b1_cl=b1_cl,
        critical_mode_cl=l_cl,
        target_residual=residuals,
        graph_info=spec.describe() if kernel is None else {**spec.describe(),
                                                            "kernel": kernel.describe()},
        initial=g.describe(),
        wall_s=round(time.perf_counter() - t0, 3),
    )
