"""The benchmark's report: Markdown tables of a :func:`~twistkit.bench.benchmark.run_benchmarks`
result (:func:`write_report`) and its figure (:func:`plot_rhs`)."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["write_report", "plot_rhs"]


def _num(x: Any, fmt: str) -> str:
    """``x`` formatted, or ``-`` for a figure that was not measured (None or NaN)."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return format(x, fmt)


def write_report(res: dict[str, Any], md_path: str | os.PathLike | None = None,
                 png_path: str | os.PathLike | None = None) -> str:
    """Markdown tables of a :func:`run_benchmarks` result (and the log-log rhs plot)."""
    from twistkit.io import write_text_atomic

    lines = []
    m = res["machine"]
    kin = res.get("kernels", {})
    load_end = m.get("loadavg_end")
    lines += ["## Measured results", "",
              f"Machine: {m['cpu']}, {m['cores']} cores, load average {m['loadavg']} at the "
              f"start" + (f" and {load_end} at the end" if load_end else "") + f"; Python "
              f"{m['python']}, NumPy {m['numpy']}, SciPy {m['scipy']}, numba {m['numba']}.  "
              f"numba threads: {kin.get('threads')} (threading layer "
              f"{kin.get('threading_layer')}), SVML: {'on' if kin.get('svml') else 'off'}"
              + (f", sin/cos: {kin['sincos']}" if kin.get("sincos") else "")
              + (f", {kin['vector_bits']}-bit vectors" if kin.get("vector_bits") else "")
              + (f", parallel above n = {kin['parallel_threshold']}"
                 if kin.get("parallel_threshold") else "")
              + ".  Every figure behind a goal is the median of the runs named in the goal "
              "table, taken in turn with what it is compared against (the machine may be "
              "shared); each section gives the load averages at its end.", ""]
    later = res.get("sections_measured") or {}
    if later:
        lines += ["Sections measured in a later run, each with its own load line: " + "; ".join(
            f"{name} on {info.get('date')} (load average {info.get('loadavg')} at the start, "
            f"{info.get('loadavg_end')} at the end)" for name, info in later.items())
                  + ".", ""]
    if res.get("goals"):
        lines += ["### Goals", "", "| goal | target | measured | runs | met |",
                  "|---|---:|---:|---|:---:|"]
        for g in res["goals"]:
            x = g["measured"]
            mark = "-" if g["met"] is None else ("met" if g["met"] else "**not met**")
            k = g.get("runs")
            how = (f"{g.get('statistic') or 'median'} of {k}" if k
                   else g.get("statistic") or "-")
            lines.append(f"| {g['what']} | {g['sense']} {g['target']:g} | "
                         f"{'not measured' if x is None else f'{x:g}'} | {how} | {mark} |")
        lines.append("")
        fl = res.get("rhs_floor_ns_per_osc")
        if fl:
            lines += [f"The ring rhs's floor at n = {fl['n']:.0e}, from its traffic and this "
                      f"machine's memory bandwidth (item (i)): {fl['one_core']:.2f} ns per "
                      f"oscillator on one core, {fl['threads']:.2f} ns with "
                      f"{fl['thread_count']} threads.", ""]
    lines += _floor_lines(res.get("rhs_floor"))
    lines += _peer_lines(res.get("peers")) + _cli_cost_lines(res.get("cli_cost"))
    lines += ["### (a) Right-hand side, ns per oscillator per evaluation", "",
              "| n | ring numpy | ring numba | ring numba, 1 core | complete numpy | "
              "complete numba | complete numba, 1 core |",
              "|---:|---:|---:|---:|---:|---:|---:|"]
    table: dict[int, dict[str, float]] = {}
    for r in res["rhs"]:
        table.setdefault(r["n"], {})[f"{r['graph']} {r['backend']}"] = r["ns_per_osc"]
    for r in res.get("rhs_single_core", []):
        table.setdefault(r["n"], {})[f"{r['graph']} {r['backend']} 1"] = r["ns_per_osc"]
    for n, d in sorted(table.items()):
        cells = [d.get(k) for k in ("ring numpy", "ring numba", "ring numba 1",
                                    "complete numpy", "complete numba", "complete numba 1")]
        lines.append(f"| {n:.0e} | " + " | ".join("-" if c is None else f"{c:.2f}"
                                                  for c in cells) + " |")
    p = res["paper_run"]
    lines += ["", "### (b) The paper's run (n = 1000, t = 1000, q = 2, kappa = 0.4, sigma = 0, "
              "b1 = 0.55, b3 = 0.5; rtol 1e-10, atol 1e-12)", "",
              "| implementation | wall s | rhs evaluations |", "|---|---:|---:|",
              f"| twistkit dop853-numba (compiled integrator + kernels) | {p['paper_run_s']:.3f} "
              f"| {p['paper_run_nfev']} |",
              f"| twistkit, SciPy DOP853 + numba rhs | {p['scipy_dop853_numba_rhs_s']:.3f} | |",
              f"| twistkit, SciPy DOP853 + NumPy rhs | {p['scipy_dop853_numpy_rhs_s']:.3f} | |",
              f"| baseline: plain NumPy + SciPy DOP853, u-state | {p['baseline_run_s']:.3f} | "
              f"{p['baseline_nfev']} |", "",
              f"Speed-up against the baseline: **{p['ratio_vs_baseline']:.1f}x**; final phases "
              f"agree to {p['max_abs_diff_vs_baseline']:.1e}; final max deviation "
              f"{p['max_deviation']:.1e}."]
    h = res.get("hard_case")
    if h and "warm_s" in h:
        lines += ["", "### (g) The hard case (n = 1000, t = 1000, q = 2, kappa = 0.4, "
                  "sigma = pi/3, b1 = 0.255, b3 = 0.5; rtol 1e-9, atol 1e-11)", "",
                  "| run | wall s | rhs evaluations | speed-up |", "|---|---:|---:|---:|",
                  f"| twistkit {h['method']}, warm process | {h['warm_s']:.3f} | {h['nfev']} | "
                  f"{h['ratio_warm']:.1f}x |",
                  f"| one `twistkit simulate` call (its `wall_s`) | {h['cli_wall_s']:.3f} | | "
                  f"{h['ratio_cli']:.1f}x |",
                  f"| the same call, whole process | {h['cli_process_s']:.2f} | | |",
                  f"| baseline: plain NumPy + SciPy DOP853 | {h['baseline_s']:.3f} | "
                  f"{h['baseline_nfev']} | 1x |", "",
                  f"{h['ns_per_osc_eval']:.1f} ns per oscillator per evaluation; first-call "
                  f"overhead {h['first_call_overhead_s']:.3f} s; evaluations "
                  f"{h['nfev_ratio_vs_baseline']:.3f} of the baseline's; final phases agree to "
                  f"{h['max_abs_diff_vs_baseline']:.1e}."]
    c = res.get("cold_start")
    if c and "cold_s" in c:
        lines += ["", "### (h) Cold start (fresh interpreter each; `NUMBA_CACHE_DIR` empty for "
                  "the first call)", "", "| call | process wall s |", "|---|---:|",
                  f"| first `twistkit simulate` (n = 1000, t = {c['t_end']:g}), empty cache"
                  + (" (reference path, background warm-up)"
                     if c.get("cold_fallback") else "") + f" | {c['cold_s']:.2f} |",
                  f"| the background warm-up, done after | "
                  f"{_num(c.get('background_warmup_s'), '.2f')} |",
                  f"| the same call, cache filled | {c['warm_s']:.2f} |",
                  f"| first call with `TWISTKIT_COLD_START=compile`, empty cache | "
                  f"{_num(c.get('cold_compile_s'), '.2f')} |",
                  f"| `twistkit warmup` (install step), empty cache | "
                  f"{_num(c.get('warmup_s'), '.2f')} |",
                  f"| first `twistkit simulate` after it | "
                  f"{_num(c.get('first_after_warmup_s'), '.2f')} |",
                  f"| `twistkit --help` | {c['help_s']:.3f} |"]
    k = res["kuramoto"]
    lines += ["", "### (c) Uncontrolled problem against the `kuramoto` package", ""]
    if k.get("available"):
        lines += [f"Tolerances: {k['tolerances']}.", "",
                  "| n | t | twistkit s | kuramoto s | ratio | per-evaluation ratio | "
                  "max abs diff of final phases |", "|---:|---:|---:|---:|---:|---:|---:|"]
        for r in k["runs"]:
            lines.append(f"| {r['n']} | {r['t_end']:g} | {r['twistkit_s']:.4f} | "
                         f"{r['kuramoto_s']:.2f} | {r['ratio']:.0f}x | "
                         f"{r['per_eval_ratio']:.0f}x | {r['max_abs_diff_final']:.1e} |")
    else:
        lines.append(k.get("message", "not available"))
    lines += ["", "### (d) Reproduction wall times", ""]
    rep = res["reproduce"]
    if rep.get("runs"):
        lines += ["| mode | numba cache | wall s |", "|---|---|---:|"] + [
            f"| {r['mode']} | {r.get('cache', 'warm')} | {r['wall_s']:.1f} |"
            for r in rep["runs"]]
    else:
        lines.append(rep.get("message", "not available"))
    lines += ["", "### (e) Sweep throughput", ""]
    sw = res["sweep"]
    if sw.get("available") and sw.get("runs"):
        lines += ["| workers | wall s | points/s |", "|---:|---:|---:|"] + [
            f"| {r['workers']} | {r['wall_s']} | {r['points_per_s']} |" for r in sw["runs"]]
        if "ratio" in sw:
            lines.append(f"\nThroughput ratio: {sw['ratio']}.")
        for key, name in (("long", "long points"), ("short", "short points")):
            part = sw.get(key)
            if part:
                lines.append(f"\n{name.capitalize()}: {part['points']} points of about "
                             f"{part['point_s']:.3g} s; 1 worker {part['t1_s']:.2f} s, 2 workers "
                             f"{part['t2_s']:.2f} s; ratio {part['ratio']:.2f}.")
    else:
        lines.append(sw.get("message", "not available"))
    bw = res.get("bandwidth")
    if bw:
        tr = bw["traffic_bytes_per_node"]
        measured = {"one_core": res.get("rhs_ns_per_osc_single_core", {}).get(str(bw["n"])),
                    "threads": res.get("rhs_ns_per_osc", {}).get(str(bw["n"]))}
        lines += ["", f"### (i) Memory bandwidth (rows of n = {bw['n']:.0e}) and the ring "
                  "rhs's floor", "",
                  f"The ring rhs moves, per node and evaluation, {tr['read']} B read, "
                  f"{tr['write']} B written and {tr['update']} B updated in place "
                  "(`twistkit.bench.bandwidth`); the floor is the sum of each over its "
                  "bandwidth.", "",
                  "| | threads | read GB/s | write GB/s | update GB/s | floor ns/osc | "
                  "rhs measured ns/osc |", "|---|---:|---:|---:|---:|---:|---:|"]
        for key, name in (("one_core", "one core"), ("threads", "default threads")):
            b = bw[key]
            lines.append(f"| {name} | {b['threads']} | {b['read']:.1f} | {b['write']:.1f} | "
                         f"{b['update']:.1f} | {bw['floor_ns_per_osc'][key]:.2f} | "
                         f"{_num(measured[key], '.2f')} |")
    mem = res["memory"]
    lines += ["", "### (f) Memory and wall time of a large ring run", ""]
    if "nsteps" not in mem:
        lines.append(f"failed: {mem.get('error', 'not measured')}")
    elif "error" in mem:
        lines.append(f"failed: {mem['error']}")
    else:
        lines += ["| n | t | wall s | steps | rhs evals | ns/osc/eval | peak RSS MB | "
                  "bytes/osc |", "|---:|---:|---:|---:|---:|---:|---:|---:|",
                  f"| {mem['n']:.0e} | {mem['t_end']:g} | {mem['wall_s']} | {mem['nsteps']} | "
                  f"{mem['nfev']} | {mem['ns_per_osc_eval']} | {mem['peak_rss_mb']} | "
                  f"{mem['bytes_per_osc']} |"]
        if len(mem.get("wall_all", [])) > 1:
            lines.append(f"\nBest of {len(mem['wall_all'])} runs (wall s: "
                         + ", ".join(f"{w:g}" for w in mem["wall_all"]) + ").")
    lines.append("")
    text = "\n".join(lines)
    if png_path is not None:
        plot_rhs(res["rhs"], png_path, res.get("rhs_single_core"), res.get("goals"))
    if md_path is not None:
        write_text_atomic(md_path, text)
    return text


