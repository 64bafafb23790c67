"""``twistkit design``: the least control that meets the requirements, with a certificate."""

from __future__ import annotations

import argparse
import math
import re
import sys
from typing import Any

from twistkit.cli.base import CliError, figure_path, output_args, progress_args, progress_bar
from twistkit.cli.common import add_init_arg, own_default, print_json
from twistkit.errors import ParameterError
from twistkit.expressions import parse_expr, parse_int

_OBJECTIVE = re.compile(r"^b1(?:\+(?:(?P<w>[^*]+)\*)?b3)?$")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "design",
        help="the least feedback (b1, b3) and control set that meet given requirements",
        description="Find the gains that minimise b1 + w b3 (or the control effort) subject "
        "to any combination of requirements on the controlled q-twisted state: a decay-rate "
        "margin, a modulated state of amplitude r <= R below the critical gain, stability "
        "for every delay up to TAU, a stationary rms deviation under noise, a control set "
        "(or the fewest controlled nodes), actuator limits and a basin fraction.  The linear "
        "requirements are solved exactly in b1, r(b1, b3) by continuation, the basin by "
        "sequential sampling.  Exit status 1 with the conflicting requirements when none "
        "is feasible.",
    )
    g = p.add_argument_group("model")
    g.add_argument("--q", default="1", help="twist of the target (default %(default)s)")
    g.add_argument("--kappa", default="0.4", help="neighbourhood size (default %(default)s)")
    g.add_argument("--sigma", default="0", help="phase lag, e.g. pi/3 (default 0)")
    g.add_argument("--n", default="40", help="number of oscillators (" + own_default(
        "n", "40", "the branches of --r-max and partial control use dense matrices") + ")")
    g.add_argument("--model", default="km", choices=("km", "cl"),
                   help="km: n oscillators; cl: the continuum limit (default km)")
    g.add_argument("--modes", default="64", help="CL collocation points of the continued "
                   "branches (" + own_default("modes", "64", "every branch point of --r-max "
                                              "solves dense systems of this size") + ")")
    g.add_argument("--graph", default="ring", choices=("ring", "complete"),
                   help="graph of the oscillators (default ring)")
    r = p.add_argument_group("requirements")
    r.add_argument("--margin", default=None, metavar="ALPHA",
                   help="slowest linear decay rate of the chosen state at least ALPHA > 0")
    r.add_argument("--r-max", default=None, metavar="R", help="accept a stable modulated or "
                   "oscillating state of amplitude r <= R below the critical gain")
    r.add_argument("--delay-max", default=None, metavar="TAU",
                   help="stable for every feedback delay up to TAU > 0")
    r.add_argument("--noise", default=None, metavar="D", help="noise intensity D > 0 (with "
                   "--rms-max)")
    r.add_argument("--rms-max", default=None, metavar="V", help="predicted stationary rms "
                   "deviation under --noise at most V > 0")
    r.add_argument("--controlled", default="all", metavar="SET",
                   help="control set: all, every:M, fraction:P or file:PATH (default all)")
    r.add_argument("--min-controlled", nargs="?", const="every", default=None,
                   choices=("every", "fraction"), help="find the fewest controlled nodes: "
                   "the largest M of every:M (default) or the smallest fraction:P")
    r.add_argument("--b1-max", default=None, help="actuator limit on b1")
    r.add_argument("--b3-max", default=None, help="actuator limit on b3")
    r.add_argument("--basin-min", default=None, metavar="P", help="at least a fraction P of "
                   "the initial states drawn from --init reach the chosen state")
    r.add_argument("--confidence", default="0.95", help="confidence level of the basin "
                   "decision (default %(default)s)")
    r.add_argument("--basin-samples", default="400", help="most basin samples per decision "
                   "(default %(default)s)")
    add_init_arg(r, extra="; the initial states of --basin-min and --objective effort")
    o = p.add_argument_group("objective and search")
    o.add_argument("--objective", default="b1+b3", help="b1+W*b3 (W >= 0; b1+b3, the "
                   "default; b1) or effort: the control power along the transient from "
                   "--init over --t-end")
    o.add_argument("--t-end", default="200", help="transient of --objective effort "
                   "(default %(default)s)")
    o.add_argument("--b1-search", default="4", help="largest b1 searched without --b1-max "
                   "(default %(default)s)")
    o.add_argument("--b3-search", default="2", help="largest b3 searched without --b3-max "
                   "(default %(default)s)")
    x = p.add_argument_group("output")
    x.add_argument("--verify", action="store_true", help="simulate at the optimum: decay "
                   "rate, r, rms over several seeds and basin fraction beside the predictions")
    x.add_argument("--plot", default=None, metavar="FILE", help="figure of the feasible region "
                   "in (b1, b3) with each requirement's boundary and the optimum")
    x.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    progress_args(p)
    p.set_defaults(func=run)
    output_args(p, plot="file")


def _optional(args: argparse.Namespace, dest: str) -> float | None:
    value = getattr(args, dest)
    return None if value is None else parse_expr(value, dest)


