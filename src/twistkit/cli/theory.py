"""``twistkit theory``: linear stability, normal-form coefficients and predictions."""

from __future__ import annotations

import argparse
import math

from twistkit.cli.common import (
    OWN_DEFAULT,
    add_kernel_args,
    add_perturbation_args,
    kernel_from_cli,
    perturbation_values,
    print_json,
)
from twistkit.expressions import parse_expr, parse_int


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "theory",
        help="linear stability, centre-manifold coefficients and bifurcation predictions",
        description="Sections 3-4 of the paper for one parameter set: the CL spectrum and "
        "critical gain, the coefficients of eq. (ifex), beta_0 / beta_sigma with the "
        "independent Galerkin value, and (with --b1/--n) stability and predicted amplitude.",
    )
    p.add_argument("--q", default="1", help="twist q >= 1 (default %(default)s)")
    p.add_argument("--kappa", default="0.4", help="0 < kappa <= 1/2, e.g. 2/5 (default 0.4)")
    p.add_argument("--sigma", default="0", help="phase lag |sigma| < pi/2, e.g. pi/3")
    p.add_argument("--b3", default="0", help="cubic gain b3 >= 0 (default %(default)s)")
    p.add_argument("--b1", default=None, help="evaluate stability and amplitude at this gain ("
                   "no default, " + OWN_DEFAULT + " 0: without it the report gives the "
                   "critical gain only)")
    p.add_argument("--n", default=None, help="ring size for the finite-n critical gain (no "
                   "default, " + OWN_DEFAULT + " 1000: without it the report is that of the "
                   "continuum limit)")
    p.add_argument("--graph", default="ring", help="graph for --n: ring or complete")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    add_kernel_args(p)
    add_perturbation_args(p, integrator=False)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from twistkit.theory.report import TheoryPoint, theory_report

    point = TheoryPoint(
        q=parse_int(args.q, "q", "an integer q >= 1"),
        kappa=parse_expr(args.kappa, "kappa"),
        sigma=parse_expr(args.sigma, "sigma"),
        b3=parse_expr(args.b3, "b3"),
        b1=None if args.b1 is None else parse_expr(args.b1, "b1"),
        n=None if args.n is None else parse_int(args.n, "n", "an integer n >= 3"),
        graph=args.graph,
    )
    out = theory_report(point, kernel=kernel_from_cli(args),
                        perturbations=perturbation_values(args))
    if args.json:
        print_json(out)
        return 0
    for key, value in out.items():
        if isinstance(value, float):
            text = f"{value:.10g}" if math.isfinite(value) else str(value)
        else:
            text = str(value)
        print(f"{key:>24}: {text}")
    return 0
