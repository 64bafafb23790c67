"""Simulations at the optimum of a design, beside its predictions.

:func:`verify_design` measures what the certificate predicts: the slowest decay rate (a
deterministic run near the twisted state, without noise or delay), the amplitude ``r`` of
the state reached below the critical gain, the stationary rms deviation under the noise
asked for (several seeds), the decay with the largest delay allowed, and the basin
fraction on fresh samples.  Each check reports the measured value, the prediction, the
tolerance and whether it holds.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from twistkit.design.basin import sequential_basin
from twistkit.design.linear import Counter
from twistkit.design.requirements import DesignProblem, Requirements
from twistkit.design.result import DesignResult
from twistkit.design.simulation import decay_rate, noisy_rms, settled_r
from twistkit.errors import ParameterError

__all__ = ["VerifyOptions", "verify_design", "MIN_RATE"]

#: Smallest decay rate that is measured (a slower one needs runs of more than ``25 / rate``).
MIN_RATE = 1e-4


@dataclass(frozen=True)
class VerifyOptions:
    """Tolerances and sizes of the verification (validated on construction).

    Parameters
    ----------
    rate_rtol : float
        Relative tolerance of the measured decay rate, ``> 0``.
    r_atol : float
        Absolute tolerance of the measured amplitude ``r``, ``> 0``.
    rms_rtol : float
        Relative tolerance of the measured rms deviation under noise, ``> 0``.
    seeds : int
        Noisy runs averaged for the rms, ``>= 1``.
    basin_samples : int
        Fresh initial states for the basin fraction, ``>= 1``.
    seed : int
        Seed of the deterministic runs' small initial perturbation.

    Examples
    --------
    >>> VerifyOptions().rate_rtol
    0.02
    """

    rate_rtol: float = 0.02
    r_atol: float = 1e-3
    rms_rtol: float = 0.05
    seeds: int = 4
    basin_samples: int = 100
    seed: int = 1

    def __post_init__(self) -> None:
        for name in ("rate_rtol", "r_atol", "rms_rtol"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and v > 0):
                raise ParameterError(name, v, f"{name} > 0")
        for name in ("seeds", "basin_samples"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ParameterError(name, v, f"an integer {name} >= 1")


def _check(measured: float, predicted: float, tol: float, relative: bool) -> dict[str, Any]:
    err = abs(measured - predicted) / (abs(predicted) if relative else 1.0)
    return {"measured": measured, "predicted": predicted,
            "error": err, "tolerance": tol, "relative": relative, "ok": bool(err <= tol)}


def _delayed_rate(problem: DesignProblem, result: DesignResult, tau: float) -> float | None:
    """Minus the rightmost root of the delayed loop (Lambert W) with every node controlled;
    ``None`` for partial control."""
    from twistkit.design.linear import TwistedLinear
    from twistkit.theory.robustness import delay_abscissa

    if result.controlled.strip() != "all" or result.b1 is None:
        return None
    lin = TwistedLinear(problem.params, problem.graph, problem.cl)
    return -delay_abscissa(lin.a, result.b1, tau)


def verify_design(problem: DesignProblem, requirements: Requirements, result: DesignResult,
                  options: VerifyOptions | None = None) -> dict[str, Any]:
    """The checks of the module docstring at ``result``'s optimum (a feasible design).

    Parameters
    ----------
    problem : DesignProblem
        The design problem ``result`` was found for.
    requirements : Requirements
        Its requirements: they choose the checks (delay, noise, basin).
    result : DesignResult
        A feasible design, with its certificate of predictions.
    options : VerifyOptions, optional
        Tolerances and sizes; the defaults unless given.

    Returns
    -------
    dict
        ``decay_rate``, ``r``, ``rms``, ``delayed_decay_rate``, ``basin`` (those that
        apply), each with ``measured``, ``predicted``, ``error``, ``tolerance`` and ``ok``;
        ``ok`` overall and the ``simulations`` run.

    Raises
    ------
    ParameterError
        For an infeasible design.

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.design import design
    >>> prob = DesignProblem(tk.Params(n=20, q=1, kappa=0.4))
    >>> req = Requirements(margin=0.05)
    >>> out = verify_design(prob, req, design(prob, req))
    >>> out["decay_rate"]["ok"]
    True
    """
    opts = options or VerifyOptions()
    if not result.feasible or result.b1 is None or result.b3 is None:
        raise ParameterError("verify", "infeasible", "a feasible design")
    b1, b3, ctrl = result.b1, result.b3, result.controlled
    cert = result.certificate
    out: dict[str, Any] = {}
    sims = 0
    rate = -float(cert["spectral_abscissa"])
    if result.state == "twisted" and rate < MIN_RATE:
        out["decay_rate"] = {"measured": None, "predicted": rate, "error": None,
                             "tolerance": opts.rate_rtol, "relative": True, "ok": None,
                             "note": f"a decay rate below {MIN_RATE:g} (a marginal state) is "
                             "not measured"}
    elif result.state == "twisted":
        out["decay_rate"] = _check(decay_rate(problem, b1, b3, ctrl, rate, opts.seed), rate,
                                   opts.rate_rtol, True)
        sims += 1
        if requirements.delay_max is not None:
            got = decay_rate(problem, b1, b3, ctrl, rate, opts.seed,
                             delay=requirements.delay_max)
            sims += 1
            pred = _delayed_rate(problem, result, requirements.delay_max)
            out["delayed_decay_rate"] = {"measured": got, "predicted": pred,
                                         "delay": requirements.delay_max,
                                         "ok": bool(got > 0)}
        if requirements.noise is not None and cert.get("predicted_rms") is not None:
            rms, per = noisy_rms(problem, b1, b3, ctrl, requirements.noise.noise, rate,
                                 opts.seeds)
            sims += opts.seeds
            out["rms"] = {**_check(rms, float(cert["predicted_rms"]), opts.rms_rtol, True),
                          "per_seed": per}
    else:
        r = settled_r(problem, b1, b3, max(rate, 1e-3), opts.seed)
        sims += 1
        out["r"] = _check(r, float(cert["r"]), opts.r_atol, False)
    if requirements.basin is not None:
        bound = dataclasses.replace(requirements.basin, seed=requirements.basin.seed + 10_000,
                                    max_samples=opts.basin_samples,
                                    batch=opts.basin_samples)
        state = "twisted" if result.state == "twisted" else str(result.state)
        dec = sequential_basin(problem, b1, b3, bound, state, Counter())
        out["basin"] = {**dec.to_dict(), "bound": requirements.basin.p_min,
                        "ok": bool(dec.hi >= requirements.basin.p_min)}
    out["simulations"] = sims
    out["ok"] = all(v["ok"] for v in out.values()
                    if isinstance(v, dict) and v.get("ok") is not None)
    return out
