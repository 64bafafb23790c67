"""``twistkit benchmark --peers``: twistkit against the tools a user would pick instead.

The cases (:data:`CASES`) run through twistkit (warm, in this process) and through each
installed peer with the formulation of :mod:`twistkit.bench.peer_models` (JiTCODE and
diffrax's Dopri8 for the ODE, JiTCDDE for the delayed feedback, JiTCSDE and diffrax's SRA1
for the noise).  For each run it reports the setup (code generation, compilation; for
twistkit the first call of the process, which loads the compiled kernels) apart from the
run, the run as the median of ``repeats`` runs taken in turn with twistkit's (so that a
change of the machine's load falls on all of them), the ratio to twistkit's run, and the
agreement: final states within :data:`AGREE` of twistkit's, or for the noise, the rms
deviation of each within its statistical error (batch means) of the Ornstein-Uhlenbeck
prediction (:func:`twistkit.theory.robustness.noise_msd`), and of the stationary value of
the tool's own scheme at its step (:func:`scheme_rms`: the weak error of a scheme whose
stage noise is not SRA1's shows there, not as a disagreement of the code).

The peers are an optional extra (``pip install twistkit[peers]``); without them
:func:`bench_peers` returns ``available: False`` and a message saying so.
"""

from __future__ import annotations

import contextlib
import importlib.util
import math
import os
import statistics
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np

from twistkit.bench.peer_models import (
    PEER_MODULES,
    RingCase,
    diffrax_ode,
    diffrax_sde,
    jitcdde_dde,
    jitcode_ode,
    jitcsde_sde,
)
from twistkit.params import Params, RunSettings

__all__ = ["bench_peers", "peers_available", "scheme_rms", "CASES", "AGREE", "SKIP_MESSAGE",
           "STAGE_NOISE"]

#: Final states of the deterministic cases agree with twistkit's to this (max abs).
AGREE = 1e-6
#: The message of a run without the extra.
SKIP_MESSAGE = "skipped: install twistkit[peers] (JiTCODE, JiTCDDE, JiTCSDE, diffrax, jax)"
#: Stack of the thread that builds a JiTC*DE module (bytes).
_DEEP_STACK = 1 << 30
#: Transient left out of the noise statistics (time units).
_NOISE_TRANSIENT = 20.0

#: Weight ``c`` of the stage noise ``c g dZ / h`` in each tool's two-stage additive-noise
#: scheme ``H = y + (3/4) h f(y) + c g dZ / h``, ``y+ = y + h (f(y) + 2 f(H)) / 3 + g dW``:
#: Rößler's SRA1 has ``c = 3/2`` (twistkit's ``sra1``, diffrax's ``SRA1``); JiTCSDE's
#: additive scheme has ``c = 1/2`` (``argument = state + 0.75*fh_1 + 0.5*g_1*I_10/h`` in
#: its ``jitced_template.c``), whose stationary variance is off by ``O(h)``.
STAGE_NOISE = {"twistkit": 1.5, "jitcsde": 0.5, "diffrax": 1.5}

#: The cases: name -> kind, parameters, run (full and quick ``t_end``) and peers.
CASES: dict[str, dict[str, Any]] = {
    "ode": {"kind": "ode", "params": dict(n=1000, q=2, kappa=0.4, sigma=math.pi / 3,
                                          b1=0.255, b3=0.5),
            "t_end": (1000.0, 100.0), "tol": (1e-9, 1e-11),
            "label": "paper hard case, DOP853 rtol 1e-9",
            "peers": {"jitcode": ("helpers, DOP853", jitcode_ode),
                      "diffrax": ("cumsum, Dopri8", diffrax_ode)}},
    "ode_1e4": {"kind": "ode", "params": dict(n=10_000, q=2, kappa=0.4, sigma=math.pi / 3,
                                              b1=0.255, b3=0.5),
                "t_end": (100.0, 20.0), "tol": (1e-9, 1e-11),
                "label": "hard case at n = 1e4, DOP853 rtol 1e-9",
                "peers": {"jitcode": ("helpers, DOP853", jitcode_ode),
                          "diffrax": ("cumsum, Dopri8", diffrax_ode)}},
    "dde": {"kind": "dde", "params": dict(n=1000, q=2, kappa=0.4, sigma=0.0, b1=0.8),
            "t_end": (300.0, 30.0), "tol": (1e-8, 1e-10), "tau": 1.2,
            "label": "delayed feedback, tau = 1.2, rtol 1e-8",
            "peers": {"jitcdde": ("helpers, Bogacki-Shampine", jitcdde_dde)}},
    "sde": {"kind": "sde", "params": dict(n=1000, q=2, kappa=0.4, sigma=0.0, b1=0.7),
            "t_end": (400.0, 100.0), "D": 1e-4, "dt": 0.05,
            "label": "noise D = 1e-4, dt = 0.05",
            "peers": {"jitcsde": ("helpers, SRA (fixed step)", jitcsde_sde),
                      "diffrax": ("cumsum, SRA1", diffrax_sde)}},
}


