"""The outcome of a basin experiment: one record per sample, fractions with intervals."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from twistkit.experiments.basin.classify import wilson_interval
from twistkit.experiments.basin.options import KINDS, BasinOptions
from twistkit.io import provenance, write_netcdf
from twistkit.params import Params

__all__ = ["BasinResult"]


@dataclass
class BasinResult:
    """Outcome of :func:`run_basin`: one record per sample, in sample order.

    Attributes
    ----------
    params : Params
        The parameters of the run.
    options : BasinOptions
        The sampling and schedule.
    winding, kind, settled, certified : ndarray, shape (samples,)
        Final class (winding number and ``twisted``, ``modulated``, ``oscillating`` or
        ``other``); whether it settled before ``t_max``; whether settled by the certificate of
        the classical ring (module docstring).
    t_class : ndarray
        Time at which the final class was first observed (``t_final`` when unsettled).
    t_final, r, deviation : ndarray
        Time reached, leading-term amplitude and deviation from the nearest twisted state.
    status : ndarray of str
        ``success`` or the integrator's failure (the sample is then ``other``, unsettled).
    wall_s : float
        Wall time of the run in seconds.
    messages : list of str
        Notes of the run.

    Examples
    --------
    >>> import twistkit as tk
    >>> p = tk.Params(n=20, q=1, kappa=1 / 20, sigma=0.0, b1=0.0, b3=0.0)
    >>> res = tk.run_basin(p, tk.BasinOptions(samples=8, seed=1))
    >>> res.winding.tolist()
    [0, 0, -1, 0, 2, 0, 1, 0]
    >>> res.fraction(0)["count"], res.unclassified
    (5, 0)
    """

    params: Params
    options: BasinOptions
    winding: np.ndarray
    kind: np.ndarray
    settled: np.ndarray
    certified: np.ndarray
    t_class: np.ndarray
    t_final: np.ndarray
    r: np.ndarray
    deviation: np.ndarray
    status: np.ndarray
    wall_s: float = 0.0
    messages: list[str] = field(default_factory=list)

    @property
    def samples(self) -> int:
        return len(self.winding)

    @property
    def unclassified(self) -> int:
        """Samples that did not settle (counted, never dropped)."""
        return int(np.sum(~self.settled))

    @property
    def ok(self) -> bool:
        """Whether every sample settled."""
        return self.unclassified == 0

    def fractions(self) -> list[dict[str, Any]]:
        """Counts and fractions (of all samples) per settled class with Wilson 95 % intervals.

        Sorted by winding, then kind.  Unsettled samples are reported by :attr:`unclassified`.
        """
        out = []
        settled = self.settled
        keys = sorted({(int(w), str(k)) for w, k, s in
                       zip(self.winding, self.kind, settled, strict=True) if s},
                      key=lambda x: (x[0], KINDS.index(x[1])))
        for w, k in keys:
            c = int(np.sum(settled & (self.winding == w) & (self.kind == k)))
            lo, hi = wilson_interval(c, self.samples)
            out.append({"winding": w, "kind": k, "count": c, "fraction": c / self.samples,
                        "ci": [lo, hi]})
        return out

    def fraction(self, winding: int, kind: str | None = "twisted") -> dict[str, Any]:
        """Count, fraction and Wilson interval of settled samples of one class (``kind=None``:
        every kind of that winding)."""
        sel = self.settled & (self.winding == int(winding))
        if kind is not None:
            sel &= self.kind == kind
        c = int(np.sum(sel))
        lo, hi = wilson_interval(c, self.samples)
        return {"winding": int(winding), "kind": kind, "count": c,
                "fraction": c / self.samples, "ci": [lo, hi]}

    def target(self) -> dict[str, Any]:
        """The target's basin: settled at the q-twisted state."""
        return self.fraction(self.params.q, "twisted")

    def summary(self) -> dict[str, Any]:
        """The ``--json`` object."""
        done = self.t_class[self.settled]
        return {
            "samples": self.samples,
            "fractions": self.fractions(),
            "unclassified": self.unclassified,
            "target": self.target(),
            "t_class_median": float(np.median(done)) if len(done) else None,
            "t_class_max": float(np.max(done)) if len(done) else None,
            "certified": int(np.sum(self.certified)),
            "failed": int(np.sum(self.status != "success")),
            "wall_s": round(self.wall_s, 3),
        }

    def to_dataset(self):
        """Per-sample records as an ``xarray.Dataset`` over ``sample`` (with provenance)."""
        import xarray as xr

        data = {
            "winding": ("sample", self.winding.astype(np.int64)),
            "kind": ("sample", self.kind.astype(str)),
            "settled": ("sample", self.settled.astype(bool)),
            "certified": ("sample", self.certified.astype(bool)),
            "t_class": ("sample", self.t_class),
            "t_final": ("sample", self.t_final),
            "r": ("sample", self.r),
            "deviation": ("sample", self.deviation),
            "status": ("sample", self.status.astype(str)),
        }
        attrs = provenance(kind="basin", params=json.dumps(self.params.to_dict()),
                           options=json.dumps(self.options.to_dict()),
                           wall_s=self.wall_s)
        return xr.Dataset(data, coords={"sample": np.arange(self.samples)}, attrs=attrs)

    def save(self, path: str | os.PathLike) -> Path:
        """Write :meth:`to_dataset` atomically as NetCDF."""
        return write_netcdf(self.to_dataset(), path)

    def to_record(self) -> dict[str, Any]:
        """Plain-JSON form (the grid store's point file); :meth:`from_record` inverts it."""
        return {
            "params": self.params.to_dict(),
            "options": self.options.to_dict(),
            "winding": self.winding.tolist(),
            "kind": self.kind.tolist(),
            "settled": self.settled.tolist(),
            "certified": self.certified.tolist(),
            "t_class": self.t_class.tolist(),
            "t_final": self.t_final.tolist(),
            "r": self.r.tolist(),
            "deviation": self.deviation.tolist(),
            "status": self.status.tolist(),
            "wall_s": self.wall_s,
            "messages": list(self.messages),
        }

    @classmethod
    def from_record(cls, rec: Mapping[str, Any]) -> BasinResult:
        """The result of a record of :meth:`to_record`."""
        return cls(
            params=Params(**rec["params"]),
            options=BasinOptions(**rec["options"]),
            winding=np.array(rec["winding"], dtype=np.int64),
            kind=np.array(rec["kind"], dtype=object),
            settled=np.array(rec["settled"], dtype=bool),
            certified=np.array(rec["certified"], dtype=bool),
            t_class=np.array(rec["t_class"], dtype=float),
            t_final=np.array(rec["t_final"], dtype=float),
            r=np.array(rec["r"], dtype=float),
            deviation=np.array(rec["deviation"], dtype=float),
            status=np.array(rec["status"], dtype=object),
            wall_s=float(rec.get("wall_s", 0.0)),
            messages=list(rec.get("messages", [])),
        )

