"""Flags shared by the subcommands that run models (simulate, sweep, bifurcation, ...)."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import TYPE_CHECKING, Any

from twistkit.expressions import parse_expr, parse_int
from twistkit.params import Params, RunSettings

if TYPE_CHECKING:  # the models load NumPy and SciPy: only when a command runs
    from twistkit.models.spec import ModelSpec

__all__ = [
    "add_model_args",
    "add_run_args",
    "params_from_args",
    "settings_from_args",
    "print_json",
    "json_ready",
    "json_text",
    "graph_from_args",
    "model_spec_from_args",
    "add_kernel_args",
    "kernel_from_cli",
    "add_perturbation_args",
    "perturbations_from_args",
    "perturbation_values",
    "PERTURBATION_FLAGS",
    "MODEL_FLAGS",
    "add_init_arg",
    "add_strict_arg",
    "status_summary",
    "finish_statuses",
    "SHARED_DEFAULTS",
    "OWN_DEFAULT",
    "own_default",
]

#: The ``--help`` of ``--init`` (:mod:`twistkit.models.initial` defines each kind; the text
#: is here so that building the parser loads no model).
INIT_HELP = ("initial condition (default paper): paper = the paper's random start, "
             "deviations from the q-twisted target i.i.d. uniform on [-pi, pi], drawn with "
             "--seed; uniform = phases i.i.d. uniform on the circle (deviations taken in "
             "[-pi, pi)); gaussian:EPS = the q-twisted target plus i.i.d. N(0, EPS^2) "
             "deviations (EPS > 0; gaussian:1e-3 starts near the target); twisted:Q = the "
             "exact Q-twisted state u_k = 2 pi Q k/n (integer |Q| < n/2); file:PATH = the n "
             "phases u_k(0) of a .npy or text file (its SHA-256 is recorded); profile:EXPR = "
             "the target plus the smooth deviation g(x), an expression in x")

#: Names of the model parameters settable by flags.
MODEL_FLAGS = ("n", "q", "kappa", "sigma", "omega", "b1", "b3")

#: The defaults of the shared flags, the same in every subcommand that has them; a
#: subcommand that needs another one says why in its ``--help`` (:func:`own_default`).
SHARED_DEFAULTS = {"n": "1000", "q": "1", "kappa": "0.4", "sigma": "0", "b1": "0", "b3": "0",
                   "modes": "256", "seed": "0"}

#: The words that introduce a subcommand's own default in its ``--help``.
OWN_DEFAULT = "not the shared default"


def own_default(name: str, value: str, why: str) -> str:
    """The ``--help`` words of a flag whose default differs from :data:`SHARED_DEFAULTS`.

    Examples
    --------
    >>> own_default("n", "200", "each step solves an n x n eigenproblem")
    'default 200, not the shared default 1000: each step solves an n x n eigenproblem'
    """
    return f"default {value}, {OWN_DEFAULT} {SHARED_DEFAULTS[name]}: {why}"


def _default_help(name: str, d: dict[str, str], why: dict[str, str]) -> str:
    if name in why:
        return own_default(name, d[name], why[name])
    return f"default {d[name]}"


def add_model_args(p: argparse.ArgumentParser, *, defaults: dict[str, str] | None = None,
                   why: dict[str, str] | None = None) -> None:
    """``--model --graph --n --modes --q --kappa --sigma --omega --b1 --b3``, with the
    :data:`SHARED_DEFAULTS`; ``defaults`` overrides some of them, each with its reason in
    ``why`` (shown in ``--help``)."""
    d = {**SHARED_DEFAULTS, **(defaults or {})}
    why = dict(why or {})
    missing = sorted(k for k in (defaults or {}) if d[k] != SHARED_DEFAULTS[k] and k not in why)
    if missing:  # a programming error: every own default is explained
        raise ValueError(f"own defaults without a reason: {missing}")
    g = p.add_argument_group("model")
    g.add_argument("--model", default="km",
                   help="km (network, eq. (1) of the paper) or cl (continuum limit)")
    g.add_argument(
        "--graph", default=None, help="ring (floor(n kappa)-nearest; default), complete, "
        "w-random (edge j->k with probability <W>_kj), sparse-random (probability "
        "n^-GAMMA <W>_kj, weight n^GAMMA; needs --sparsity) or adjacency (needs --adjacency)"
    )
    g.add_argument("--graph-seed", default="0", help="seed of the random graph (default 0)")
    g.add_argument("--sparsity", default=None, help="GAMMA of alpha_n = n^-GAMMA, 0 < GAMMA < 1/2")
    g.add_argument(
        "--adjacency", default=None, metavar="FILE", help="weight matrix w_kj: SciPy sparse "
        ".npz, Matrix Market .mtx or edge list 'i j [w]' (0-based, undirected); implies "
        "--graph adjacency; its size must be --n"
    )
    g.add_argument("--n", default=d["n"],
                   help=f"number of oscillators ({_default_help('n', d, why)})")
    g.add_argument("--modes", default=d["modes"],
                   help=f"CL collocation points ({_default_help('modes', d, why)})")
    g.add_argument("--q", default=d["q"],
                   help=f"twist q of the target ({_default_help('q', d, why)})")
    g.add_argument(
        "--kappa", default=None, help=f"neighbourhood size, 0 < kappa <= 1/2 "
        f"({_default_help('kappa', d, why)}; 1/2 with --graph complete); expressions such as "
        "2/5 are accepted"
    )
    g.add_argument("--sigma", default=d["sigma"],
                   help=f"phase lag, e.g. pi/3 ({_default_help('sigma', d, why)})")
    g.add_argument(
        "--omega", default=None, help="natural frequency (default: eq. (26), so Omega = 0)"
    )
    g.add_argument("--b1", default=d["b1"],
                   help=f"linear feedback gain >= 0 ({_default_help('b1', d, why)})")
    g.add_argument("--b3", default=d["b3"],
                   help=f"cubic feedback gain >= 0 ({_default_help('b3', d, why)})")
    g.add_argument(
        "--target", default="network", help="rotation speed of the target orbit: network "
        "(Omega_D^n of the graph, exact solution; default) or continuum (Omega of eq. Omega)"
    )
    p.set_defaults(_kappa_default=d["kappa"])


def add_kernel_args(p: argparse.ArgumentParser) -> None:
    """``--kernel EXPR|PRESET`` and ``--kernel-file FILE``
    (:mod:`twistkit.graphs.coupling_kernels`)."""
    g = p.add_argument_group("coupling kernel")
    g.add_argument(
        "--kernel", default=None, metavar="EXPR|PRESET", help="translation-invariant kernel "
        "W(x) of the circular distance x in [0, 1/2] instead of the box: a preset box:KAPPA, "
        "exp:ELL, cos:A, power:ALPHA or an expression in x, e.g. 'exp(-x/0.2)', "
        "'1 + 0.8*cos(2*pi*x)'"
    )
    g.add_argument("--kernel-file", default=None, metavar="FILE", help="kernel samples W(x_i) "
                   "on [0, 1/2]: one column (equispaced) or two columns 'x W'")


def add_perturbation_args(p: argparse.ArgumentParser, *, integrator: bool = True) -> None:
    """``--omega-spread --omega-dist --omega-seed --omegas --noise --dt --delay --controlled
    --control-seed`` (:class:`~twistkit.models.perturbations.Perturbations`); ``--dt`` only
    with ``integrator``."""
    g = p.add_argument_group("robustness (docs/robustness.md)")
    g.add_argument("--omega-spread", default=None, metavar="GAMMA",
                   help="spread of the natural frequencies omega_k = omega + delta_omega_k "
                   "(>= 0; default 0: identical oscillators)")
    g.add_argument("--omega-dist", default=None, help="distribution of delta_omega_k: "
                   "gaussian (sd GAMMA; default), lorentzian (half-width GAMMA) or uniform "
                   "([-GAMMA, GAMMA])")
    g.add_argument("--omega-seed", default=None, help="seed of the frequency offsets (default 0)")
    g.add_argument("--omegas", default=None, metavar="FILE", help="the offsets delta_omega_k "
                   "themselves: .npy or text, one per node (instead of --omega-spread)")
    g.add_argument("--noise", default=None, metavar="D", help="additive white noise "
                   "sqrt(2 D) dW_k on every oscillator (D >= 0; default 0)")
    if integrator:
        g.add_argument("--dt", default=None, help="fixed step of the SDE integrator with "
                       "--noise (default 0.01; t_end and save_every multiples of it)")
    g.add_argument("--delay", default=None, metavar="TAU", help="feedback delay: the "
                   "controller sees the phases at t - TAU (TAU >= 0; default 0)")
    g.add_argument("--controlled", default=None, metavar="SET", help="nodes under feedback: "
                   "all (default), every:m, fraction:p (0 < p <= 1) or file:PATH (node labels "
                   "1..n)")
    g.add_argument("--control-seed", default=None,
                   help="seed of --controlled fraction:p (default 0)")


#: Fields of :class:`~twistkit.models.perturbations.Perturbations` set by flags.
PERTURBATION_FLAGS = ("omega_spread", "omega_dist", "omega_seed", "omegas", "noise", "dt",
                      "delay", "controlled", "control_seed")


def perturbation_values(args: argparse.Namespace) -> dict[str, Any]:
    """The robustness flags that were given, parsed (not yet validated together)."""
    given = {k: getattr(args, k) for k in PERTURBATION_FLAGS
             if getattr(args, k, None) is not None}
    values: dict[str, Any] = {}
    for k, v in given.items():
        if k in ("omega_spread", "noise", "dt", "delay"):
            values[k] = parse_expr(v, k)
        elif k in ("omega_seed", "control_seed"):
            values[k] = parse_int(v, k, f"an integer {k} >= 0")
        else:
            values[k] = v
    return values


def perturbations_from_args(args: argparse.Namespace, swept: tuple[str, ...] = ()):
    """The robustness flags as a :class:`~twistkit.models.perturbations.Perturbations`, or
    ``None`` when none is given (or the command has none, or all are at their defaults);
    ``swept``: the perturbation fields a sweep's grid sets point by point."""
    from twistkit.models.perturbations import Perturbations

    values = perturbation_values(args)
    if not values:
        return None
    pert = Perturbations(**values, swept=swept)
    return None if pert.trivial else pert


