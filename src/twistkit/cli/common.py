"""Flags shared by the subcommands that run models (simulate, sweep, bifurcation, ...)."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from ..io import to_json
from ..params import ParameterError, Params, RunSettings, parse_expr

__all__ = [
    "add_model_args",
    "add_run_args",
    "params_from_args",
    "settings_from_args",
    "print_json",
    "MODEL_FLAGS",
]

#: Names of the model parameters settable by flags.
MODEL_FLAGS = ("n", "q", "kappa", "sigma", "omega", "b1", "b3")


def add_model_args(p: argparse.ArgumentParser, *, defaults: dict[str, Any] | None = None) -> None:
    """``--model --graph --n --modes --q --kappa --sigma --omega --b1 --b3``."""
    d = {"n": "1000", "q": "1", "kappa": "0.4", "sigma": "0", "b1": "0", "b3": "0"}
    d.update(defaults or {})
    g = p.add_argument_group("model")
    g.add_argument("--model", default="km", help="km (network, eq. dsys) or cl (continuum limit)")
    g.add_argument("--graph", default="ring", help="ring (floor(n kappa)-nearest) or complete")
    g.add_argument("--n", default=d["n"], help="number of oscillators (default %(default)s)")
    g.add_argument("--modes", default="256", help="CL collocation points (default %(default)s)")
    g.add_argument("--q", default=d["q"], help="twist q of the target (default %(default)s)")
    g.add_argument(
        "--kappa", default=None, help=f"neighbourhood size, 0 < kappa <= 1/2 (default {d['kappa']};"
        " 1/2 with --graph complete); expressions such as 2/5 are accepted"
    )
    g.add_argument("--sigma", default=d["sigma"], help="phase lag, e.g. pi/3 (default 0)")
    g.add_argument(
        "--omega", default=None, help="natural frequency (default: eq. (omega), so Omega = 0)"
    )
    g.add_argument("--b1", default=d["b1"], help="linear feedback gain >= 0 (default %(default)s)")
    g.add_argument("--b3", default=d["b3"], help="cubic feedback gain >= 0 (default %(default)s)")
    g.add_argument(
        "--target", default="network", help="rotation speed of the target orbit: network "
        "(Omega_D^n of the graph, exact solution; default) or continuum (Omega of eq. Omega)"
    )
    p.set_defaults(_kappa_default=d["kappa"])


def add_run_args(p: argparse.ArgumentParser, *, t_end: str = "1000") -> None:
    """``--t-end --save-every --seed --rtol --atol --method``."""
    g = p.add_argument_group("integration")
    g.add_argument("--t-end", default=t_end, help="final time (default %(default)s)")
    g.add_argument("--save-every", default="1", help="output interval (default %(default)s)")
    g.add_argument("--seed", default="0", help="seed of the random initial condition")
    g.add_argument("--rtol", default="1e-10", help="relative tolerance (default %(default)s)")
    g.add_argument("--atol", default="1e-12", help="absolute tolerance (default %(default)s)")
    g.add_argument("--method", default="DOP853", help="integrator (default %(default)s)")


def check_model_kind(args: argparse.Namespace) -> None:
    if args.model not in ("km", "cl"):
        raise ParameterError("model", args.model, "km or cl", "unknown")
    from ..graphs import GRAPH_KINDS

    if args.graph not in GRAPH_KINDS:
        raise ParameterError("graph", args.graph, "one of " + ", ".join(GRAPH_KINDS), "unknown")


def params_from_args(args: argparse.Namespace, **override: Any) -> Params:
    """Build :class:`Params` from the model flags (values may be expressions)."""
    check_model_kind(args)
    kappa = args.kappa
    if kappa is None:
        kappa = "0.5" if args.graph == "complete" else args._kappa_default
    values: dict[str, Any] = {
        "n": args.n,
        "q": args.q,
        "kappa": parse_expr(kappa, "kappa"),
        "sigma": parse_expr(args.sigma, "sigma"),
        "omega": None if args.omega is None else parse_expr(args.omega, "omega"),
        "b1": parse_expr(args.b1, "b1"),
        "b3": parse_expr(args.b3, "b3"),
        "target": args.target,
    }
    if args.model == "cl":
        modes = modes_from_args(args)
        values["n"] = max(modes, 2 * int(parse_expr(args.q, "q")) + 1)
    values.update(override)
    if args.graph == "complete" and values["kappa"] != 0.5:
        raise ParameterError("kappa", kappa, "kappa = 1/2 with --graph complete")
    return Params(**values)


def modes_from_args(args: argparse.Namespace) -> int:
    try:
        modes = int(str(args.modes))
    except ValueError:
        raise ParameterError(
            "modes", args.modes, "an integer modes >= 8", "not an integer"
        ) from None
    if modes < 8:
        raise ParameterError("modes", args.modes, "an integer modes >= 8")
    return modes


def settings_from_args(args: argparse.Namespace, **override: Any) -> RunSettings:
    """Build :class:`RunSettings` from the integration flags."""
    values: dict[str, Any] = {
        "t_end": parse_expr(args.t_end, "t_end"),
        "save_every": parse_expr(args.save_every, "save_every"),
        "seed": args.seed,
        "rtol": parse_expr(args.rtol, "rtol"),
        "atol": parse_expr(args.atol, "atol"),
        "method": args.method,
    }
    values.update(override)
    return RunSettings(**values)


def print_json(obj: Any) -> None:
    """Print one JSON object on stdout."""
    sys.stdout.write(to_json(obj) + "\n")
    sys.stdout.flush()


def dumps(obj: Any) -> str:
    return json.dumps(obj, indent=2, default=str)
