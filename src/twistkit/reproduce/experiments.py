"""The paper's figures and table of sections 3-6 as data.

Each figure (or table) is an :class:`Experiment` with the label of the paper (``fig:5a1``),
a short caption, its kind and its panels.  A simulation panel is a :class:`Panel` with the
caption's ``(q, kappa, sigma, b1, b3)``; a bifurcation panel is a :class:`BifurcationPanel`
with ``(q, kappa, sigma, b3)`` and the ``b1`` values chosen by the reproduction mode.  The
records are transcribed from the captions (``PAPER`` at the end of this module checks the
list of labels), with one correction recorded in ``docs/errata.md``: the caption of fig:5a1'
lists the ``sigma = pi/3`` gains of fig:5b1 for ``sigma = 0``, while the text says the same
``b1`` as in fig:5a1 were used; the evidence (``errata.md``) supports the text.

The simulations of sections 5 and 6 all use ``n = 1000``, ``t = 1000``, DOP853, the paper's
random initial condition (one seed for every run, as the text says the same ``u_k(0)`` were
used in every figure) and the target orbit rotating with the continuum ``Omega`` of
eq. (8) (``Params(target="continuum")``), which is what the paper's reported
``Omega t`` values show it used (``docs/errata.md``).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any

from twistkit.errors import ParameterError
from twistkit.registry import default_method

__all__ = [
    "Panel",
    "BifurcationPanel",
    "Experiment",
    "Mode",
    "MODES",
    "experiments",
    "experiment_ids",
    "trajectory_runs",
    "bifurcation_runs",
    "RunSpec",
    "PAPER_LABELS",
]

PI3 = math.pi / 3

#: Every figure and table label of the paper's sections 3 to 6, in order.
PAPER_LABELS = (
    "fig:3a",
    "fig:4a",
    "fig:4b",
    "tbl:4a",
    "fig:4c",
    "fig:5a1",
    "fig:5b1",
    "fig:5a1'",
    "fig:5b1'",
    "fig:5a2",
    "fig:5b2",
    "fig:5a3",
    "fig:5b3",
    "fig:5a4",
    "fig:5b4",
    "fig:6a1",
    "fig:6b1",
    "fig:6a2",
    "fig:6b2",
    "fig:6a3",
    "fig:6b3",
    "fig:6a4",
    "fig:6b4",
)


@dataclass(frozen=True)
class Panel:
    """One simulation panel: the caption's parameters and its panel letter."""

    label: str
    q: int
    kappa: float
    sigma: float
    b1: float
    b3: float

    @property
    def column(self) -> str:
        """``left`` (``b1`` above the bifurcation point) or ``right`` (below)."""
        return "left" if "abcdefgh".index(self.label) % 2 == 0 else "right"


@dataclass(frozen=True)
class BifurcationPanel:
    """One bifurcation-diagram panel: ``r`` at ``t = 1000`` against ``b1``."""

    label: str
    q: int
    kappa: float
    sigma: float
    b3: float
    b1_values: tuple[float, ...] = ()


@dataclass(frozen=True)
class Experiment:
    """A figure or table of the paper.

    ``kind`` is one of ``time_history``, ``space_time``, ``steady_state``, ``deviation``,
    ``bifurcation``, ``theory`` (a figure of sections 3-4) and ``table``.
    """

    id: str
    section: int
    kind: str
    caption: str
    panels: tuple = ()
    note: str = ""

    @property
    def slug(self) -> str:
        """File-name form of the label: ``fig_5a1p`` for ``fig:5a1'``."""
        return self.id.replace(":", "_").replace("'", "p")


@dataclass(frozen=True)
class Mode:
    """Resolution of a reproduction (see :data:`MODES`).

    ``n`` and ``t_end`` are the paper's in the ``default`` and ``full`` modes; ``smoke`` is a
    tiny configuration for tests that still exercises every figure.
    """

    name: str
    n: int = 1000
    t_end: float = 1000.0
    save_every: float = 1.0
    b1_points: int = 21
    theory_points: int = 400
    space_time_frames: int = 250
    seed: int = 0
    reductions: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


MODES: dict[str, Mode] = {
    "full": Mode("full", b1_points=21),
    "default": Mode(
        "default",
        b1_points=6,
        reductions=(
            "bifurcation diagrams: 6 values of b1 per panel (0.7 to 1.1 b1q in steps of "
            "0.08 b1q) instead of 21 (--full, steps of 0.02 b1q; the default points are a "
            "subset, so a later --full into the same folder reuses them)",
        ),
    ),
    "smoke": Mode(
        "smoke",
        n=100,
        t_end=50.0,
        save_every=0.5,
        b1_points=3,
        theory_points=60,
        space_time_frames=50,
        reductions=(
            "smoke test: n = 100 instead of 1000, t = 50 instead of 1000",
            "bifurcation diagrams: 3 values of b1 per panel",
        ),
    ),
}