def _floor_lines(fl: dict[str, Any] | None) -> list[str]:
    """Item (i): both designs of the ring rhs against their traffic floors."""
    if not fl or "one_core" not in fl:
        return []
    tr = fl["traffic_bytes_per_node"]
    lines = [f"### (i) The ring rhs at n = {fl['n']:.0e} against its traffic floor", "",
             f"Medians of {fl['rounds']} rounds taken in turn (bandwidth, then each design); "
             f"ratios are medians of the rounds' ratios; load average {fl.get('load')} at the "
             f"end.  Stored: {fl['designs']['stored']} "
             f"({sum(tr['stored'].values())} B per node); recompute: "
             f"{fl['designs']['recompute']} ({sum(tr['recompute'].values())} B per node).", "",
             "| | threads | stored ns/osc | its floor | ratio | recompute ns/osc | its floor "
             "| ratio | faster |", "|---|---:|---:|---:|---:|---:|---:|---:|---|"]
    for key, name in (("one_core", "one core"), ("threads", "default threads")):
        p = fl[key]
        lines.append(f"| {name} | {p['threads']} | {p['stored_ns']:.2f} | {p['floor_ns']:.2f} | "
                     f"{p['ratio_stored']:.2f} | {p['recompute_ns']:.2f} | "
                     f"{p['recompute_floor_ns']:.2f} | {p['ratio_recompute']:.2f} | "
                     f"{p['faster']} |")
    return lines + [""]


