"""The (b1, b3) stability maps of fig:4a's two cases, from continued curves of the CL.

For each case (``q``, ``kappa``, ``sigma = 0``) :func:`case_map` computes the map of
:func:`twistkit.continuation.maps.stability_map` over ``b1`` in ``[0, 0.6]`` and ``b3`` in
``[0, 1.5]`` on ``MAP_MODES`` collocation points (cheap: a second or two), with what the
claims compare: the degenerate pitchfork's ``b3`` against the zero of the closed-form
``beta`` (:func:`twistkit.theory.normal_form.coefficients`), and the fold curve at
``b3 = 0`` against the fold located on a one-parameter continuation there.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["MAP_MODES", "case_map"]

#: CL collocation points of the maps.
MAP_MODES = 32


def _beta_zero(q: int, kappa: float) -> float:
    import scipy.optimize as sopt

    from twistkit.theory.normal_form import coefficients

    f = lambda b3: coefficients(q, kappa, 0.0, b3).beta  # noqa: E731
    return float(sopt.brentq(f, 0.0, 10.0, xtol=1e-14)) if f(0.0) * f(10.0) < 0 else math.nan


def case_map(case: dict, *, modes: int = MAP_MODES):
    """The map of one fig:4a case and its checks: ``(StabilityMap, dict)``; the dict holds
    ``b3_degenerate`` (nan if none), ``b3_beta_zero`` (the closed form's, nan if none),
    ``fold_curve_b3_0`` (the fold curve's ``b1`` at ``b3 = 0``, nan if none) and
    ``fold_one_parameter_b3_0`` (the one-parameter run's fold there, nan if none).

    Examples
    --------
    >>> smap, checks = case_map(dict(q=1, kappa=0.4, sigma=0.0, b3=0.0), modes=16)
    >>> bool(abs(checks["b3_degenerate"] - checks["b3_beta_zero"]) < 1e-5)
    True
    """
    import twistkit as tk
    from twistkit.continuation import ContinuationOptions, PseudoArclength, continuation
    from twistkit.continuation.maps import MapOptions, stability_map

    q, kappa = int(case["q"]), float(case["kappa"])
    prob = tk.ContinuumProblem(tk.Params(q=q, kappa=kappa, b1=0.0, b3=0.0), modes=modes)
    smap = stability_map(prob, MapOptions(("b1", 0.0, 0.6), ("b3", 0.0, 1.5), 121))
    dp = [p for p in smap.curves.codim2 if p.kind == "degenerate-pitchfork"]
    folds_at_0 = [float(c.values[int(np.argmin(c.values2))]) for c in smap.curves.curves
                  if c.kind == "fold" and float(np.min(c.values2)) == 0.0]
    one = continuation(prob, PseudoArclength(), ContinuationOptions(start=0.0, stop=0.6))
    one_folds = [e.value for e in one.events if e.kind == "fold" and e.branch == 1]
    checks = {
        "b3_degenerate": dp[0].value2 if dp else math.nan,
        "b3_beta_zero": _beta_zero(q, kappa),
        "fold_curve_b3_0": folds_at_0[0] if folds_at_0 else math.nan,
        "fold_one_parameter_b3_0": float(one_folds[0]) if one_folds else math.nan,
    }
    return smap, checks