def peers_available() -> dict[str, bool]:
    """Which peers can be imported (without importing them)."""
    return {name: all(importlib.util.find_spec(m) is not None for m in mods)
            for name, mods in PEER_MODULES.items()}


def _case(name: str, quick: bool) -> tuple[RingCase, Params, dict[str, Any]]:
    from twistkit.models.network import KuramotoProblem

    spec = CASES[name]
    params = Params(**spec["params"])
    prob = KuramotoProblem(params)
    kernel = prob.kernel_spec()
    assert kernel is not None  # the ring has a compiled kernel
    if spec["kind"] == "ode":
        y0 = prob.initial_deviation(0)
    elif spec["kind"] == "dde":
        y0 = 0.1 * prob.initial_deviation(0)
    else:
        y0 = np.zeros(params.n)
    extra = {k: spec[k] for k in ("tau", "D", "dt") if k in spec} | {"seed": 1}
    case = RingCase(theta=np.asarray(prob.theta, dtype=float), p=int(kernel.args()[0][1]),
                    drift=float(prob.drift), sigma=params.sigma, b1=params.b1, b3=params.b3,
                    y0=y0, t_end=spec["t_end"][1 if quick else 0],
                    tolerances=spec.get("tol", (1e-9, 1e-11)), extra=extra)
    return case, params, spec


def _twistkit_runner(case: RingCase, params: Params, spec: dict[str, Any]
                     ) -> Callable[[], np.ndarray]:
    """twistkit's run of the case: the final deviation, or (noise) the saved states."""
    from twistkit.experiments.simulate import simulate
    from twistkit.models.network import KuramotoProblem
    from twistkit.solve.dde import DDEOptions, solve_dde
    from twistkit.solve.sde import SDEOptions, solve_sde

    rtol, atol = case.tolerances
    if spec["kind"] == "ode":
        st = RunSettings(t_end=case.t_end, rtol=rtol, atol=atol, save_every=case.t_end)
        return lambda: simulate(params, st).solution.y[-1]
    prob = KuramotoProblem(params)
    if spec["kind"] == "dde":
        do = DDEOptions(tau=case.extra["tau"], t_end=case.t_end, rtol=rtol, atol=atol,
                        save_every=case.t_end)
        return lambda: solve_dde(prob, case.y0, do).y[-1]
    so = SDEOptions(t_end=case.t_end, dt=case.extra["dt"], D=case.extra["D"], seed=1,
                    save_every=1.0)
    return lambda: solve_sde(prob, case.y0, so).y


def scheme_rms(lam: np.ndarray, D: float, h: float, c: float) -> float:
    """Stationary rms deviation of the linearised noisy ring under a two-stage scheme of
    :data:`STAGE_NOISE` weight ``c`` at the step ``h`` (real spectrum ``lam``, all ``< 0``).

    Per mode, ``z = -lam h``: ``y+ = a y + g sqrt(h) ((1 - z c/3) U1 - (z c/3) U2/sqrt 3)``
    with ``a = 1 - z + z^2/2``, so its stationary variance is
    ``2 D h ((1 - z c/3)^2 + z^2 c^2/27) / (1 - a^2)``; for ``c = 3/2`` it is the OU value
    ``D / -lam`` to ``O(z^2)``, for other ``c`` off by ``O(z)``.

    Examples
    --------
    >>> lam = np.array([-0.7, -1.0])
    >>> ou = math.sqrt(np.mean(1e-4 / -lam))
    >>> abs(scheme_rms(lam, 1e-4, 0.05, 1.5) / ou - 1) < 1e-3
    True
    >>> scheme_rms(lam, 1e-4, 0.05, 0.5) / ou > 1.01
    True
    """
    z = -np.real(np.asarray(lam)) * h
    a = 1 - z + z * z / 2
    var = 2 * D * h * ((1 - z * c / 3) ** 2 + (z * c) ** 2 / 27) / (1 - a * a)
    return math.sqrt(float(np.mean(var)))


def _noise_stats(Y: np.ndarray, params: Params, D: float, dt: float, tool: str
                 ) -> dict[str, Any]:
    """rms deviation after the transient (states one time unit apart), its error by ten
    batch means, the OU prediction and the stationary value of the tool's scheme."""
    from twistkit.theory import robustness as R

    ms = np.mean(np.asarray(Y)[int(_NOISE_TRANSIENT):] ** 2, axis=1)
    batches = np.array([b.mean() for b in np.array_split(ms, 10)])
    rms = math.sqrt(float(ms.mean()))
    err = 0.5 * float(batches.std(ddof=1)) / math.sqrt(len(batches)) / rms
    lam = R.twisted_spectrum(params)
    pred = math.sqrt(R.noise_msd(lam, D))
    out: dict[str, Any] = {"rms": rms, "rms_error": err, "rms_theory": pred,
                           "z_theory": round((rms - pred) / err, 2),
                           "agree": bool(abs(rms - pred) <= 3 * err + 1e-3 * pred)}
    c = STAGE_NOISE.get(tool)
    if c is not None:  # a tool of known scheme: its own stationary value too
        own = scheme_rms(lam, D, dt, c)
        out.update(rms_scheme=own, stage_noise=c, z_scheme=round((rms - own) / err, 2),
                   agree_scheme=bool(abs(rms - own) <= 3 * err + 1e-3 * own))
    return out