def kernel_from_cli(args: argparse.Namespace):
    """The kernel of ``--kernel`` / ``--kernel-file``, or ``None`` (its graph is checked by
    the model, the study or the theory that takes it)."""
    from twistkit.graphs.coupling_kernels import kernel_from_args

    return kernel_from_args(getattr(args, "kernel", None), getattr(args, "kernel_file", None))


def add_run_args(p: argparse.ArgumentParser, *, t_end: str = "1000") -> None:
    """``--t-end --save-every --seed --rtol --atol --method``."""
    g = p.add_argument_group("integration")
    g.add_argument("--t-end", default=t_end, help="final time (default %(default)s)")
    g.add_argument("--save-every", default="1", help="output interval (default %(default)s)")
    g.add_argument("--seed", default=SHARED_DEFAULTS["seed"],
                   help="seed of the random initial condition (default %(default)s)")
    add_init_arg(g)
    g.add_argument("--rtol", default="1e-10", help="relative tolerance (default %(default)s)")
    g.add_argument("--atol", default="1e-12", help="absolute tolerance (default %(default)s)")
    g.add_argument("--method", default=None, help="integrator: dop853-numba (compiled DOP853, "
                   "the default when numba is installed) or DOP853 (SciPy's, the reference), "
                   "RK45, Radau, ...")
    g.add_argument("--max-steps", default=None, metavar="N", help="step limit of one "
                   "integration (default 1000000); a run needing more stops with status "
                   "max_steps")


