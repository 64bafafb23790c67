"""Acceptance measurements of ``twistkit design``: the optimum against a brute-force search
(a 41 x 41 lattice in (b1, b3), then a second one over the cells next to its best point)
with the model evaluations of each, and the simulations at each optimum (``--verify``).

Usage::

    python benchmarks/bench_design.py [--only NAME,...] [--no-verify] [--json FILE]

The brute-force search does not sample basins: for ``margin+basin`` it is the optimum of
the other requirements.  Each case prints the optimum, the brute-force optimum, their
relative difference in the objective, both evaluation counts and their ratio, and the
verification checks.
"""

from __future__ import annotations

import argparse
import json
import time

import twistkit as tk
from twistkit.design import (
    BasinBound,
    DesignProblem,
    NoiseBound,
    Objective,
    Requirements,
    VerifyOptions,
    brute_force,
    design,
    verify_design,
)

Q2 = DesignProblem(tk.Params(n=40, q=2, kappa=0.4))
Q1 = DesignProblem(tk.Params(n=40, q=1, kappa=0.25))
TUT = DesignProblem(tk.Params(n=40, q=2, kappa=0.15))

CASES = {
    "margin": (Q2, Requirements(margin=0.1), Objective()),
    "margin+delay (feasible)": (Q2, Requirements(margin=0.1, delay_max=1.5), Objective()),
    "margin+delay (infeasible)": (Q2, Requirements(margin=0.1, delay_max=1.75), Objective()),
    "noise": (Q2, Requirements(noise=NoiseBound(1e-3, 0.03)), Objective()),
    "r-max supercritical": (Q2, Requirements(r_max=0.2, b3_max=2.0), Objective(w=0.02)),
    "r-max subcritical": (Q2, Requirements(r_max=0.2, margin=0.05, b3_max=0.01),
                          Objective(w=0.02)),
    "min-controlled": (Q1, Requirements(margin=0.02, min_controlled="every"), Objective()),
    "margin+basin": (Q2, Requirements(margin=0.1, basin=BasinBound(0.9, "paper",
                                                                   max_samples=200)),
                     Objective()),
    "every:2 margin+delay+noise": (TUT, Requirements(controlled="every:2", margin=0.05,
                                                     delay_max=2.0,
                                                     noise=NoiseBound(1e-4, 0.025)),
                                   Objective()),
}


def one(name: str, verify: bool) -> dict:
    prob, req, obj = CASES[name]
    t0 = time.perf_counter()
    res = design(prob, req, obj)
    t_design = time.perf_counter() - t0
    breq = req
    if res.feasible and req.min_controlled is not None:
        import dataclasses

        breq = dataclasses.replace(req, min_controlled=None, controlled=res.controlled)
    elif req.min_controlled is not None:
        breq = req
    t0 = time.perf_counter()
    bf = brute_force(prob, breq, obj)
    t_brute = time.perf_counter() - t0
    row = {"case": name, "feasible": res.feasible, "b1": res.b1, "b3": res.b3,
           "controlled": res.controlled, "state": res.state, "objective": res.objective,
           "evaluations": res.n_evaluations, "brute_feasible": bf.feasible,
           "brute_b1": bf.b1, "brute_b3": bf.b3, "brute_objective": bf.objective,
           "brute_evaluations": bf.evaluations, "conflicts": res.conflicts,
           "design_s": round(t_design, 2), "brute_s": round(t_brute, 2)}
    if res.feasible and bf.feasible:
        row["objective_rel_diff"] = abs(res.objective - bf.objective) / abs(bf.objective)
    row["ratio"] = bf.evaluations / max(res.n_evaluations, 1)
    if verify and res.feasible:
        row["verify"] = verify_design(prob, req, res, VerifyOptions())
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--only", default=None)
    ap.add_argument("--no-verify", action="store_true")
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    names = list(CASES) if a.only is None else a.only.split(",")
    rows = []
    for name in names:
        row = one(name, not a.no_verify)
        rows.append(row)
        obj = "-" if row["objective"] is None else f"{row['objective']:.6g}"
        bobj = "-" if row["brute_objective"] is None else f"{row['brute_objective']:.6g}"
        print(f"{name}: feasible {row['feasible']} (brute {row['brute_feasible']}), "
              f"b1 {row['b1']}, b3 {row['b3']}, {row['controlled']}, {row['state']}, "
              f"objective {obj} vs brute {bobj} "
              f"(rel diff {row.get('objective_rel_diff', float('nan')):.2e}), "
              f"evaluations {row['evaluations']} vs {row['brute_evaluations']} "
              f"(x{row['ratio']:.1f}); {row['design_s']} s vs {row['brute_s']} s")
        for c in row["conflicts"]:
            print(f"    conflict: {c}")
        for k, v in (row.get("verify") or {}).items():
            if isinstance(v, dict):
                keep = {x: v[x] for x in ("measured", "predicted", "error", "interval",
                                          "count", "samples", "ok") if x in v}
                print(f"    verify {k}: {keep}")
        print(flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1, default=str)


if __name__ == "__main__":
    main()
