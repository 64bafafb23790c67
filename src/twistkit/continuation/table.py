"""The special points of a continuation run as a labelled table, as AUTO-07p prints them.

Every located event and every user point of a :class:`~twistkit.continuation.Branches` is one
:class:`SpecialPoint`, labelled with AUTO-07p's two letters (:data:`LABELS`): ``BP`` branch
point (a pitchfork of the twisted state included), ``LP`` fold (limit point), ``HB`` Hopf
point, ``PD`` period doubling, ``TR`` torus bifurcation, ``UZ`` user point (``--at``).
:func:`special_points` builds the rows (sorted by branch, then parameter value, numbered
``1, 2, ...`` in that order like AUTO's ``LAB``); ``Branches.to_dict`` carries them as
``special_points``, :func:`format_special_points` renders them as text, and
:func:`diagnostics` gives the run's notes in words, each once.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

# The results (``Branches``, ``Branch``, ``Event`` of :mod:`twistkit.continuation.branches`,
# whose methods call this module) are typed ``Any`` here: importing them would be a cycle.

__all__ = ["SpecialPoint", "LABELS", "LABEL_WORDS", "special_points",
           "format_special_points", "diagnostics", "branch_ends"]

#: AUTO-07p's label of each event kind (a user point is ``UZ``).
LABELS = {"pitchfork": "BP", "branch-point": "BP", "fold": "LP", "hopf": "HB",
          "period-doubling": "PD", "torus": "TR", "user point": "UZ"}
#: What each label means, in words (the legend of the table and of the plot).
LABEL_WORDS = {"BP": "branch point", "LP": "fold (limit point)", "HB": "Hopf point",
               "PD": "period doubling", "TR": "torus bifurcation", "UZ": "user point"}


@dataclass(frozen=True)
class SpecialPoint:
    """One row of the table of special points.

    Attributes
    ----------
    label : str
        ``BP``, ``LP``, ``HB``, ``PD``, ``TR`` or ``UZ`` (:data:`LABELS`).
    lab : int
        The row's number, from 1, in the table's order (AUTO's ``LAB``).
    branch : int
        The branch the point lies on (0: the twisted state).
    kind : str
        The event's kind in words (``pitchfork``, ``fold``, ``branch-point``, ``hopf``,
        ``torus``, ``period-doubling``) or ``user point``.
    value : float
        The continuation parameter's value there.
    r : float
        The mode-q amplitude there.
    speed : float or None
        The co-moving speed ``c`` on an oscillating branch (``None`` for equilibria).
    period : float or None
        The oscillation's period ``1 / (l |c|)`` (``None`` for equilibria).
    stable : bool or None
        Whether the state is linearly stable there; ``None`` where the stability changes at
        the point (an eigenvalue crosses the imaginary axis there).
    stability : str
        ``stable``, ``unstable``, or the change along the branch in the direction it was
        followed, e.g. ``stable -> unstable``.
    mode : int or None
        The critical wave number of an instability of the twisted state (else ``None``).
    """

    label: str
    lab: int
    branch: int
    kind: str
    value: float
    r: float
    speed: float | None
    period: float | None
    stable: bool | None
    stability: str
    mode: int | None = None

    def to_dict(self) -> dict[str, Any]:
        """The row as a JSON object (``None`` where undefined)."""
        return asdict(self)


def _word(stable: bool) -> str:
    return "stable" if stable else "unstable"


def _position(br: Any, value: float, r: float) -> float:
    """Where the point ``(value, r)`` lies along ``br``: ``k + t`` for the nearest point of
    the segment ``(k, k + 1)`` (distances scaled by the branch's spans)."""
    x = np.asarray(br.values, float)
    y = np.asarray(br.r, float)
    if x.size < 2:
        return 0.0
    sx = float(np.ptp(x)) or 1.0
    sy = float(np.ptp(y)) or 1.0
    ax, ay, bx, by = x[:-1] / sx, y[:-1] / sy, x[1:] / sx, y[1:] / sy
    px, py = value / sx, r / sy
    dx, dy = bx - ax, by - ay
    den = dx * dx + dy * dy
    t = np.where(den > 0, ((px - ax) * dx + (py - ay) * dy) / np.where(den > 0, den, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    dist = (ax + t * dx - px) ** 2 + (ay + t * dy - py) ** 2
    k = int(np.argmin(dist))
    return k + float(t[k])


#: Fraction of a segment within which a branch's point counts as the event itself.
_AT = 1e-3


def _event_row(ev: Any, br: Any) -> dict[str, Any]:
    r = 0.0 if ev.r is None else float(ev.r)
    s = _position(br, float(ev.value), r)
    stable = np.asarray(br.stable, bool)
    last = stable.size - 1
    # the nearest points on either side, a point at the event itself left out
    before = bool(stable[max(0, min(last, int(np.ceil(s - _AT)) - 1))])
    after = bool(stable[max(0, min(last, int(np.floor(s + _AT)) + 1))])
    speed = period = None
    if br.speed is not None and len(br) >= 2:
        k = min(int(s), len(br) - 2)
        t = s - k
        c = (1 - t) * float(br.speed[k]) + t * float(br.speed[k + 1])
        speed = c
        period = None if c == 0 or br.mode is None else 1.0 / (br.mode * abs(c))
    return dict(label=LABELS.get(ev.kind, "BP"), branch=ev.branch, kind=ev.kind,
                value=float(ev.value), r=r, speed=speed, period=period,
                stable=before if before == after else None,
                stability=_word(before) if before == after
                else f"{_word(before)} -> {_word(after)}", mode=ev.mode)


def special_points(result: Any) -> list[SpecialPoint]:
    """The located events and user points of ``result`` as labelled rows.

    Events take the stability of the branch on either side (``stable`` is ``None`` where
    it changes there) and, on an oscillating branch, the speed and period interpolated
    along the branch; user points their own exact values.  Sorted by branch, then
    parameter value, then ``r``; numbered from 1.

    Parameters
    ----------
    result : Branches
        A continuation's result (:func:`~twistkit.continuation.continuation`, or read by
        :func:`~twistkit.continuation.open_branches`).

    Returns
    -------
    list of SpecialPoint

    Examples
    --------
    >>> import numpy as np
    >>> from twistkit.continuation import Branch, Branches, Event, UserPoint
    >>> b = Branch("twisted", None, np.array([0.6, 0.5, 0.4]), np.zeros((3, 4)),
    ...            np.zeros(3), np.array([True, True, False]), np.array([-0.1, -0.05, 0.02]))
    >>> res = Branches("b1", "cl", [b], events=[Event("pitchfork", 0.45, 0, 2, 0.0)],
    ...                points=[UserPoint(0, 0.55, 0.0, True, None, None, -0.07)])
    >>> [(p.label, p.lab, p.value, p.stability) for p in special_points(res)]
    [('BP', 1, 0.45, 'stable -> unstable'), ('UZ', 2, 0.55, 'stable')]
    """
    rows: list[dict[str, Any]] = []
    for ev in result.events:
        if 0 <= ev.branch < len(result.branches):
            rows.append(_event_row(ev, result.branches[ev.branch]))
    for u in result.points:
        rows.append(dict(label="UZ", branch=u.branch, kind="user point", value=float(u.value),
                         r=float(u.r), speed=u.speed, period=u.period, stable=bool(u.stable),
                         stability=_word(bool(u.stable)), mode=None))
    rows.sort(key=lambda d: (d["branch"], d["value"], d["r"]))
    return [SpecialPoint(lab=i + 1, **d) for i, d in enumerate(rows)]


def _num(x: float | None, width: int, digits: int = 8) -> str:
    return f"{'-':>{width}}" if x is None else f"{x:>{width}.{digits}g}"


def format_special_points(rows: list[SpecialPoint], parameter: str) -> str:
    """The table of :func:`special_points` as text: one line per row under a header
    ``BR TY LAB <parameter> r speed period stability type``, and a line saying what the
    labels mean (only those used).  ``"no special points"`` for an empty table.

    Examples
    --------
    >>> row = SpecialPoint("LP", 1, 1, "fold", 0.288, 0.9, None, None, None,
    ...                    "unstable -> unstable")
    >>> print(format_special_points([row], "b1"))  # doctest: +NORMALIZE_WHITESPACE
    special points (LP fold (limit point)):
     BR  TY  LAB            b1              r        speed       period  stability  type
      1  LP    1         0.288            0.9            -            -  unstable -> unstable  fold
    """
    if not rows:
        return "no special points"
    used = [lab for lab in LABEL_WORDS if any(r.label == lab for r in rows)]
    legend = ", ".join(f"{lab} {LABEL_WORDS[lab]}" for lab in used)
    lines = [f"special points ({legend}):",
             f" BR  TY  LAB {parameter:>13} {'r':>14} {'speed':>12} {'period':>12}  "
             f"{'stability':<20}  type"]
    for p in rows:
        kind = p.kind if p.mode is None else f"{p.kind}, mode {p.mode}"
        lines.append(f"{p.branch:>3}  {p.label:<2} {p.lab:>4} {p.value:>13.8g} "
                     f"{p.r:>14.8g} {_num(p.speed, 12, 6)} {_num(p.period, 12, 6)}  "
                     f"{p.stability:<20}  {kind}")
    return "\n".join(lines)


def _split(message: str) -> tuple[str, list[str]]:
    """A branch's message as (how it ended, the notes after it); the lattice family a
    branch was started in (``lattice family: node``) is appended to how it ended."""
    parts = [s.strip() for s in message.split("; ") if s.strip()]
    family = [s for s in parts if s.startswith("lattice family:")]
    rest = [s for s in parts if not s.startswith("lattice family:")]
    end = rest[0] if rest else ""
    if family:
        end = f"{end} ({family[0]})" if end else family[0]
    return end, rest[1:]


def branch_ends(result: Any) -> list[str]:
    """How each branch ended, in words (its status message without the notes that
    :func:`diagnostics` gives; ``""`` where nothing is said).

    Examples
    --------
    >>> import numpy as np
    >>> from twistkit.continuation import Branch, Branches
    >>> b = Branch("modulated", 2, np.array([0.5]), np.zeros((1, 3)), np.ones(1),
    ...            np.array([True]), np.array([-0.1]),
    ...            message="b1 left [0.3, 0.6]; the lattice pins the state")
    >>> branch_ends(Branches("b1", "cl", [b]))
    ['b1 left [0.3, 0.6]']
    """
    return [_split(br.message)[0] for br in result.branches]


def diagnostics(result: Any) -> list[str]:
    """The run's notes in words, each once: what the branches' messages say besides how
    they ended (:func:`branch_ends`), as ``branch i: ...``, then the run's own messages
    (a switch that did not converge, ...), without repeating a branch's message.

    Examples
    --------
    >>> import numpy as np
    >>> from twistkit.continuation import Branch, Branches
    >>> b = Branch("modulated", 2, np.array([0.5]), np.zeros((1, 3)), np.ones(1),
    ...            np.array([True]), np.array([-0.1]),
    ...            message="b1 left [0.3, 0.6]; the lattice pins the state")
    >>> res = Branches("b1", "cl", [b], messages=["branch 0: " + b.message])
    >>> diagnostics(res)
    ['branch 0: the lattice pins the state']
    """
    out: list[str] = []
    for i, br in enumerate(result.branches):
        for note in _split(br.message)[1]:
            line = f"branch {i}: {note}"
            if line not in out:
                out.append(line)
    own = {f"branch {i}: {br.message}" for i, br in enumerate(result.branches)}
    for m in result.messages:
        if m not in own and m not in out:
            out.append(m)
    return out