def _peer_lines(peers: dict[str, Any] | None) -> list[str]:
    """Item (k): one row per case and tool, setup and run apart, ratios and agreement."""
    if not peers:
        return []
    lines = ["### (k) Against the peers (JiTCODE, JiTCDDE, JiTCSDE, diffrax)", ""]
    if not peers.get("available"):
        return lines + [peers.get("message", "not run"), ""]
    m = peers.get("machine")
    if m:
        lines += [f"Machine: {m['cpu']}, {m['cores']} cores, load average {m['loadavg']} at "
                  f"the start and {m.get('loadavg_end')} at the end.", ""]
    lines += [f"Runs are medians of {peers.get('repeats')} runs taken in turn with "
              "twistkit's (warm, in this process); setup is code generation and "
              "compilation (twistkit: the first call, which loads the compiled kernels).  "
              f"Final states agree when within {peers.get('agree_tol', 1e-6):g} of "
              "twistkit's; for the noise, when the rms deviation is within three standard "
              "errors of the Ornstein-Uhlenbeck prediction; \"own scheme\" compares it with "
              "the stationary value of the tool's scheme at its step (a scheme's weak error "
              "shows there).", "",
              "| case | tool (formulation) | setup s | run s | run / twistkit's | agreement |",
              "|---|---|---:|---:|---:|---|"]
    for row in peers.get("cases", []):
        tk = row["twistkit"]
        what = f"{row['label']}, n = {row['n']}, t = {row['t_end']:g}"
        if row.get("load"):
            what += f" (load average {row['load']} at its end)"
        lines.append(f"| {what} | twistkit | {tk['setup_s']:.2f} | {tk['run_s']:.3f} | 1 | "
                     f"{_noise_text(tk.get('noise'))} |")
        for e in row["peers"]:
            tool = f"{e['peer']} ({e['formulation']})"
            if "run_s" not in e:
                lines.append(f"| | {tool} | - | - | - | {e.get('skipped') or e.get('error')} |")
                continue
            agree = (_noise_text(e["noise"]) if "noise" in e else
                     f"{'yes' if e['agree'] else '**no**'} ({e['max_abs_diff']:.1e})")
            lines.append(f"| | {tool} | {e['setup_s']:.1f} | {e['run_s']:.3f} | "
                         f"{e['ratio']:.1f}x | {agree} |")
    for row in peers.get("cases", []):
        more = row.get("runs_of_this_case")
        if more:
            lines += ["", f"The {row['label']} case was measured {len(more)} times (each the "
                      "median of its runs taken in turn); best peer's run / twistkit's: "
                      + ", ".join(f"{r['ratio']:g} (load average {r['loadavg'][0]:g} at the "
                                  "start)" for r in more) + "."]
    return lines + [""]