def _b1_grid(b1q: float, points: int) -> tuple[float, ...]:
    """``points`` gains from ``0.7 b1q`` to ``1.1 b1q`` (below and above the bifurcation)."""
    if points < 2:
        raise ParameterError("b1_points", points, "at least 2")
    lo, hi = 0.7 * b1q, 1.1 * b1q
    return tuple(round(lo + (hi - lo) * i / (points - 1), 6) for i in range(points))


def _b1q(q: int, kappa: float, sigma: float) -> float:
    """``b_{1q}`` of eq. (14) from :mod:`twistkit.theory` (needed for the b1 grids)."""
    from twistkit.theory import spectrum

    return float(spectrum.b1q(q, kappa, sigma))


def _pairs(kappa, sigma, rows):
    out = []
    letters = iter("abcdefgh")
    for q, b1_left, b1_right, b3 in rows:
        out.append(Panel(next(letters), q, kappa, sigma, b1_left, b3))
        out.append(Panel(next(letters), q, kappa, sigma, b1_right, b3))
    return tuple(out)


# Captions of fig:5a1, fig:5b1, fig:6a1, fig:6b1: (q, b1 left, b1 right, b3).
ROWS = {
    (0.4, 0.0): [(1, 0.16, 0.12, 1.0), (2, 0.55, 0.51, 0.5), (3, 0.34, 0.3, 0.5),
                 (4, 0.49, 0.45, 0.5)],
    (0.4, PI3): [(1, 0.08, 0.06, 0.5), (2, 0.275, 0.255, 0.5), (3, 0.17, 0.15, 0.5),
                 (4, 0.245, 0.225, 0.5)],
    (0.5, 0.0): [(q, 0.52, 0.48, 0.5) for q in (1, 2, 3, 4)],
    (0.5, PI3): [(q, 0.26, 0.24, 0.5) for q in (1, 2, 3, 4)],
}

#: fig:5a1' as printed (sigma = 0 with the sigma = pi/3 gains of fig:5b1); see errata.md.
FIG_5A1P_AS_PRINTED = _pairs(0.4, 0.0, [(1, 0.16, 0.12, 1.0), (2, 0.275, 0.255, 0.5),
                                         (3, 0.17, 0.15, 0.5), (4, 0.245, 0.225, 0.5)])


#: Caption suffix of the bifurcation diagrams (the continued branches).
CONT = " Blue: continued branches (CL; stable solid, unstable dashed)."


def _right(panels):
    return tuple(
        replace(p, label="abcd"[i]) for i, p in enumerate(x for x in panels if x.column == "right")
    )


