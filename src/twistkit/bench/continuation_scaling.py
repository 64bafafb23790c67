"""Continuation that scales: the cost of matrix-free continuation against ``n``.

``twistkit benchmark --only continuation-scaling`` runs :func:`bench_continuation_scaling`:

* per ``n`` (default ``10^3 .. 10^6``), on the fig:5a4 branch of the KM (``q = 2``,
  ``kappa = 0.4``, ``sigma = 0``, ``b3 = 0.5``) near ``b1 = 0.45``: the wall and CPU time of
  one Newton iteration (Newton-GMRES at a neighbouring parameter) and of one continuation
  step (predictor, corrector, tangent and the estimate of the leading eigenvalues of the
  point, as the driver computes them for a traced point), with the GMRES iterations per
  solve and the operator products;
* the exponents ``a`` of the fits ``cost ~ n^a`` (least squares in log-log);
* the whole fig:5a4-type run at ``branch_n`` (default ``10^5``): twisted branch, switch,
  the modulated branch with 21 user points and their stability, in a fresh interpreter so
  that its peak RSS is its own;
* at ``n = 1000``, the same panel by continuation (``auto``: dense there) against a warm
  brute-force ``twistkit bifurcation`` panel of the same 21 gains, in the same run.

The machine may be shared: every timing is reported with the load average before it and
with the process CPU time beside the wall time.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["bench_continuation_scaling", "fig5a4_case", "scaling_report", "SCALING_NS"]

#: Sizes of the scaling fit.
SCALING_NS = (1000, 10_000, 100_000, 1_000_000)

_CASE = dict(q=2, kappa=0.4, sigma=0.0, b3=0.5)


def fig5a4_case() -> tuple[dict[str, Any], float, tuple[float, ...]]:
    """The fig:5a4 panel ``q = 2``: parameters, ``b1q`` and its 21 gains ``0.7 .. 1.1 b1q``.

    Examples
    --------
    >>> params, b1q, gains = fig5a4_case()
    >>> len(gains), round(b1q, 4)
    (21, 0.528)
    """
    from twistkit.theory import spectrum

    b1q = float(spectrum.b1q(2, 0.4, 0.0))
    gains = tuple(round(0.7 * b1q + 0.4 * b1q * i / 20, 6) for i in range(21))
    return dict(_CASE), b1q, gains


def _load() -> float:
    try:
        return round(os.getloadavg()[0], 2)
    except OSError:  # pragma: no cover
        return float("nan")


def _timed(fn):
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w0, time.process_time() - c0


def _scaling_row(n: int, steps: int) -> dict[str, Any]:
    import twistkit as tk
    from twistkit.continuation.base import NewtonOptions, StartPoint, StepControl
    from twistkit.continuation.linalg.matrix_free import MatrixFreeLinearAlgebra
    from twistkit.continuation.palc import PseudoArclength
    from twistkit.continuation.points import PointAnalysis
    from twistkit.continuation.problem import RelativeEquilibriumProblem

    prob = tk.KuramotoProblem(tk.Params(n=n, b1=0.45, **_CASE), backend="numpy")
    la = MatrixFreeLinearAlgebra()
    rep = RelativeEquilibriumProblem(prob, "b1", 2, linalg=la)
    newton = NewtonOptions()
    guess = np.append(np.append(0.78 * np.sin(4 * np.pi * rep.x_nodes), 0.0), 0.45)
    got = la.newton(rep, guess, NewtonOptions(maxiter=30))
    if not got.converged:
        raise RuntimeError(f"no modulated state found at n = {n}")
    y = got.y
    # one corrector at a neighbouring parameter: the cost of a Newton iteration
    moved = y.copy()
    moved[-1] = 0.44
    la.reset_stats()
    load = _load()
    res, wall, cpu = _timed(lambda: la.newton(rep, moved, newton))
    st = la.stats
    row: dict[str, Any] = {
        "n": n, "load_before": load,
        "newton_iterations": res.iterations,
        "newton_s_per_iteration": wall / res.iterations,
        "newton_cpu_s_per_iteration": cpu / res.iterations,
        "gmres_iterations_per_solve": st.krylov_iterations / max(st.solves, 1),
    }
    analysis = PointAnalysis(rep)

    class _Analyse:  # the driver's stop criterion: the spectrum (estimate) of every point
        def check(self, x: np.ndarray, p: float) -> str | None:
            with la.estimates():
                analysis.at(x, p)
            return None

    tangent = np.zeros(n + 2)
    tangent[-1] = -1.0
    la.reset_stats()
    load = _load()
    trace, wall, cpu = _timed(lambda: PseudoArclength().trace(
        rep, StartPoint(y[:-1], float(y[-1]), tangent),
        StepControl(ds=0.005, ds_max=0.005, max_steps=steps), newton, _Analyse()))
    st = la.stats
    taken = len(trace.points) - 1
    row.update({
        "steps": taken, "step_load_before": load,
        "step_s": wall / max(taken, 1), "step_cpu_s": cpu / max(taken, 1),
        "eig_products_per_step": st.eig_products / max(taken, 1),
        "newton_iterations_per_step": st.newton_iterations / max(taken, 1),
    })
    return row


def _exponent(ns: list[int], values: list[float]) -> float | None:
    if len(ns) < 2:
        return None
    return float(np.polyfit(np.log(ns), np.log(values), 1)[0])


_BRANCH = """
import json, sys, time
import twistkit as tk
from twistkit.bench.continuation_scaling import fig5a4_case
from twistkit.bench.scale import peak_rss_kb
from twistkit.continuation import ContinuationOptions, EventOptions, PseudoArclength, continuation
n, la = int(sys.argv[1]), sys.argv[2]
params, b1q, gains = fig5a4_case()
prob = tk.KuramotoProblem(tk.Params(n=n, **params), backend="numpy")
opts = ContinuationOptions(start=1.1 * b1q + 0.01, stop=0.7 * b1q - 1e-3,
                           events=EventOptions(at=gains), linear_algebra=la)
