"""What continuation knows about one point of a branch: its spectrum and its summary.

At a point ``(x, p)`` of a branch of :class:`BranchProblem` the spectrum of the co-moving
linearisation ``A = dF/dv + c D`` (:class:`Spectrum`, with the neutral translation mode
removed) gives the stability (``max Re lambda < 0``) and the test functions of the event
detectors (:mod:`twistkit.continuation.detectors`):

* ``unaligned_max``: the largest real part among the eigenvalues other than the one aligned
  with the translation ``D V``: it changes sign at a branch point, Hopf or torus point;
* ``pd_test``: ``log |mu*|`` of the real negative Floquet multiplier ``mu*`` nearest the unit
  circle (:func:`~twistkit.continuation.floquet.period_doubling_test`, rotating waves of
  even mode only): it changes sign at a period doubling.

:class:`PointAnalysis` computes the :class:`PointData` of a point once and remembers it, so
that a traced point that is also a user point or an end of a located event is analysed once.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from twistkit.continuation.base import BranchEquations
from twistkit.continuation.floquet import Multipliers, period_doubling_test

__all__ = ["Spectrum", "PointData", "BranchProblem", "PointAnalysis", "period_doubling_value",
           "crossing_multiplier", "SPEED_TOL", "LEADING_KEPT"]

#: |c| above which a branch is reported as oscillating (rotating wave / periodic orbit).
SPEED_TOL = 1e-9
#: Eigenvalues of a point kept in its :class:`PointData` (the rightmost ones).
LEADING_KEPT = 6


@dataclass(frozen=True)
class Spectrum:
    """Co-moving eigenvalues at one point, with the neutral translation mode removed.

    Attributes
    ----------
    eigenvalues : ndarray of complex
        By decreasing real part, without :attr:`neutral`.
    neutral : complex or None
        The eigenvalue removed as the translation mode (``None`` if none qualified).
    aligned : complex or None
        The eigenvalue whose eigenvector is best aligned with ``D V`` whatever its size
        (``None`` if no cosine exceeds the alignment threshold or no vectors were computed).
    unaligned_max : float
        The largest real part of the eigenvalues other than :attr:`aligned`.

    Examples
    --------
    >>> s = Spectrum(np.array([-0.1 + 0j]), 1e-9 + 0j, 1e-9 + 0j, -0.1)
    >>> s.neutral_found, s.max_re
    (True, -0.1)
    """

    eigenvalues: np.ndarray
    neutral: complex | None
    aligned: complex | None
    unaligned_max: float

    @property
    def neutral_found(self) -> bool:
        """Whether an eigenvalue was removed as the translation mode."""
        return self.neutral is not None

    @property
    def max_re(self) -> float:
        """The largest real part (the point is stable when it is negative)."""
        return float(self.eigenvalues[0].real)


@dataclass(frozen=True)
class PointData:
    """Summary of one point of a branch (:meth:`PointAnalysis.at`).

    Attributes
    ----------
    r : float
        Mode-q amplitude of the state.
    max_re : float
        Largest real part of the spectrum (:attr:`Spectrum.max_re`).
    leading : ndarray of complex
        The ``LEADING_KEPT`` rightmost eigenvalues.
    speed : float
        The co-moving speed ``c``.
    pd_test : float or None
        Period-doubling test function (:func:`period_doubling_value`), ``None`` for an
        equilibrium or without Floquet data.
    neutral_found : bool
        Whether a translation eigenvalue was removed.
    neutral_re : float
        ``|Re|`` of the removed translation eigenvalue (0 if none).
    aligned_re : float or None
        Real part of the eigenvalue aligned with the translation (:attr:`Spectrum.aligned`).
    unaligned_max : float
        :attr:`Spectrum.unaligned_max`, the test function of the bifurcation detector.
    """

    r: float
    max_re: float
    leading: np.ndarray
    speed: float
    pd_test: float | None
    neutral_found: bool
    neutral_re: float
    aligned_re: float | None
    unaligned_max: float


class BranchProblem(BranchEquations, Protocol):
    """The equations of a branch plus what the detectors read at its points.

    Attributes
    ----------
    mode : int
        Wave number ``l`` of the branch.
    """

    mode: int

    def r(self, x: np.ndarray) -> float:
        """Mode-q amplitude of the state ``x``."""
        ...

    def spectrum(self, x: np.ndarray, p: float) -> Spectrum:
        """The co-moving spectrum at ``(x, p)``."""
        ...

    def floquet(self, x: np.ndarray, p: float, blocks: list[int] | None = None
                ) -> Multipliers | None:
        """Floquet multipliers of a rotating wave (``None`` for an equilibrium or without
        the Bloch structure)."""
        ...


def period_doubling_value(problem: BranchProblem, x: np.ndarray, p: float) -> float | None:
    """Period-doubling test function at a rotating wave:
    :func:`~twistkit.continuation.floquet.period_doubling_test` on the multipliers of the
    antiperiodic Bloch block ``l/2`` (the only one with real negative multipliers); ``None``
    for odd ``l`` or without Floquet data."""
    if problem.mode % 2:
        return None
    mult = problem.floquet(x, p, blocks=[problem.mode // 2])
    return None if mult is None else period_doubling_test(mult.mu)


def crossing_multiplier(problem: BranchProblem, x: np.ndarray, p: float, crit: complex
                        ) -> complex | None:
    """The Floquet multiplier of the co-moving eigenvalue ``crit`` at ``(x, p)``: that of the
    nearest eigenvalue of the Bloch blocks (``None`` without Floquet data)."""
    mult = problem.floquet(x, p)
    if mult is None or mult.lam.size == 0:
        return None
    return complex(mult.mu[int(np.argmin(np.abs(mult.lam - crit)))])


class PointAnalysis:
    """The :class:`PointData` of the points of one :class:`BranchProblem`, each computed once.

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.continuation.problem import RelativeEquilibriumProblem
    >>> prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4), modes=16)
    >>> rep = RelativeEquilibriumProblem(prob, "b1", 1)
    >>> d = PointAnalysis(rep).at(np.zeros(17), 0.2)
    >>> d.r, d.pd_test is None
    (0.0, True)
    """

    def __init__(self, problem: BranchProblem):
        self.problem = problem
        self._cache: dict[tuple[float, bytes], PointData] = {}

    def at(self, x: np.ndarray, p: float) -> PointData:
        """The summary of the point ``(x, p)``."""
        key = (float(p), np.asarray(x, dtype=float).tobytes())
        got = self._cache.get(key)
        if got is not None:
            return got
        rep = self.problem
        spec = rep.spectrum(x, p)
        lam = spec.eigenvalues
        c = float(x[-1])
        out = PointData(
            r=rep.r(x), max_re=float(lam[0].real), leading=lam[:LEADING_KEPT], speed=c,
            pd_test=period_doubling_value(rep, x, p) if abs(c) > SPEED_TOL else None,
            neutral_found=spec.neutral_found,
            neutral_re=abs(spec.neutral.real) if spec.neutral is not None else 0.0,
            aligned_re=None if spec.aligned is None else float(spec.aligned.real),
            unaligned_max=spec.unaligned_max,
        )
        self._cache[key] = out
        return out
