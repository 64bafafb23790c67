"""Results of a curve continuation: curves, codimension-two points, points at given values.

:class:`Curves` is what :func:`~twistkit.continuation.curves.curve_continuation` returns.
It is saved as a branches file (:meth:`Curves.save`, read back by
:func:`~twistkit.continuation.branches.open_branches` and :meth:`Curves.from_branches`):
each curve is a :class:`~.branches.Branch` of kind ``"<kind>-curve"`` whose ``values`` are
the first parameter and whose one-column ``state`` is the second; the codimension-two
points are events on their curve (with the second parameter in the run's message
``"curves: {...}"``), the points at ``--at2`` user points of their curve.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from twistkit.continuation.branches import Branch, Branches, Event, UserPoint

__all__ = ["Curve", "Codim2Point", "CurvePoint", "Curves", "CODIM2_KINDS", "CODIM2_LABELS",
           "format_codim2"]

#: Kinds of codimension-two point.
CODIM2_KINDS = ("degenerate-pitchfork", "bautin", "mode-interaction", "zero-hopf",
                "hopf-hopf", "bogdanov-takens", "cusp")
#: The two-letter label of each kind (MatCont's where it has one: GH generalised Hopf,
#: ZH zero-Hopf, HH Hopf-Hopf, BT Bogdanov-Takens, CP cusp; DP degenerate pitchfork,
#: MI mode interaction).
CODIM2_LABELS = {"degenerate-pitchfork": "DP", "bautin": "GH", "mode-interaction": "MI",
                 "zero-hopf": "ZH", "hopf-hopf": "HH", "bogdanov-takens": "BT", "cusp": "CP"}
_PREFIX = "curves: "


def format_codim2(res: Curves) -> str:
    """The codimension-two points of ``res`` as a table (one row each, numbered from 1,
    with the label of :data:`CODIM2_LABELS`, the curve, both parameters and the modes).

    Examples
    --------
    >>> c = Curve("pitchfork", "b1", "b3", np.array([0.137, 0.137]), np.array([0.0, 1.0]), 1)
    >>> res = Curves("b1", "b3", "cl", curves=[c],
    ...              codim2=[Codim2Point("degenerate-pitchfork", 0, 0.137, 0.66, [1])])
    >>> print(format_codim2(res))
    LAB  TY  CURVE                  b1                  b3  MODES  KIND
      1  DP      0        0.1370000000        0.6600000000  1      degenerate-pitchfork
    """
    rows = [f"LAB  TY  CURVE  {res.param:>18}  {res.param2:>18}  MODES  KIND"]
    for i, p in enumerate(res.codim2, start=1):
        modes = ",".join(str(m) for m in p.modes) if p.modes else "-"
        rows.append(f"{i:>3}  {CODIM2_LABELS.get(p.kind, '??')}  {p.curve:>5}  "
                    f"{p.value:>18.10f}  {p.value2:>18.10f}  {modes:<5}  {p.kind}")
    return "\n".join(rows)


@dataclass
class Curve:
    """One curve of events: first parameter ``values``, second ``values2``, the critical
    ``mode`` (``None`` where none applies) and, for fold curves, the states along it."""

    kind: str
    param: str
    param2: str
    values: np.ndarray
    values2: np.ndarray
    mode: int | None = None
    states: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.values)


@dataclass
class Codim2Point:
    """A codimension-two point on curve ``curve`` at ``(value, value2)``; ``modes`` the
    modes involved (``None`` where none applies)."""

    kind: str
    curve: int
    value: float
    value2: float
    modes: list[int] | None = None


@dataclass
class CurvePoint:
    """Curve ``curve`` solved exactly at the second parameter ``value2``."""

    curve: int
    value: float
    value2: float


@dataclass
class Curves:
    """The curves of one run with their codimension-two points and ``--at2`` points, and
    the one-parameter run at the curves' start (``base``).

    Attributes
    ----------
    param, param2 : str
        The first parameter (``b1``) and the second (``b3``, ``sigma``, ``kappa``,
        ``delay``).
    model : str
        The model's name (as in :meth:`Problem.describe`).
    curves : list of Curve
        The curves, in the order they were followed.
    codim2 : list of Codim2Point
        Codimension-two points, each on one curve (index ``curve``), of a kind in
        :data:`CODIM2_KINDS`.
    points2 : list of CurvePoint
        The curves solved exactly at the requested second-parameter values.
    params : dict
        The model's parameters at the start of the curves.
    messages : list of str
        Notes of the run (curves that end early, extra curves added).
    base : Branches or None
        The one-parameter run at the start of the curves (``None`` if not run).

    Examples
    --------
    >>> c = Curve("fold", "b1", "b3", np.array([0.3, 0.31]), np.array([0.0, 0.1]), 1)
    >>> res = Curves("b1", "b3", "km", curves=[c])
    >>> res.to_dict()["curves"][0]["values2"]
    [0.0, 0.1]
    """

    param: str
    param2: str
    model: str
    curves: list[Curve] = field(default_factory=list)
    codim2: list[Codim2Point] = field(default_factory=list)
    points2: list[CurvePoint] = field(default_factory=list)
    params: dict[str, Any] = field(default_factory=dict)
    messages: list[str] = field(default_factory=list)
    #: the one-parameter run at the start of the curves (``None`` if not run)
    base: Branches | None = None

    def to_dict(self) -> dict[str, Any]:
        """The ``curves``, ``codim2`` and ``points2`` fields of ``continue --json``."""
        return {
            "curves": [{"kind": c.kind, "param": c.param, "param2": c.param2,
                        "values": [float(v) for v in c.values],
                        "values2": [float(v) for v in c.values2], "mode": c.mode}
                       for c in self.curves],
            "codim2": [{"kind": p.kind, "curve": p.curve, "value": float(p.value),
                        "value2": float(p.value2),
                        "modes": None if p.modes is None else [int(m) for m in p.modes]}
                       for p in self.codim2],
            "points2": [{"curve": p.curve, "value": float(p.value), "value2": float(p.value2)}
                        for p in self.points2],
        }

    def to_branches(self) -> Branches:
        """The curves as a :class:`~.branches.Branches` (module docstring)."""
        branches = []
        for c in self.curves:
            k = len(c)
            branches.append(Branch(f"{c.kind}-curve", c.mode, np.asarray(c.values, float),
                                   np.asarray(c.values2, float).reshape(k, 1), np.zeros(k),
                                   np.zeros(k, bool), np.zeros(k)))
        events = [Event(p.kind, float(p.value), p.curve, p.modes[0] if p.modes else None, None)
                  for p in self.codim2]
        points = [UserPoint(p.curve, float(p.value), 0.0, False, None, None, 0.0)
                  for p in self.points2]
        extra = {"param2": self.param2,
                 "codim2": [[p.value2, p.modes] for p in self.codim2],
                 "points2": [p.value2 for p in self.points2]}
        return Branches(self.param, self.model, branches, events, points, dict(self.params),
                        [*self.messages, _PREFIX + json.dumps(extra)])

    @classmethod
    def from_branches(cls, res: Branches) -> Curves:
        """Inverse of :meth:`to_branches` (a file saved by :meth:`save`, read back by
        :func:`~.branches.open_branches`)."""
        note = next((m for m in res.messages if m.startswith(_PREFIX)), None)
        if note is None:
            raise ValueError("not a file of curves (no curves message)")
        extra = json.loads(note[len(_PREFIX):])
        curves = [Curve(b.kind[: -len("-curve")], res.parameter, extra["param2"], b.values,
                        b.states[:, 0], b.mode) for b in res.branches]
        codim2 = [Codim2Point(e.kind, e.branch, e.value, v2, modes)
                  for e, (v2, modes) in zip(res.events, extra["codim2"], strict=True)]
        points = [CurvePoint(u.branch, u.value, v2)
                  for u, v2 in zip(res.points, extra["points2"], strict=True)]
        messages = [m for m in res.messages if not m.startswith(_PREFIX)]
        return cls(res.parameter, extra["param2"], res.model, curves, codim2, points,
                   dict(res.params), messages)

    def save(self, path: str | os.PathLike) -> Path:
        """Write ``path / branches.nc`` (:meth:`to_branches`, :meth:`Branches.save`)."""
        return self.to_branches().save(path)
