"""``twistkit convergence``: measured distance of the network to its continuum limit."""

from __future__ import annotations

import argparse

from twistkit.cli.base import figure_path, output_args, progress_args, progress_bar
from twistkit.cli.common import (
    OWN_DEFAULT,
    add_kernel_args,
    add_model_args,
    graph_from_args,
    kernel_from_cli,
    params_from_args,
    print_json,
)
from twistkit.errors import ParameterError
from twistkit.expressions import parse_expr, parse_int


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "convergence",
        help="max_t ||u_n - u||_L2 of the network against its continuum limit, vs n",
        description="Run the network for each n from one smooth initial profile and the CL "
        "(eq. (6) of the paper) from the same profile, report max over t in [0, T] of the "
        "L2(I) distance of the step function u_n to the CL solution, its fitted rate, the "
        "nodal distance and the finite-n critical b1 against n.",
        conflict_handler="resolve",
    )
    add_model_args(p)
    add_kernel_args(p)
    p.add_argument("--modes", default=None, help="CL resolution: initial Fourier modes, "
                   "doubled as needed (default 256), or with --graphon the Nystrom nodes "
                   "(default there: enough for the sizes)")
    p.add_argument("--n", default="128,256,512,1024,2048,4096,8192,16384",
                   help="the sizes compared with the CL: N1,N2,... or START:STOP:COUNT "
                   "(default %(default)s, " + OWN_DEFAULT + " 1000: the study needs a "
                   "sequence of sizes)")
    p.add_argument("--t-end", default="20", help="T of the maximum over [0, T] (default 20)")
    p.add_argument("--save-every", default=None, help="output interval (default T/40)")
    p.add_argument("--seeds", default="1", help="random graphs per n (default 1)")
    p.add_argument("--rtol", default="1e-10", help="relative tolerance (default %(default)s)")
    p.add_argument("--atol", default="1e-12", help="absolute tolerance (default %(default)s)")
    p.add_argument("--method", default="DOP853", help="integrator (default %(default)s)")
    p.add_argument("--quad-points", default="4", help="Gauss points per cell (default 4)")
    p.add_argument("--graphon", default=None, metavar="EXPR", help="a general graphon "
                   "W(x, y) (expression in x and y, e.g. '1 - max(x, y)'): its CL by Nystrom "
                   "quadrature on --modes nodes (default: enough for the sizes) against "
                   "--graph weighted (w_kj = <W>_kj, default), w-random or sparse-random "
                   "networks")
    p.add_argument("--init", default=None, metavar="KIND", help="initial condition: "
                   "profile:EXPR = the q-twisted target plus the smooth deviation g(x), an "
                   "expression in x, given to every n and to the continuum limit (default: "
                   "0.8 sin(2 pi x) + 0.5 cos(4 pi x + 1)); the other --init kinds (paper, "
                   "uniform, gaussian:EPS, twisted:Q, file:PATH) are per-node starts without "
                   "a continuum limit and are refused")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--plot", default=None, metavar="FILE", help="write the log-log figure "
                   "(.png, .pdf or .svg)")
    progress_args(p)
    p.set_defaults(func=run)
    output_args(p, plot="file")


def parse_ns(text: str) -> list[int]:
    """``"128,256,512"`` -> ``[128, 256, 512]``; ``"100:400:4"`` -> ``[100, 200, 300, 400]``
    (``START:STOP:COUNT``, both ends included, as every range of twistkit)."""
    allowed = ("a comma-separated list of at least two integers n >= 3, e.g. 128,256,512, "
               "or START:STOP:COUNT")
    if ":" in str(text):
        from twistkit.experiments.sweep.grid import parse_values

        try:
            ns = [int(v) for v in parse_values("n", str(text))]
        except ParameterError as err:
            raise ParameterError("n", text, err.allowed, err.reason) from None
        if len(ns) < 2:
            raise ParameterError("n", text, allowed, "not a list of sizes")
        return ns
    parts = [s for s in str(text).replace(" ", "").split(",") if s]
    if len(parts) < 2:
        raise ParameterError("n", text, allowed, "not a list of sizes")
    return [parse_int(s, "n", allowed) for s in parts]


