"""The basin requirement: sampled initial states, decided by sequential Wilson intervals.

Batches of samples of :func:`twistkit.experiments.basin.run_basin` are drawn until the
Wilson interval of the fraction that reaches the chosen state, at the confidence level
asked for, lies above the bound (met) or below it (not met), or the samples run out
(undecided, counted as not met).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from scipy.stats import norm

from twistkit.design.linear import Counter
from twistkit.design.requirements import BasinBound, DesignProblem
from twistkit.experiments.basin import BasinOptions, run_basin
from twistkit.experiments.basin.classify import wilson_interval
from twistkit.experiments.basin.options import Sampling, Schedule

__all__ = ["BasinDecision", "sequential_basin"]


@dataclass(frozen=True)
class BasinDecision:
    """``met`` (``None``: undecided), the count reaching the state, the samples drawn and
    the Wilson interval ``(lo, hi)`` at the confidence level."""

    met: bool | None
    count: int
    samples: int
    lo: float
    hi: float

    def to_dict(self) -> dict[str, object]:
        return {"met": self.met, "count": self.count, "samples": self.samples,
                "fraction": self.count / self.samples if self.samples else None,
                "interval": [self.lo, self.hi]}


def sequential_basin(problem: DesignProblem, b1: float, b3: float, bound: BasinBound,
                     state: str, counter: Counter) -> BasinDecision:
    """Decide ``P(reach state) >= bound.p_min`` at the gains ``(b1, b3)`` (module docstring).

    ``state``: ``twisted`` (the q-twisted state) or the kind of the modulated state.

    Examples
    --------
    >>> import twistkit as tk
    >>> prob = DesignProblem(tk.Params(n=12, q=1, kappa=1 / 12))
    >>> dec = sequential_basin(prob, 1.0, 0.0, BasinBound(0.5, "gaussian:0.1", batch=10),
    ...                        "twisted", Counter())
    >>> dec.met, dec.samples
    (True, 10)
    """
    params = dataclasses.replace(problem.params, b1=float(b1), b3=float(b3))
    opts = BasinOptions(Sampling(samples=bound.max_samples, init=bound.init, seed=bound.seed),
                        Schedule(t_max=bound.t_max))
    z = float(norm.ppf(0.5 + bound.confidence / 2))
    count = done = 0
    lo, hi = 0.0, 1.0
    while done < bound.max_samples:
        idx = list(range(done, min(done + bound.batch, bound.max_samples)))
        res = run_basin(params, opts, indices=idx)
        counter.add("basin sample", len(idx))
        count += int(res.fraction(params.q, state)["count"])
        done += len(idx)
        lo, hi = wilson_interval(count, done, z)
        if lo >= bound.p_min:
            return BasinDecision(True, count, done, float(lo), float(hi))
        if hi < bound.p_min:
            return BasinDecision(False, count, done, float(lo), float(hi))
    return BasinDecision(None, count, done, float(lo), float(hi))