def _noise_text(noise: dict[str, Any] | None) -> str:
    if not noise:
        return ""
    ok = "yes" if noise["agree"] else "**no**"
    text = (f"{ok}: rms {noise['rms']:.5g} +- {noise['rms_error']:.2g}, "
            f"theory {noise['rms_theory']:.5g}")
    if "rms_scheme" in noise:
        own = "yes" if noise["agree_scheme"] else "**no**"
        text += (f"; own scheme (stage noise {noise['stage_noise']:g}) "
                 f"{noise['rms_scheme']:.5g}: {own}")
    return text


def _cli_cost_lines(cost: dict[str, Any] | None) -> list[str]:
    """Item (j): the tiny call against the imports, and its top importers."""
    if not cost or "tiny_s" not in cost:
        return []
    lines = ["### (j) The CLI's per-call cost", "",
             f"`twistkit {cost['args']}` against `python -c \"{cost['baseline']}\"`, fresh "
             f"interpreters, {cost['repeats']} of each taken in turn (medians; load average "
             f"{cost.get('loadavg')}): {cost['tiny_s']:.3f} s against {cost['imports_s']:.3f} s, "
             f"**{cost['beyond_imports_s']:.3f} s** beyond the imports.", ""]
    top = cost.get("top_importers") or []
    if top:
        lines += ["| import (of the tiny call) | imported by | cumulative ms |", "|---|---|---:|"]
        lines += [f"| {r['module']} | {r['imported_by'] or '-'} | {r['cumulative_ms']:.1f} |"
                  for r in top]
        lines.append("")
    return lines