def _deep(make: Callable[[RingCase], Any], case: RingCase) -> tuple[Any, float]:
    """``make(case)`` timed, on a thread with a large stack and recursion limit: the JiTC*DE
    tools walk the chain of window-sum helpers recursively (one level per node)."""
    box: dict[str, Any] = {}

    def work() -> None:
        try:
            box["out"] = _timed(partial(make, case))
        except BaseException as err:  # re-raised in the caller's thread
            box["err"] = err

    old_limit, old_stack = sys.getrecursionlimit(), threading.stack_size()
    sys.setrecursionlimit(max(old_limit, 40 * case.n + 10_000))
    threading.stack_size(_DEEP_STACK)
    try:
        th = threading.Thread(target=work)
        th.start()
        th.join()
    finally:
        threading.stack_size(old_stack)
        sys.setrecursionlimit(old_limit)
    if "err" in box:
        raise box["err"]
    return box["out"]


def _timed(fn: Callable[[], Any]) -> tuple[Any, float]:
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _run_case(name: str, quick: bool, repeats: int, which: dict[str, bool]) -> dict[str, Any]:
    case, params, spec = _case(name, quick)
    row: dict[str, Any] = {"case": name, "label": spec["label"], "n": params.n,
                           "t_end": case.t_end, "params": {**spec["params"]}}
    if "sigma" in row["params"] and row["params"]["sigma"]:
        row["params"]["sigma"] = "pi/3"
    tk_run = _twistkit_runner(case, params, spec)
    ref, tk_setup = _timed(tk_run)
    runners: dict[str, Callable[[], np.ndarray]] = {}
    peers: dict[str, dict[str, Any]] = {}
    for peer, (formulation, make) in spec["peers"].items():
        entry: dict[str, Any] = {"peer": peer, "formulation": formulation}
        peers[peer] = entry
        if not which.get(peer):
            entry["skipped"] = SKIP_MESSAGE
            continue
        try:
            with tempfile.TemporaryDirectory(prefix="twistkit-peer-") as tmp, \
                    contextlib.chdir(tmp):
                run, setup = _deep(make, case)
            runners[peer] = run
            entry["setup_s"] = round(setup, 3)
        except Exception as err:  # a peer that fails to build is reported, not fatal
            entry["error"] = f"{type(err).__name__}: {err}"[:300]
    tk_times: list[float] = []
    peer_times: dict[str, list[float]] = {p: [] for p in runners}
    outs: dict[str, Any] = {}
    for _ in range(max(1, repeats)):  # in turn, so that the load falls on all of them
        ref, dt = _timed(tk_run)
        tk_times.append(dt)
        for peer, run in runners.items():
            outs[peer], dt = _timed(run)
            peer_times[peer].append(dt)
    tk_med = statistics.median(tk_times)
    row["twistkit"] = {"setup_s": round(tk_setup, 3), "run_s": round(tk_med, 6),
                       "runs_s": [round(x, 6) for x in tk_times]}
    if spec["kind"] == "sde":
        row["twistkit"]["noise"] = _noise_stats(ref, params, case.extra["D"],
                                                case.extra["dt"], "twistkit")
    for peer, times in peer_times.items():
        entry = peers[peer]
        med = statistics.median(times)
        entry.update(run_s=round(med, 6), runs_s=[round(x, 6) for x in times],
                     ratio=float(f"{med / tk_med:.3g}"))
        if spec["kind"] == "sde":
            entry["noise"] = _noise_stats(outs[peer], params, case.extra["D"],
                                          case.extra["dt"], peer)
            entry["agree"] = entry["noise"]["agree"]
        else:
            diff = float(np.max(np.abs(np.asarray(outs[peer]) - ref)))
            entry.update(max_abs_diff=diff, agree=bool(diff <= AGREE))
    row["peers"] = list(peers.values())
    timed = [e for e in row["peers"] if "run_s" in e]
    if timed:
        best = min(timed, key=lambda e: e["run_s"])
        row["best_peer"] = best["peer"]
        row["ratio_best"] = best["ratio"]
    return row


def bench_peers(quick: bool = False, repeats: int = 3,
                cases: tuple[str, ...] | None = None) -> dict[str, Any]:
    """Run :data:`CASES` (``cases``: a subset) through twistkit and the installed peers.

    ``quick``: shorter runs (the second ``t_end`` of each case).  Without any peer the
    result is ``{"available": False, "message": SKIP_MESSAGE}``.
    """
    which = peers_available()
    if not any(which.values()):
        return {"available": False, "message": SKIP_MESSAGE}
    from twistkit.bench.timing import machine_info

    names = cases or tuple(CASES)
    machine = machine_info()
    rows = [_run_case(name, quick, repeats, which) for name in names]
    machine["loadavg_end"] = [round(x, 2) for x in os.getloadavg()]
    return {"available": True, "peers": which, "repeats": repeats, "agree_tol": AGREE,
            "machine": machine, "cases": rows}