w0, c0 = time.perf_counter(), time.process_time()
res = continuation(prob, PseudoArclength(), opts)
wall, cpu = time.perf_counter() - w0, time.process_time() - c0
pts = [p for p in res.points if p.branch == 1]
print(json.dumps(dict(n=n, linear_algebra=res.params["linear_algebra"], wall_s=wall,
                      cpu_s=cpu, peak_rss_mb=peak_rss_kb() / 1024, user_points=len(pts),
                      stable=[bool(p.stable) for p in pts], r=[p.r for p in pts],
                      events=[[e.kind, e.value] for e in res.events])))
"""


def _branch_run(n: int, linear_algebra: str, timeout: float) -> dict[str, Any]:
    """The fig:5a4-type run in a fresh interpreter (its own peak RSS)."""
    load = _load()
    w0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", _BRANCH, str(n), linear_algebra],
                          capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0:
        return {"n": n, "error": (proc.stderr.strip().splitlines() or ["?"])[-1]}
    out = json.loads(proc.stdout)
    out["process_wall_s"] = time.perf_counter() - w0  # with the interpreter's start
    out["load_before"] = load
    return out


def _bifurcation_panel(n: int, gains: tuple[float, ...], timeout: float) -> dict[str, Any]:
    """A warm brute-force ``twistkit bifurcation`` panel (the second of two calls, each into
    a store of its own, so that nothing is resumed)."""
    import tempfile

    from twistkit.bench.timing import cli_json

    args = ["bifurcation", "--n", str(n), "--q", "2", "--kappa", "0.4", "--b3", "0.5",
            "--b1", ",".join(f"{g:g}" for g in gains), "--no-progress"]
    with tempfile.TemporaryDirectory() as tmp:
        # the first call warms the numba cache and the imports
        cli_json([*args, "--out", str(Path(tmp) / "a")], timeout=timeout)
        load = _load()
        w0 = time.perf_counter()
        cli_json([*args, "--out", str(Path(tmp) / "b")], timeout=timeout)
    return {"n": n, "wall_s": time.perf_counter() - w0, "load_before": load}


def bench_continuation_scaling(ns: tuple[int, ...] = SCALING_NS, *, steps: int = 4,
                               branch_n: int | None = 100_000, panel: bool = True,
                               timeout: float = 900) -> dict[str, Any]:
    """The scaling of matrix-free continuation (module docstring).

    Parameters
    ----------
    ns : tuple of int
        Sizes of the per-iteration and per-step costs.
    steps : int
        Continuation steps timed per size.
    branch_n : int or None
        Size of the whole fig:5a4-type run (``None``: skipped).
    panel : bool
        Time the n = 1000 panel by continuation against ``twistkit bifurcation``.
    timeout : float
        Seconds allowed to each subprocess.

    Returns
    -------
    dict
        ``date``, ``machine`` (:func:`~.timing.machine_info`), ``rows`` (one per ``n``),
        ``exponent_newton``, ``exponent_step``, ``branch`` and ``panel``.

    Examples
    --------
    >>> out = bench_continuation_scaling((500, 1000), steps=1, branch_n=None, panel=False)
    >>> [r["n"] for r in out["rows"]], out["exponent_step"] is not None
    ([500, 1000], True)
    """
    from threadpoolctl import threadpool_limits

    from twistkit.bench.timing import machine_info

    machine = machine_info()
    rows = []
    with threadpool_limits(limits=1, user_api="blas"):
        for n in ns:
            rows.append(_scaling_row(int(n), steps))
    nn = [r["n"] for r in rows]
    out: dict[str, Any] = {
        "date": time.strftime("%Y-%m-%d", time.gmtime()), "machine": machine,
        "case": dict(_CASE), "rows": rows,
        "exponent_newton": _exponent(nn, [r["newton_cpu_s_per_iteration"] for r in rows]),
        "exponent_step": _exponent(nn, [r["step_cpu_s"] for r in rows]),
        "exponent_basis": "process CPU time (the machine may be shared)",
    }
    if branch_n is not None:
        out["branch"] = _branch_run(int(branch_n), "matrix-free", timeout)
    if panel:
        _, _, gains = fig5a4_case()
        # alternate: continuation, bifurcation, continuation (best of the two)
        a = _branch_run(1000, "auto", timeout)
        b = _bifurcation_panel(1000, gains, timeout)
        c = _branch_run(1000, "auto", timeout)
        best = min((x for x in (a, c) if "wall_s" in x), key=lambda x: x["wall_s"],
                   default=a)
        ok = "wall_s" in best
        out["panel"] = {"continuation": best, "bifurcation": b,
                        "speedup": b["wall_s"] / best["wall_s"] if ok else None,
                        "speedup_process": (b["wall_s"] / best["process_wall_s"]) if ok
                        else None}
    return out


def _n_tex(n: int) -> str:
    k = int(round(np.log10(n))) if n > 0 else 0
    return f"$10^{{{k}}}$" if 10 ** k == n else f"{n}"


def _g(x: Any, digits: int = 2) -> str:
    return "-" if x is None else f"{float(x):.{digits}g}"


def scaling_report(res: dict[str, Any]) -> str:
    """Markdown of a :func:`bench_continuation_scaling` result: the table of costs per
    ``n``, the fitted exponents, the whole run at ``branch_n`` and the ``n = 1000`` panel
    against ``twistkit bifurcation`` (the parts present in ``res``).

    Examples
    --------
    >>> row = dict(n=1000, load_before=1.0, newton_s_per_iteration=0.003,
    ...            newton_cpu_s_per_iteration=0.003, gmres_iterations_per_solve=12.0,
    ...            step_s=0.16, step_cpu_s=0.16, eig_products_per_step=327.0)
    >>> text = scaling_report({"rows": [row], "exponent_newton": None, "exponent_step": None})
    >>> text.splitlines()[2]
    '| $10^{3}$ | 0.003 | 0.003 | 12 | 0.16 | 0.16 | 327 | 1 |'
    """
    lines = ["| $n$ | Newton iteration (wall s) | (CPU s) | GMRES iterations per solve "
             "| step with eigenvalue estimate (wall s) | (CPU s) | operator products per "
             "step | load before |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in res.get("rows", []):
        lines.append(
            f"| {_n_tex(int(r['n']))} | {_g(r['newton_s_per_iteration'])} "
            f"| {_g(r['newton_cpu_s_per_iteration'])} "
            f"| {r['gmres_iterations_per_solve']:.3g} | {_g(r['step_s'])} "
            f"| {_g(r['step_cpu_s'])} | {r['eig_products_per_step']:.0f} "
            f"| {r['load_before']:g} |")
    out = ["\n".join(lines)]
    en, es = res.get("exponent_newton"), res.get("exponent_step")
    if en is not None and es is not None:
        out.append(f"Fitted exponents $a$ of cost $\\propto n^a$ (least squares in log-log, "
                   f"{res.get('exponent_basis', 'CPU time')}): {en:.2f} per Newton "
                   f"iteration, {es:.2f} per step.")
    br = res.get("branch")
    if br is not None:
        if "error" in br:
            out.append(f"The whole fig:5a4-type run at $n$ = {br['n']} failed: {br['error']}")
        else:
            on = sum(br.get("stable", []))
            out.append(
                f"The whole fig:5a4-type run at $n$ = {_n_tex(int(br['n']))} "
                f"(`{br['linear_algebra']}`: twisted branch, switch, the modulated branch "
                f"with {br['user_points']} user points on it, {on} of them stable; events: "
                + ", ".join(f"{k} at {v:.6g}" for k, v in br.get("events", []))
                + f") took {br['wall_s']:.1f} s of wall time in its process "
                f"({br['cpu_s']:.1f} s of CPU time; {br['process_wall_s']:.1f} s with the "
                f"interpreter's start), with a peak resident memory of "
                f"{br['peak_rss_mb']:.0f} MB (load average {br['load_before']:g} before it).")
    pan = res.get("panel")
    if pan is not None and pan.get("speedup") is not None:
        c, b = pan["continuation"], pan["bifurcation"]
        out.append(
            f"At $n$ = 1000 the fig:5a4 panel by continuation ({c['user_points']} user "
            f"points on the modulated branch with their stability, "
            f"`{c['linear_algebra']}`) took {c['wall_s']:.1f} s in its process "
            f"({c['process_wall_s']:.1f} s with the interpreter's start); a warm `twistkit "
            f"bifurcation` panel of the same gains took {b['wall_s']:.1f} s in the same run "
            f"(a command, with its interpreter's start): {pan['speedup']:.1f} and "
            f"{pan['speedup_process']:.1f} times "
            "faster.")
    return "\n\n".join(out) + "\n"