def parse_objective(text: str, init: str | None, t_end: float) -> Any:
    """``b1+W*b3``, ``b1+b3``, ``b1`` or ``effort`` as an :class:`~twistkit.design.Objective`."""
    from twistkit.design import Objective

    t = text.replace(" ", "")
    if t == "effort":
        return Objective("effort", init=init or "paper", t_end=t_end)
    m = _OBJECTIVE.match(t)
    if m is None:
        raise CliError(f"--objective: {text!r} is not an objective; allowed: b1+W*b3 (W >= 0), "
                       "b1+b3, b1 or effort")
    if "b3" not in t:
        w = 0.0
    else:
        w = 1.0 if m.group("w") is None else parse_expr(m.group("w"), "objective")
    return Objective("gains", w=w)


def _requirements(args: argparse.Namespace) -> Any:
    from twistkit.design import BasinBound, NoiseBound, Requirements

    if (args.noise is None) != (args.rms_max is None):
        raise CliError("--noise and --rms-max go together")
    if args.confidence != "0.95" and args.basin_min is None:
        raise CliError("--confidence needs --basin-min")
    noise = None if args.noise is None else NoiseBound(parse_expr(args.noise, "noise"),
                                                       parse_expr(args.rms_max, "rms_max"))
    basin = None
    if args.basin_min is not None:
        basin = BasinBound(parse_expr(args.basin_min, "basin_min"), args.init or "paper",
                           parse_expr(args.confidence, "confidence"),
                           parse_int(args.basin_samples, "basin_samples",
                                     "an integer basin_samples >= 1"))
    return Requirements(margin=_optional(args, "margin"), r_max=_optional(args, "r_max"),
                        delay_max=_optional(args, "delay_max"), noise=noise,
                        controlled=args.controlled, min_controlled=args.min_controlled,
                        b1_max=_optional(args, "b1_max"), b3_max=_optional(args, "b3_max"),
                        basin=basin)


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.6g}" if math.isfinite(v) else str(v)
    return str(v)


def _render(out: dict[str, Any]) -> None:
    if out["feasible"]:
        g = out["gains"]
        print(f"optimum: b1 = {_fmt(g['b1'])}, b3 = {_fmt(g['b3'])}, controlled "
              f"{out['controlled']}, state {out['state']}, objective {_fmt(out['objective'])}")
        for req in out["requirements"]:
            print(f"  {req['name']:>10}: value {_fmt(req['value'])}, bound {_fmt(req['bound'])}"
                  f", slack {_fmt(req['slack'])}")
        cert = ", ".join(f"{k} = {_fmt(v)}" for k, v in out["certificate"].items()
                         if not isinstance(v, dict))
        print(f"certificate: {cert}")
        if "basin" in out["certificate"]:
            b = out["certificate"]["basin"]
            print(f"  basin: {b['count']} of {b['samples']}, interval "
                  f"[{b['interval'][0]:.4g}, {b['interval'][1]:.4g}]")
    else:
        print("infeasible:")
        for c in out["conflicts"]:
            print(f"  {c}")
    print(f"evaluations: {out['evaluations']} (" + ", ".join(
        f"{k}: {v}" for k, v in out["evaluations_by_kind"].items()) + ")")
    if out.get("verify"):
        for name, chk in out["verify"].items():
            if isinstance(chk, dict) and "measured" in chk:
                print(f"verify {name}: measured {_fmt(chk['measured'])}, predicted "
                      f"{_fmt(chk.get('predicted'))}, ok {chk['ok']}")
            elif isinstance(chk, dict) and "interval" in chk:
                print(f"verify basin: {chk['count']} of {chk['samples']}, interval "
                      f"[{chk['interval'][0]:.4g}, {chk['interval'][1]:.4g}], ok {chk['ok']}")


def run(args: argparse.Namespace) -> int:
    from twistkit.design import DesignOptions, DesignProblem, VerifyOptions, run_design
    from twistkit.params import Params

    plot = figure_path(args.plot)
    cl = args.model == "cl"
    n = parse_int(args.n, "n", "an integer n >= 3")
    params = Params(n=n, q=parse_int(args.q, "q", "an integer q >= 1"),
                    kappa=parse_expr(args.kappa, "kappa"), sigma=parse_expr(args.sigma, "sigma"))
    problem = DesignProblem(params, cl=cl, graph=args.graph,
                            modes=parse_int(args.modes, "modes", "an integer modes >= 8"))
    req = _requirements(args)
    if args.init is not None and req.basin is None and args.objective.strip() != "effort":
        raise CliError("--init needs --basin-min or --objective effort")
    obj = parse_objective(args.objective, args.init, parse_expr(args.t_end, "t_end"))
    opts = DesignOptions(b1_search=parse_expr(args.b1_search, "b1_search"),
                         b3_search=parse_expr(args.b3_search, "b3_search"))
    bar = progress_bar(args, "design", "control sets")
    with bar:
        res = run_design(problem, req, obj, opts, VerifyOptions() if args.verify else None,
                         progress=bar)
    out = res.to_dict()
    if plot is not None:
        from twistkit.viz.design import plot_design

        plot_design(res, plot)
    if args.json:
        print_json(out)
    else:
        _render(out)
    if not res.feasible:
        print("twistkit design: infeasible: " + " | ".join(res.conflicts), file=sys.stderr)
        return 1
    if args.verify and res.verify is not None and not res.verify.get("ok", False):
        return 1
    return 0


__all__ = ["register", "run", "parse_objective", "ParameterError"]