def add_init_arg(g: Any, *, default: str | None = None, extra: str = "") -> None:
    """``--init KIND`` (:mod:`twistkit.models.initial`), the same text in every command;
    ``default`` and ``extra``: a command whose default differs says so and why."""
    text = INIT_HELP if default is None else INIT_HELP.replace(
        "(default paper)", f"(default {default}{extra})")
    g.add_argument("--init", default=default, metavar="KIND", help=text.replace("%", "%%"))


def graph_from_args(args: argparse.Namespace):
    """The graph flags (``--graph --graph-seed --sparsity --adjacency``; ``--adjacency``
    implies ``--graph adjacency``) as :func:`twistkit.graphs.graph_spec` validates them:
    ``"ring"`` and ``"complete"`` as plain names, the others as a
    :class:`~twistkit.graphs.GraphSpec` (built per ``n`` later)."""
    from twistkit.graphs import graph_spec

    adjacency = getattr(args, "adjacency", None)
    kind = args.graph or ("adjacency" if adjacency is not None else "ring")
    raw = getattr(args, "sparsity", None)
    return graph_spec(kind, graph_seed=getattr(args, "graph_seed", 0), adjacency=adjacency,
                      sparsity=None if raw is None else parse_expr(raw, "sparsity"))


def model_spec_from_args(args: argparse.Namespace, swept: tuple[str, ...] = ()) -> ModelSpec:
    """The model flags (``--model --graph --graph-seed --sparsity --adjacency --modes``,
    ``--init`` and ``--backend`` where the command has them) as one
    :class:`~twistkit.models.spec.ModelSpec`;
    ``swept``: as for :func:`perturbations_from_args`."""
    from twistkit.models.spec import ModelSpec

    kernel = kernel_from_cli(args)
    graph = graph_from_args(args)
    return ModelSpec(args.model, graph, modes_from_args(args), getattr(args, "backend", None),
                     kernel, perturbations_from_args(args, swept),
                     init=getattr(args, "init", None))


