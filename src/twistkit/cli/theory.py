"""``twistkit theory``: linear stability, normal-form coefficients and predictions."""

from __future__ import annotations

import argparse
import math

from twistkit.cli.common import (
    add_kernel_args,
    add_perturbation_args,
    kernel_from_cli,
    perturbation_values,
    print_json,
)
from twistkit.errors import ParameterError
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
    p.add_argument("--b1", default=None, help="evaluate stability and amplitude at this gain")
    p.add_argument("--n", default=None, help="ring size for the finite-n critical gain")
    p.add_argument("--graph", default="ring", help="graph for --n: ring or complete")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    add_kernel_args(p)
    add_perturbation_args(p, integrator=False)
    p.set_defaults(func=run)


def _int(text: str, name: str, allowed: str) -> int:
    return parse_int(text, name, allowed)


def run(args: argparse.Namespace) -> int:
    from twistkit.theory import analyse

    q = _int(args.q, "q", "an integer q >= 1")
    kappa = parse_expr(args.kappa, "kappa")
    sigma = parse_expr(args.sigma, "sigma")
    b3 = parse_expr(args.b3, "b3")
    b1 = None if args.b1 is None else parse_expr(args.b1, "b1")
    n = None if args.n is None else _int(args.n, "n", "an integer n >= 3")
    if args.graph not in ("ring", "complete"):
        raise ParameterError("graph", args.graph, "ring or complete", "unknown")
    if args.graph == "complete" and kappa != 0.5:
        raise ParameterError("kappa", args.kappa, "kappa = 1/2 with --graph complete")
    kernel = kernel_from_cli(args)
    if kernel is not None:
        from twistkit.theory.kernel_theory import analyse_kernel

        out = analyse_kernel(q, kernel, sigma, b3, b1=b1, n=n)
    else:
        out = analyse(q, kappa, sigma, b3, b1=b1, n=n, graph=args.graph)
    values = perturbation_values(args)
    if values:
        if kernel is not None:
            raise ParameterError("kernel", args.kernel, "the box kernel with the robustness "
                                 "options", "not supported")
        out.update(robustness(values, q, kappa, sigma, b3, b1, n, args.graph, out))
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


def robustness(values: dict, q: int, kappa: float, sigma: float, b3: float, b1: float | None,
               n: int | None, graph: str, out: dict) -> dict:
    """The keys of :func:`twistkit.theory.robustness.robustness_predictions` for the options
    given: the finite-n ring with ``n``, else the CL (noise and delay only)."""
    import numpy as np

    from twistkit.models.perturbations import Perturbations
    from twistkit.params import Params
    from twistkit.theory.robustness import robustness_predictions

    pert = Perturbations(**values)
    hetero = "omega_spread" in values or "omegas" in values
    partial = "controlled" in values
    if (hetero or partial) and n is None:
        raise ParameterError("n", None, "an integer n >= 3 (the ring's size) for frequency "
                             "offsets and partial control", "missing")
    if ("noise" in values or "delay" in values) and b1 is None:
        raise ParameterError("b1", None, "a gain b1 > 0 for the noise and delay predictions",
                             "missing")
    params = Params(n=n if n is not None else max(3, 2 * q + 1), q=q, kappa=kappa, sigma=sigma,
                    b1=0.0 if b1 is None else b1, b3=b3)
    mask = pert.mask(params.n) if partial else None
    pred = robustness_predictions(
        params, graph,
        noise=pert.noise if "noise" in values else None,
        delay=pert.delay if "delay" in values else None,
        delta_omega=(None if not hetero else
                     (pert.offsets(params.n) if pert.heterogeneous else np.zeros(params.n))),
        controlled=mask,
        model="km" if n is not None else "cl",
    )
    if mask is not None:
        if bool(mask.all()):
            pred.pop("critical_b1")  # every node controlled: critical_b1 keeps its meaning
        elif "critical_b1" in out:
            pred["critical_b1_full_control"] = out["critical_b1"]
        pred["n_controlled"] = int(mask.sum())
    return pred
