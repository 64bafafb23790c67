"""The measured convergence of networks on a general graphon to its Nystrom continuum limit.

:func:`graphon_convergence_study` measures ``max_t ||u_n - u||_{L2(I)}`` against ``n`` as
:func:`twistkit.experiments.convergence.convergence_study` does for the paper's graphon, and
returns the same :class:`~twistkit.experiments.convergence.ConvergenceResult`; the CL is
:class:`twistkit.models.graphon.GraphonContinuumProblem`.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.experiments.convergence import ConvergenceResult, fit_rate
from twistkit.experiments.convergence_options import (
    ConvergenceOptions,
    InitialProfile,
    check_initial,
    check_options,
    finite_n_critical_gain,
)
from twistkit.experiments.simulate import SimulationError, simulate
from twistkit.graphs.graphons import (
    GRAPHON_NETWORKS,
    check_sparsity,
    graphon_network,
    parse_graphon,
)
from twistkit.models.graphon import GraphonContinuumProblem
from twistkit.models.spec import ModelSpec
from twistkit.params import Params, RunSettings
from twistkit.progress import ProgressArg, check_progress, report
from twistkit.solve.integrate import integrate
from twistkit.theory.spectrum import graph_critical_b1

__all__ = ["graphon_convergence_study", "GRAPHON_NS"]


def _cell_index(m: int, n: int) -> np.ndarray:
    return np.floor((np.arange(m) + 0.5) / m * n).astype(np.int64)


#: Default sizes of :func:`graphon_convergence_study` (``options.networks.ns`` unset).
GRAPHON_NS = (64, 128, 256, 512)


def graphon_convergence_study(
    params: Params,
    graphon: Any,
    options: ConvergenceOptions | None = None,
    *,
    network: str = "weighted",
    initial: InitialProfile | None = None,
    progress: ProgressArg = None,
) -> ConvergenceResult:
    """``max_t ||u_n(t) - u(t)||_{L2(I)}`` of graphon networks against the Nystrom CL.

    Parameters
    ----------
    params : Params
        Model parameters (``n`` is replaced by each size, ``kappa`` unused).
    graphon : Graphon or str
        The graphon (expression in ``x, y``).
    options : ConvergenceOptions, optional
        The numerics.  ``ns`` (default :data:`GRAPHON_NS`): at least two distinct sizes,
        each must divide the CL's ``M``; ``modes``: the Nystrom nodes ``M``, default the
        smallest multiple of ``lcm(ns)`` that is ``>= max(512, 4 max(ns))``; ``seeds``,
        ``graph_seed`` and ``sparsity`` (``sparse-random``) of the random networks;
        ``quad_points`` and ``max_modes`` are not used (the cells are integrated on the CL's
        nodes, and ``M`` is not doubled).  ``cl_self_error`` compares the ``M/2`` and ``M``
        solutions (``M/2`` nodes against the mean of the two ``M`` nodes beside each).
    network : {"weighted", "w-random", "sparse-random"}
        Network family (:func:`graphon_network`).
    initial : InitialProfile, optional
        The smooth periodic initial deviation ``g(x)`` (default
        :func:`~twistkit.experiments.convergence_options.default_profile`).
    progress : callable or ProgressLike, optional
        Receives ``(done, total)`` runs finished: the two CL runs, then the network runs
        (:func:`twistkit.progress.report`).

    Returns
    -------
    ConvergenceResult
        The step-function distance integrates ``(u_k - u(x))^2`` over each cell with the CL's
        own nodes (midpoint rule, ``M/n`` per cell); ``error_nodal`` is the distance of
        ``u_k`` to the CL's cell means (the dynamical error) and ``error_projection`` the
        distance of those cell means to the CL (the ``O(1/n)`` floor of any step function).
        ``critical_b1_cl`` is the critical gain of the Nystrom operator on ``min(M, 512)``
        nodes (deflated dense Jacobian; ``nan`` without ``critical``).

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.experiments.convergence_options import (
    ...     ContinuumResolution, StudyNetworks, StudyRuns)
    >>> opts = tk.ConvergenceOptions(StudyNetworks(ns=(8, 16)), StudyRuns(t_end=1.0),
    ...                              ContinuumResolution(modes=64))
    >>> res = graphon_convergence_study(tk.Params(q=1, sigma=0.3, b1=0.2, b3=0.1),
    ...                                 "1 - max(x, y)", opts)
    >>> res.graph, res.n, res.modes, res.error[1] < res.error[0]
    ('graphon-weighted', [8, 16], 64, True)
    """

    t0 = time.perf_counter()
    options = check_options(options)
    prof = check_initial(initial)
    g = parse_graphon(graphon)
    if network not in GRAPHON_NETWORKS:
        raise ParameterError("graph", network, "weighted, w-random or sparse-random with a "
                             "graphon", "unknown")
    if network == "sparse-random":
        check_sparsity(options.networks.sparsity)
    elif options.networks.sparsity is not None:
        raise ParameterError("sparsity", options.networks.sparsity,
                             "only with the sparse-random network", "not applicable")
    ns = options.sizes(GRAPHON_NS, params)
    seeds = options.networks.seeds_for(network)
    graph_seed, sparsity = options.networks.graph_seed, options.networks.sparsity
    modes = options.resolution.modes
    lcm = math.lcm(*ns)
    if modes is None:
        need = max(512, 4 * max(ns))
        m = lcm * math.ceil(need / lcm)
    else:
        m = int(modes)
    if m % lcm or m % 2 or m > 16384:
        raise ParameterError("modes", m, f"an even multiple of lcm(n) = {lcm}, at most 16384")
    settings = options.settings()
    t = settings.t_eval()

    progress = check_progress(progress)
    total = 2 + len(ns) * seeds  # two CL runs, then the network runs
    done = 0
    report(progress, done, total)

    def run_cl(mm: int):
        nonlocal done
        prob = GraphonContinuumProblem(params.replace(n=max(mm, 3)), g, mm)
        res = _integrate(prob, np.asarray(prof(prob.x), float), settings)
        done += 1
        report(progress, done, total, f"CL, {mm} nodes")
        return prob, res

    prob, v_cl = run_cl(m)
    _, v_half = run_cl(m // 2)
    pair = 0.5 * (v_cl[:, 0::2] + v_cl[:, 1::2])
    self_err = float(np.max(np.sqrt(np.mean((v_half - pair) ** 2, axis=-1))))
    u_cl = prob.theta + prob.Omega * t[:, None] + v_cl

    errs = np.zeros((len(ns), seeds))
    nod = np.zeros((len(ns), seeds))
    proj, residuals, crit_b1, crit_mode = [], [], [], []
    for i, n in enumerate(ns):
        cell = _cell_index(m, n)
        counts = np.bincount(cell, minlength=n)
        means = np.stack([np.bincount(cell, weights=row, minlength=n) for row in u_cl]) / counts
        proj.append(float(np.max(np.sqrt(np.mean((u_cl - means[:, cell]) ** 2, axis=-1)))))
        xk = np.arange(1, n + 1) / n
        res_n = []
        for s in range(seeds):
            cpl = graphon_network(g, n, network, graph_seed + s, sparsity)
            res = simulate(params.replace(n=n), settings, ModelSpec("km", graph=cpl),
                           v0=np.asarray(prof(xk), float))
            u = res.u
            errs[i, s] = float(np.max(np.sqrt(np.mean((u[:, cell] - u_cl) ** 2, axis=-1))))
            nod[i, s] = float(np.max(np.sqrt(np.mean((u - means) ** 2, axis=-1))))
            res_n.append(res.problem.target_residual)
            if s == 0:
                b, mode = finite_n_critical_gain(cpl, params, options)
                crit_b1.append(b)
                crit_mode.append(mode)
            done += 1
            report(progress, done, total, f"n = {n}")
        residuals.append(float(np.mean(res_n)))
    err = errs.mean(axis=1)
    err_nodal = nod.mean(axis=1)
    rate, pref = fit_rate(ns, err)
    rate_nodal, _ = fit_rate(ns, err_nodal)
    if options.critical_gain.critical:
        mc = min(m, 512)
        small = GraphonContinuumProblem(params.replace(n=mc), g, mc)
        b1_cl, _ = graph_critical_b1(small.coupling, params.q, params.sigma,
                                     max_dense_n=max(options.critical_gain.max_dense_n, mc))
    else:
        b1_cl = math.nan
    std = (lambda a: a.std(axis=1, ddof=1).tolist()) if seeds > 1 else (
        lambda a: [0.0] * len(ns))
    return ConvergenceResult(
        graph="graphon-" + network if network == "weighted" else network,
        params=params, n=ns, error=err.tolist(), error_std=std(errs),
        error_nodal=err_nodal.tolist(), error_nodal_std=std(nod), error_projection=proj,
        errors=errs.tolist(), rate=rate, prefactor=pref, rate_nodal=rate_nodal,
        t_end=float(settings.t_end), save_every=float(settings.save_every), seeds=seeds,
        modes=m, cl_self_error=self_err, quad_points=m // max(ns), critical_b1=crit_b1,
        critical_mode=crit_mode, critical_b1_cl=b1_cl, critical_mode_cl=None,
        target_residual=residuals,
        graph_info={"graphon": g.describe(), "network": network, "sparsity": sparsity,
                    "cl_operator": prob.coupling.describe(),
                    "cl_target_residual": prob.target_residual, "nystrom_nodes": m},
        initial=prof.describe(),
        wall_s=round(time.perf_counter() - t0, 3),
    )


def _integrate(prob: GraphonContinuumProblem, v0: np.ndarray, settings: RunSettings):
    sol = integrate(prob, v0, settings.t_eval(), settings)
    if not sol.success:
        raise SimulationError(f"graphon CL ({prob.modes} nodes) failed: {sol.message}")
    return sol.y