def plot_rhs(rows: list[dict[str, Any]], path: str | os.PathLike,
             single: list[dict[str, Any]] | None = None,
             goal_rows: list[dict[str, Any]] | None = None) -> None:
    """The benchmark's figure: rhs cost against n, and (with ``goal_rows``) the goals.

    Left: ns per oscillator per rhs evaluation against n (log n), NumPy and numba, ring and
    complete graph, the default thread count and (``single``) one core, with the 3 and 5 ns
    goals.  Right: each goal's figure as a multiple of its target, oriented so that 1 or
    more means met.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from twistkit.io import atomic_path

    ncols = 2 if goal_rows else 1
    fig, axes = plt.subplots(1, ncols, figsize=(6.2 * ncols, 4.4), squeeze=False)
    ax = axes[0, 0]
    series = [(rows, "numpy", "o--", ""), (rows, "numba", "s-", ""),
              (single or [], "numba", "^:", ", 1 core")]
    for graph, color in (("ring", "C0"), ("complete", "C1")):
        for src, backend, style, tag in series:
            sel = [r for r in src if r["graph"] == graph and r["backend"] == backend]
            if not sel:
                continue
            threads = sel[0].get("threads")
            label = f"{graph}, {backend}{tag}"
            if backend == "numba" and not tag and threads:
                label += f" ({threads} thread{'s' if threads != 1 else ''})"
            n = np.array([r["n"] for r in sel], dtype=float)
            ax.semilogx(n, [r["ns_per_osc"] for r in sel], style, color=color,
                        alpha=0.55 if backend == "numpy" else 1.0, label=label)
    ax.axhline(3.0, color="green", lw=0.8, ls="--", label="goal, both cores (3 ns)")
    ax.axhline(5.0, color="gray", lw=0.8, ls="--", label="goal, one core (5 ns)")
    ax.set_yscale("log")
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi * 8)  # room for the legend above the curves
    ax.set_xlabel("n (oscillators)")
    ax.set_ylabel("ns per oscillator per rhs evaluation")
    ax.set_title("right-hand side cost")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6.5, ncol=2, loc="upper center")
    if goal_rows:
        ax2 = axes[0, 1]
        sel = [g for g in goal_rows if g["measured"] not in (None, 0)]
        # a "<=" figure at or below zero (a difference) is met by any margin: drawn at 10
        score = [min((g["measured"] / g["target"]) if g["sense"] == ">=" else
                     (g["target"] / g["measured"] if g["measured"] > 0 else 10.0), 10.0)
                 for g in sel]
        y = np.arange(len(sel))[::-1]
        ax2.barh(y, score, color=["C2" if g["met"] else "C3" for g in sel])
        ax2.axvline(1.0, color="k", lw=1)
        ax2.set_yticks(y)
        ax2.set_yticklabels([g["what"] for g in sel], fontsize=6.5)
        ax2.set_xscale("log")
        from matplotlib.ticker import FormatStrFormatter, NullFormatter

        ax2.xaxis.set_major_formatter(FormatStrFormatter("%g"))
        ax2.xaxis.set_minor_formatter(NullFormatter())
        ax2.set_xlabel("figure relative to the goal (>= 1: met)")
        ax2.set_title("goals (green: met)")
        ax2.grid(True, axis="x", which="both", alpha=0.3)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