def _options(args: argparse.Namespace, ns: list[int], *, sparsity: float | None = None,
             modes: int | None = None):
    """The study's numerics from the flags (validated by their groups)."""
    from twistkit.experiments.convergence_options import (
        ContinuumResolution,
        ConvergenceOptions,
        StudyNetworks,
        StudyRuns,
    )

    return ConvergenceOptions(
        networks=StudyNetworks(ns=ns, seeds=parse_int(args.seeds, "seeds", "an integer >= 1"),
                               graph_seed=parse_int(args.graph_seed, "graph_seed",
                                                    "an integer >= 0"),
                               sparsity=sparsity),
        runs=StudyRuns(t_end=parse_expr(args.t_end, "t_end"),
                       save_every=None if args.save_every is None
                       else parse_expr(args.save_every, "save_every"),
                       rtol=parse_expr(args.rtol, "rtol"), atol=parse_expr(args.atol, "atol"),
                       method=args.method),
        resolution=ContinuumResolution(
            modes=modes, quad_points=parse_int(args.quad_points, "quad_points",
                                               "an integer >= 1")),
    )


def _initial(args: argparse.Namespace):
    """``--init``: the profile of ``profile:EXPR`` (``None``: the default profile); any other
    kind is refused naming ``init``."""
    if args.init is None:
        return None
    from twistkit.models.initial import parse_initial

    return parse_initial(args.init).profile


def run(args: argparse.Namespace) -> int:
    from twistkit.experiments.convergence import convergence_study

    if args.model != "km":
        raise ParameterError("model", args.model, "km (the study compares it with the CL)")
    ns = parse_ns(args.n)
    modes = None if args.modes is None else parse_int(args.modes, "modes", "an integer >= 8")
    if args.graphon is not None:
        if args.kernel is not None or args.kernel_file is not None:
            raise ParameterError("graphon", args.graphon, "a graphon or a kernel, not both",
                                 "ambiguous")
        return _run_graphon(args, ns, modes)
    kernel = kernel_from_cli(args)
    spec = graph_from_args(args)
    params = params_from_args(args, n=max(ns))
    figure_path(args.plot)
    options = _options(args, ns, modes=modes)
    initial = _initial(args)
    with progress_bar(args, "convergence", "runs") as bar:
        res = convergence_study(params, spec, options, kernel=kernel, progress=bar,
                                initial=initial)
    return _report(args, res)


def _run_graphon(args: argparse.Namespace, ns: list[int], modes: int | None) -> int:
    """``--graphon``: :func:`twistkit.experiments.graphon_convergence.graphon_convergence_study`."""
    from twistkit.experiments.graphon_convergence import graphon_convergence_study
    from twistkit.graphs.graphons import parse_graphon

    network = args.graph or "weighted"
    if args.adjacency is not None:
        raise ParameterError("adjacency", args.adjacency, "no adjacency with --graphon",
                             "inconsistent")
    sparsity = None if args.sparsity is None else parse_expr(args.sparsity, "sparsity")
    args.sparsity = None
    graphon = parse_graphon(args.graphon)
    args.graph = None
    params = params_from_args(args, n=max(ns))
    figure_path(args.plot)
    options = _options(args, ns, sparsity=sparsity, modes=modes)
    initial = _initial(args)
    with progress_bar(args, "convergence", "runs") as bar:
        res = graphon_convergence_study(params, graphon, options, network=network,
                                        progress=bar, initial=initial)
    return _report(args, res)


def _report(args: argparse.Namespace, res) -> int:
    if args.plot is not None:
        from twistkit.viz.convergence import plot_convergence

        plot_convergence(res, args.plot)
    d = res.to_dict()
    if args.plot is not None:
        d["plot"] = str(args.plot)
    if args.json:
        print_json(d)
    else:
        print(f"graph {res.graph}, T = {res.t_end:g}, CL modes {res.modes} "
              f"(self error {res.cl_self_error:.2e}), seeds {res.seeds}")
        print(f"{'n':>7} {'L2 error':>11} {'nodal':>11} {'CL floor':>11} {'crit b1':>9}")
        for i, n in enumerate(res.n):
            cb = res.critical_b1[i]
            cbs = "-" if cb is None else f"{cb:.5f}"
            print(f"{n:>7} {res.error[i]:>11.4e} {res.error_nodal[i]:>11.4e} "
                  f"{res.error_projection[i]:>11.4e} {cbs:>9}")
        mode = "" if res.critical_mode_cl is None else f" at l = {res.critical_mode_cl}"
        print(f"rate {res.rate:.3f} (nodal {res.rate_nodal:.3f}); CL critical b1 "
              f"{res.critical_b1_cl:.5f}{mode}")
        if args.plot is not None:
            print(f"written: {args.plot}")
    return 0
