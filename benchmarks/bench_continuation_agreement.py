"""The dense and the matrix-free linear algebra of continuation on the same branches.

``python benchmarks/bench_continuation_agreement.py [N] [TOL]`` follows a modulated
(q = 2, sigma = 0, b3 = 0.5), an oscillating (q = 2, sigma = pi/3, b3 = 0.5) and a
subcritical (q = 1, sigma = 0, b3 = 0) branch of the KM on N nodes (default 2000) both ways,
with Newton's tolerance TOL (default 1e-12), and prints one JSON object: per case the
largest differences of r and of max Re lambda at the 21 user points, of the located events
and of the six leading eigenvalues at every user point of the bifurcating branch, with the
wall and CPU times of each path.
"""

from __future__ import annotations

import json
import os
import sys
import time

import numpy as np

import twistkit as tk
from twistkit.continuation import (
    ContinuationOptions,
    EventOptions,
    NewtonOptions,
    PseudoArclength,
    continuation,
)
from twistkit.continuation.linalg.dense import DenseLinearAlgebra
from twistkit.continuation.linalg.matrix_free import MatrixFreeLinearAlgebra
from twistkit.continuation.newton import solve_at
from twistkit.continuation.problem import RelativeEquilibriumProblem
from twistkit.theory import spectrum

CASES = {"modulated": (2, 0.0, 0.5), "oscillating": (2, np.pi / 3, 0.5),
         "subcritical": (1, 0.0, 0.0)}


def _pairs(lam: np.ndarray) -> np.ndarray:
    return np.sort_complex(lam.real + 1j * np.abs(lam.imag))


def case(n: int, name: str, tol: float) -> dict:
    q, sigma, b3 = CASES[name]
    b1q = float(spectrum.b1q(q, 0.4, sigma))
    lo, hi = (0.7 * b1q, 1.1 * b1q) if b3 else (b1q - 0.1, b1q + 0.2)
    at = tuple(round(lo + (hi - lo) * i / 20, 6) for i in range(21))
    prob = tk.KuramotoProblem(tk.Params(n=n, q=q, kappa=0.4, sigma=sigma, b3=b3),
                              backend="numpy")
    start, stop = (hi + 0.01, lo - 1e-3) if b3 else (lo - 1e-3, hi + 0.01)
    out: dict = {}
    res = {}
    for la in ("dense", "matrix-free"):
        opts = ContinuationOptions(start=start, stop=stop, events=EventOptions(at=at),
                                   newton=NewtonOptions(tol=tol, maxiter=16),
                                   linear_algebra=la)
        w, c = time.perf_counter(), time.process_time()
        res[la] = continuation(prob, PseudoArclength(), opts)
        out[f"{la}_wall_s"] = time.perf_counter() - w
        out[f"{la}_cpu_s"] = time.process_time() - c
    d, m = res["dense"], res["matrix-free"]
    def keyed(points):  # a value passed twice (a fold between) keeps both, by r
        out, seen = {}, {}
        for u in sorted(points, key=lambda u: (u.branch, u.value, u.r)):
            k = (u.branch, u.value)
            seen[k] = seen.get(k, -1) + 1
            out[(*k, seen[k])] = u
        return out

    pd, pm = keyed(d.points), keyed(m.points)
    common = sorted(set(pd) & set(pm))
    out["kinds"] = [b.kind for b in d.branches], [b.kind for b in m.branches]
    out["user_points"] = [len(pd), len(pm), len(common)]
    out["max_dr"] = max(abs(pd[k].r - pm[k].r) for k in common)
    out["max_dmax_re"] = max(abs(pd[k].max_re - pm[k].max_re) for k in common)
    out["stable_equal"] = all(pd[k].stable == pm[k].stable for k in common)
    out["events"] = [[e.kind, e.value] for e in d.events]
    pairs = zip(d.events, m.events, strict=False)
    out["max_devent"] = max((abs(a.value - b.value) for a, b in pairs), default=0.0)
    # leading eigenvalues of both linear algebras at the dense branch's user points
    rd = RelativeEquilibriumProblem(prob, "b1", d.branches[1].mode or q,
                                    linalg=DenseLinearAlgebra())
    rm = RelativeEquilibriumProblem(prob, "b1", d.branches[1].mode or q,
                                    linalg=MatrixFreeLinearAlgebra())
    br = d.branches[1]
    worst = 0.0
    for a in at:
        if not br.values.min() <= a <= br.values.max():
            continue
        i = int(np.argmin(np.abs(br.values - a)))
        c0 = 0.0 if br.speed is None else br.speed[i]
        x = solve_at(rd, np.append(br.states[i], c0), a, NewtonOptions(tol=tol, maxiter=16))
        if x is None:
            continue
        ld, lm = rd.spectrum(x, a).eigenvalues[:5], rm.spectrum(x, a).eigenvalues[:5]
        worst = max(worst, float(np.max(np.abs(_pairs(ld) - _pairs(lm)))))
    out["max_dleading5"] = worst
    return out


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
    tol = float(sys.argv[2]) if len(sys.argv) > 2 else 1e-12
    from threadpoolctl import threadpool_limits

    out = {"n": n, "tol": tol, "load_before": os.getloadavg()[0]}
    with threadpool_limits(limits=1, user_api="blas"):
        for name in CASES:
            out[name] = case(n, name, tol)
            print(name, json.dumps(out[name]), file=sys.stderr, flush=True)
    out["load_after"] = os.getloadavg()[0]
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