def experiments(mode: Mode | str = "default", *, with_b1_grids: bool = True) -> list[Experiment]:
    """All figures and the table of sections 3-6 for a reproduction ``mode``.

    ``with_b1_grids=False`` leaves the bifurcation panels' ``b1_values`` empty (they need
    ``b_{1q}`` from :mod:`twistkit.theory`).
    """
    mode = MODES[mode] if isinstance(mode, str) else mode
    s5a, s5b = _pairs(0.4, 0.0, ROWS[(0.4, 0.0)]), _pairs(0.4, PI3, ROWS[(0.4, PI3)])
    s6a, s6b = _pairs(0.5, 0.0, ROWS[(0.5, 0.0)]), _pairs(0.5, PI3, ROWS[(0.5, PI3)])

    def bif(kappa, sigma, b3s):
        panels = []
        for i, (q, b3) in enumerate(b3s):
            grid = _b1_grid(_b1q(q, kappa, sigma), mode.b1_points) if with_b1_grids else ()
            panels.append(BifurcationPanel("abcd"[i], q, kappa, sigma, b3, grid))
        return tuple(panels)

    n = mode.n
    cap_ts = "time histories of every 100th node (50th to 950th), u_k mod 2pi"
    out = [
        Experiment("fig:3a", 3, "theory",
                   "Dependence of chi_1(l, q) on kappa for l = 1-7: (a) q=1; (b) q=2; (c) q=3; "
                   "(d) q=4."),
        Experiment("fig:4a", 4, "theory",
                   "Bifurcation diagrams, r against mu = b1 - b1q, from computed branches "
                   "(pseudo-arclength continuation of the CL): (a) supercritical, beta0 > 0 "
                   "(Theorem 4.1): q=2, kappa=0.4, sigma=0, b3=0.5; (b) subcritical, "
                   "beta0 < 0 (Remark 4.2(i)): q=1, kappa=0.4, sigma=0, b3=0, followed "
                   "through its fold; dotted: the cubic normal form eq. (18)."),
        Experiment("fig:4b", 4, "theory",
                   "Dependence of beta1bar on kappa for q = 1-4; dashed: kappa = kappa_q "
                   "(b_1q = 0)."),
        Experiment("tbl:4a", 4, "table",
                   "Constants appearing in eq. (23) for kappa = 0.4, 0.5."),
        Experiment("fig:4c", 4, "theory",
                   "Dependence of beta1sigma-bar on sigma for kappa = 0.4 (q = 1-4) and "
                   "kappa = 0.5 (dashed, independent of q)."),
        Experiment("fig:5a1", 5, "time_history",
                   f"KM, n={n}, kappa=0.4, sigma=0: {cap_ts}.", s5a),
        Experiment("fig:5b1", 5, "time_history",
                   f"KM, n={n}, kappa=0.4, sigma=pi/3, b3=0.5: {cap_ts}.", s5b),
        Experiment("fig:5a1'", 5, "space_time",
                   f"Space-time plots of all phases u_k(t), n={n}, kappa=0.4, sigma=0, with the "
                   "gains of fig:5a1 (the caption's b1 values are those of fig:5b1; errata).",
                   s5a,
                   note="caption corrected: same b1 as fig:5a1 (see errata)"),
        Experiment("fig:5b1'", 5, "space_time",
                   f"Space-time plots of all phases u_k(t), n={n}, kappa=0.4, sigma=pi/3, "
                   "b3=0.5.", s5b),
        Experiment("fig:5a2", 5, "steady_state",
                   f"Steady states at t=1000, n={n}, kappa=0.4, sigma=0: simulation (red) and the "
                   "fitted leading term eq. (27) (blue).", s5a),
        Experiment("fig:5b2", 5, "steady_state",
                   f"Steady states at t=1000, n={n}, kappa=0.4, sigma=pi/3, b3=0.5: simulation "
                   "(red) and the fitted leading term (blue).", s5b),
        Experiment("fig:5a3", 5, "deviation",
                   f"Deviation u_k - 2pi q k/n at t=1000, n={n}, kappa=0.4, sigma=0 (right column "
                   "of fig:5a2) and its leading-term estimate.", _right(s5a)),
        Experiment("fig:5b3", 5, "deviation",
                   f"Deviation u_k - 2pi q k/n at t=1000, n={n}, kappa=0.4, sigma=pi/3, b3=0.5 "
                   "(right column of fig:5b2) and its leading-term estimate.", _right(s5b)),
        Experiment("fig:5a4", 5, "bifurcation",
                   f"Bifurcation diagrams, n={n}, kappa=0.4, sigma=0: r at t=1000 (red) and "
                   "sqrt(-(b1-b1q)/beta0) (black)." + CONT,
                   bif(0.4, 0.0, [(1, 1.0), (2, 0.5), (3, 0.5), (4, 0.5)])),
        Experiment("fig:5b4", 5, "bifurcation",
                   f"Bifurcation diagrams, n={n}, kappa=0.4, sigma=pi/3, b3=0.5: r at t=1000 "
                   "(red) and sqrt(-(b1-b1q)/beta_sigma) (black)." + CONT,
                   bif(0.4, PI3, [(q, 0.5) for q in (1, 2, 3, 4)])),
        Experiment("fig:6a1", 6, "time_history",
                   f"KM, n={n}, kappa=0.5, sigma=0, b3=0.5: {cap_ts}.", s6a),
        Experiment("fig:6b1", 6, "time_history",
                   f"KM, n={n}, kappa=0.5, sigma=pi/3, b3=0.5: {cap_ts}.", s6b),
        Experiment("fig:6a2", 6, "steady_state",
                   f"Steady states at t=1000, n={n}, kappa=0.5, sigma=0, b3=0.5, with the "
                   "fitted leading term.", s6a),
        Experiment("fig:6b2", 6, "steady_state",
                   f"Steady states at t=1000, n={n}, kappa=0.5, sigma=pi/3, b3=0.5, with the "
                   "fitted leading term.", s6b),
        Experiment("fig:6a3", 6, "deviation",
                   f"Deviation at t=1000, n={n}, kappa=0.5, sigma=0, b1=0.48, b3=0.5.",
                   _right(s6a)),
        Experiment("fig:6b3", 6, "deviation",
                   f"Deviation at t=1000, n={n}, kappa=0.5, sigma=pi/3, b1=0.24, b3=0.5.",
                   _right(s6b)),
        Experiment("fig:6a4", 6, "bifurcation",
                   f"Bifurcation diagrams, n={n}, kappa=0.5, sigma=0, b3=0.5." + CONT,
                   bif(0.5, 0.0, [(q, 0.5) for q in (1, 2, 3, 4)])),
        Experiment("fig:6b4", 6, "bifurcation",
                   f"Bifurcation diagrams, n={n}, kappa=0.5, sigma=pi/3, b3=0.5." + CONT,
                   bif(0.5, PI3, [(q, 0.5) for q in (1, 2, 3, 4)])),
    ]
    return out