def params_from_args(args: argparse.Namespace, **override: Any) -> Params:
    """Build :class:`Params` from the model flags (values may be expressions); ``--kappa``
    defaults to 1/2 with ``--graph complete``."""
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
    return Params(**values)


def modes_from_args(args: argparse.Namespace) -> int:
    """``--modes`` as an integer (its range is :class:`~twistkit.models.spec.ModelSpec`'s)."""
    return parse_int(args.modes, "modes", "an integer modes >= 8")


def settings_from_args(args: argparse.Namespace, **override: Any) -> RunSettings:
    """Build :class:`RunSettings` from the integration flags."""
    values: dict[str, Any] = {
        "t_end": parse_expr(args.t_end, "t_end"),
        "save_every": parse_expr(args.save_every, "save_every"),
        "seed": args.seed,
        "rtol": parse_expr(args.rtol, "rtol"),
        "atol": parse_expr(args.atol, "atol"),
    }
    if args.method is not None:
        values["method"] = args.method
    if getattr(args, "max_steps", None) is not None:
        values["max_steps"] = args.max_steps
    values.update(override)
    return RunSettings(**values)


def add_strict_arg(p: Any) -> None:
    """``--strict``: exit 1 when any point of a multi-point command did not succeed."""
    p.add_argument("--strict", action="store_true", help="exit with status 1 when any point "
                   "did not succeed (the status summary on stderr says which statuses)")


def status_summary(statuses: Any, noun: str = "points") -> str:
    """``"21 points: 4 success, 17 diverged"``: the count of each status, in the order of
    :class:`twistkit.solve.Status` (statuses it does not know last).

    Examples
    --------
    >>> status_summary(["diverged", "success", "diverged"])
    '3 points: 1 success, 2 diverged'
    """
    from collections import Counter

    from twistkit.solve.solution import Status

    counts = Counter(str(s) for s in statuses)
    order = [s.value for s in Status if s.value in counts]
    order += sorted(k for k in counts if k not in order)
    total = sum(counts.values())
    parts = ", ".join(f"{counts[k]} {k}" for k in order)
    return f"{total} {noun}: {parts}" if parts else f"0 {noun}"


def finish_statuses(args: argparse.Namespace, statuses: Any, noun: str = "points") -> int:
    """Print :func:`status_summary` on stderr; the exit status: 1 with ``--strict`` when any
    status is not ``success``, else 0."""
    statuses = [str(s) for s in statuses]
    sys.stderr.write(status_summary(statuses, noun) + "\n")
    sys.stderr.flush()
    failed = any(s != "success" for s in statuses)
    return 1 if failed and getattr(args, "strict", False) else 0
def json_ready(obj: Any) -> Any:
    """``obj`` as plain JSON values, by the one convention of every ``--json`` output:
    numbers stay numbers, and a non-finite float (an undefined or infinite value: a period
    of a state that does not rotate, a gain that does not exist) becomes ``None`` (JSON
    ``null``), never a string such as ``"inf"``; NumPy values, paths and objects with a
    ``to_dict`` become their JSON counterparts (:func:`twistkit.io.json_default`).

    Examples
    --------
    >>> json_ready({"period": float("inf"), "r": [0.5, float("nan")], "n": 3})
    {'period': None, 'r': [0.5, None], 'n': 3}
    """
    from twistkit.io import json_default

    return _finite_or_null(json.loads(json.dumps(obj, default=json_default)))


def _finite_or_null(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite_or_null(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_finite_or_null(v) for v in obj]
    return obj


def json_text(obj: Any, *, indent: int | None = None) -> str:
    """``obj`` as strict JSON text (:func:`json_ready`; never ``NaN`` or ``Infinity``)."""
    return json.dumps(json_ready(obj), indent=indent, allow_nan=False)


def print_json(obj: Any) -> None:
    """Print one JSON object on stdout (:func:`json_text`): the ``--json`` output of every
    subcommand, described by its schema (:mod:`twistkit.cli.schemas`)."""
    sys.stdout.write(json_text(obj) + "\n")
    sys.stdout.flush()
