"""Continued branches for the reproduction: fig:4a and the overlays of fig:5a4-fig:6b4.

The branches are computed by pseudo-arclength continuation
(:func:`twistkit.continuation.continuation`) of the CL, eq. (6), on
``modes`` collocation points: the twisted branch with its exact stability, the switch at its
first instability and the bifurcating (modulated or oscillating) branch, solved exactly at the
simulated gains (user points).  The CL is used because it costs a fraction of a second per
panel at ``modes = 128`` and because its onset is the ``b_{1q}`` of the theory; the network's
own onset (:func:`twistkit.theory.spectrum.finite_n_critical_b1`) differs from it by
``O(1/n)``, which the claims quantify.

Each function returns plain arrays (``numpy``), so the figure builders put them straight
into the figures' datasets, and the pipeline caches them with the figures.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from twistkit.reproduce.experiments import Mode

__all__ = ["CONT_MODES", "SMOKE_MODES", "continuation_modes", "panel_branches",
           "fig4a_cases", "case_branches", "continuation_version"]

#: CL collocation points of the continued branches (M >= 128 resolves the q = 2 modulated
#: state below b1 = 0.45 to 1.5e-4 in r, docs/continuation.md).
CONT_MODES = 128
#: ... and in the smoke mode (tests): coarser, the same code path.
SMOKE_MODES = 32


def continuation_modes(mode: Mode) -> int:
    """Collocation points for a reproduction ``mode`` (:class:`~.experiments.Mode`).

    Examples
    --------
    >>> from twistkit.reproduce.experiments import MODES
    >>> continuation_modes(MODES["smoke"]), continuation_modes(MODES["default"])
    (32, 128)
    """
    return SMOKE_MODES if mode.name == "smoke" else CONT_MODES


def continuation_version() -> str:
    """Hash of the continuation sources (part of the cached figures' keys)."""
    import twistkit.continuation as pkg

    h = hashlib.sha256()
    for f in sorted(Path(pkg.__file__).parent.glob("*.py")):
        h.update(f.read_bytes())
    h.update(Path(__file__).read_bytes())
    return h.hexdigest()[:12]


def _run(q: int, kappa: float, sigma: float, b3: float, start: float, stop: float,
         at: tuple[float, ...], modes: int, r_max: float = 1.5):
    import twistkit as tk
    from twistkit.continuation import (
        ContinuationOptions,
        EventOptions,
        PseudoArclength,
        continuation,
    )

    prob = tk.ContinuumProblem(tk.Params(q=q, kappa=kappa, sigma=sigma, b3=b3), modes=modes)
    opts = ContinuationOptions(start=start, stop=stop, r_max=r_max,
                               events=EventOptions(at=tuple(at)))
    return continuation(prob, PseudoArclength(), opts)


def panel_branches(q: int, kappa: float, sigma: float, b3: float, b1_values, *,
                   modes: int = CONT_MODES) -> dict:
    """Continued branches of one bifurcation panel over ``[min b1, max b1]``.

    Returns a dict of arrays: ``b1``, ``r``, ``stable`` (the bifurcating branch, in
    arclength order; empty if there is none), ``b1_event`` (the located bifurcation point of
    the twisted state, ``nan`` if none is in range), ``kind`` (``modulated`` /
    ``oscillating`` / ``""``), and at each of ``b1_values``: ``r_at`` (the ``r`` of the
    stable continued solution there: 0 on the stable twisted state, the bifurcating
    branch's ``r`` where that one is stable, ``nan`` where no continued solution is stable)
    and ``stable_at``.

    Examples
    --------
    >>> out = panel_branches(1, 0.4, 0.0, 1.0, [0.1, 0.15], modes=32)
    >>> out["kind"], bool(out["r_at"][0] > 0.2), float(out["r_at"][1])
    ('modulated', True, 0.0)
    """
    vals = tuple(float(b) for b in b1_values)
    lo, hi = min(vals), max(vals)
    res = _run(q, kappa, sigma, b3, hi, lo, vals, modes)
    br = res.branches[1] if len(res.branches) > 1 else None
    ev = [e for e in res.events if e.branch == 0 and e.kind in ("pitchfork", "hopf")]
    r_at, st_at = [], []
    for b in vals:
        cand = [p for p in res.points if p.value == b and p.stable]
        if cand:
            best = max(cand, key=lambda p: p.branch)  # the bifurcated one if both are stable
            r_at.append(float(best.r))
            st_at.append(True)
        else:
            r_at.append(np.nan)
            st_at.append(False)
    empty = np.zeros(0)
    return {
        "b1": br.values if br is not None else empty,
        "r": br.r if br is not None else empty,
        "stable": br.stable.astype(bool) if br is not None else empty.astype(bool),
        "b1_event": float(ev[0].value) if ev else np.nan,
        "kind": br.kind if br is not None else "",
        "r_at": np.array(r_at),
        "stable_at": np.array(st_at),
    }


def fig4a_cases() -> tuple[dict, dict]:
    """The two fig:4a cases: supercritical ``q = 2, kappa = 0.4, sigma = 0, b3 = 0.5``
    (beta0 > 0, Theorem 4.1) and subcritical ``q = 1, kappa = 0.4, sigma = 0, b3 = 0``
    (beta0 < 0, Remark 4.2(i))."""
    return (dict(q=2, kappa=0.4, sigma=0.0, b3=0.5), dict(q=1, kappa=0.4, sigma=0.0, b3=0.0))


def case_branches(case: dict, *, modes: int = CONT_MODES, width: float = 0.25) -> dict:
    """Branches of one fig:4a case for ``mu = b1 - b1q`` in ``[-width, width]``.

    Returns ``mu_twisted``, ``stable_twisted`` (the twisted state ``r = 0``), ``mu``, ``r``,
    ``stable`` (the bifurcating branch, followed through its folds until ``r > 1.5`` or
    ``mu`` leaves the range), ``b1q``, ``beta`` (the cubic coefficient of eq. (18),
    :func:`twistkit.theory.normal_form.coefficients`) and ``folds`` (``mu`` of the located
    folds).

    Examples
    --------
    >>> sub = case_branches(fig4a_cases()[1], modes=32)
    >>> bool(sub["beta"] < 0), bool(np.all(~sub["stable"][:3])), bool(sub["mu"][1] > 0)
    (True, True, True)
    """
    from twistkit.theory import normal_form

    nf = normal_form.coefficients(case["q"], case["kappa"], case["sigma"], case["b3"])
    b1q = float(nf.b1q)
    start, stop = b1q + width, max(b1q - width, 0.0)
    res = _run(case["q"], case["kappa"], case["sigma"], case["b3"], start, stop, (), modes)
    tw = res.branches[0]
    br = res.branches[1] if len(res.branches) > 1 else None
    empty = np.zeros(0)
    return {
        "mu_twisted": tw.values - b1q, "stable_twisted": tw.stable.astype(bool),
        "mu": br.values - b1q if br is not None else empty,
        "r": br.r if br is not None else empty,
        "stable": br.stable.astype(bool) if br is not None else empty.astype(bool),
        "b1q": b1q, "beta": float(nf.beta),
        "folds": np.array([e.value - b1q for e in res.events if e.kind == "fold"]),
    }