def experiment_ids() -> list[str]:
    """Labels of all experiments, in the paper's order."""
    return [e.id for e in experiments(with_b1_grids=False)]


#: Point runs keep the outputs at ``t = 0`` and from this fraction of ``t_end`` on: the
#: window of the rotation estimate (the last 20 % of the run) and the final state, which is
#: all that the bifurcation diagrams and the claims read of them.
POINT_SAVE_FROM = 0.8


@dataclass(frozen=True)
class RunSpec:
    """One simulation of the reproduction, the unit of caching and of distribution.

    ``store`` is ``trajectory`` (keeps the sampled-node histories and space-time frames) or
    ``point`` (final state and time series of the fit only, for bifurcation diagrams and
    final values; from :data:`POINT_SAVE_FROM` ``t_end`` on, see
    :func:`twistkit.reproduce.runner.execute`).
    """

    q: int
    kappa: float
    sigma: float
    b1: float
    b3: float
    n: int
    t_end: float
    save_every: float
    seed: int
    store: str
    frames: int = 250
    target: str = "continuum"
    method: str = field(default_factory=default_method)
    rtol: float = 1e-10
    atol: float = 1e-12
    extra: dict = field(default_factory=dict, compare=False, hash=False)

    #: Bumped whenever the stored content of a run changes (invalidates caches); 2: without
    #: ``order_parameter(time)`` (:func:`twistkit.reproduce.runner.execute`); 3: point runs
    #: keep their outputs from ``POINT_SAVE_FROM t_end`` on.
    SCHEMA = 3

    def key(self) -> str:
        """Stable hash of every parameter that affects the stored result."""
        d = asdict(self)
        d.pop("extra")
        d["schema"] = self.SCHEMA
        text = json.dumps(d, sort_keys=True, default=repr)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def label(self) -> str:
        return (
            f"q={self.q} kappa={self.kappa:g} sigma={self.sigma:.4g} b1={self.b1:g} "
            f"b3={self.b3:g} n={self.n}"
        )


def run_spec(p, mode: Mode, store: str) -> RunSpec:
    return RunSpec(
        q=p.q, kappa=p.kappa, sigma=p.sigma, b1=float(p.b1), b3=p.b3, n=mode.n,
        t_end=mode.t_end, save_every=mode.save_every, seed=mode.seed, store=store,
        frames=mode.space_time_frames,
    )


def trajectory_runs(exps: list[Experiment], mode: Mode) -> list[RunSpec]:
    """The distinct runs behind the trajectory figures (32 for the paper)."""
    seen: dict[str, RunSpec] = {}
    for e in exps:
        if e.kind in ("time_history", "space_time", "steady_state", "deviation"):
            for p in e.panels:
                s = run_spec(p, mode, "trajectory")
                seen.setdefault(s.key(), s)
    return list(seen.values())


def bifurcation_runs(exps: list[Experiment], mode: Mode) -> list[RunSpec]:
    """The runs behind the bifurcation diagrams (one per panel and ``b1`` value)."""
    seen: dict[str, RunSpec] = {}
    for e in exps:
        if e.kind == "bifurcation":
            for p in e.panels:
                for b1 in p.b1_values:
                    s = run_spec(replace_b1(p, b1), mode, "point")
                    seen.setdefault(s.key(), s)
    return list(seen.values())


@dataclass(frozen=True)
class _P:
    q: int
    kappa: float
    sigma: float
    b1: float
    b3: float


def replace_b1(p: BifurcationPanel, b1: float) -> _P:
    return _P(p.q, p.kappa, p.sigma, b1, p.b3)
