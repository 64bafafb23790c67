"""Floquet multipliers of rotating waves from the co-moving spectrum, by Bloch blocks.

A rotating wave ``v(x, t) = V(x - c t)`` of a mode-``l`` branch is periodic with period
``T = 1 / (l |c|)``: after ``T`` the profile has moved by ``sign(c) / l``, which maps ``V``
onto itself (its ``Z_l`` symmetry).  In the co-moving frame a perturbation grows like
``exp(lambda t) phi(x - c t)`` with ``(lambda, phi)`` an eigenpair of ``A = dF/dv + c D``
(:meth:`~.problem.RelativeEquilibriumProblem.spectrum`).  ``A`` commutes with the shift by
``1/l`` (``m = N / l`` nodes), so its eigenvectors can be chosen in the Bloch blocks
``j = 0..l-1``, ``phi(x + 1/l) = w^j phi(x)`` with ``w = exp(2 pi i / l)``; block ``j`` is the
``m x m`` matrix ``B_j = sum_s A[:m, s m:(s+1) m] w^{j s}``.  Over one period the monodromy
maps ``phi`` to ``exp(lambda T) phi(x - sign(c)/l) = exp(lambda T) w^{-sign(c) j} phi``, so
the Floquet multipliers are

    mu = exp(lambda T - 2 pi i sign(c) j / l)        (one per eigenvalue of B_j).

Consequences used by the event detectors (:mod:`.detectors`):

* block 0, real ``lambda``: ``mu > 0``; a crossing is a branch point of periodic orbits
  (multiplier ``+1``); the translation / time-shift mode gives the trivial ``mu = 1``;
* block ``l/2`` (``l`` even, ``w^{l/2} = -1``), real ``lambda``: ``mu = -exp(lambda T) < 0``;
  its crossing of ``|mu| = 1`` is a **period doubling** (the multiplier passes ``-1``; the new
  orbit has the symmetry ``Z_{l/2}`` and period ``2 T``);
* a complex pair, or any crossing in a block ``0 < j < l/2``: a complex pair of
  multipliers crosses the unit circle away from ``+-1``: a **torus** (Neimark-Sacker)
  bifurcation.

For odd ``l`` no real multiplier is negative, so these rotating waves cannot period-double.
The formula is checked in ``tests/test_continuation_floquet.py`` against the monodromy of
the KM obtained by integrating the variational equation (an independent route).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Multipliers", "bloch_block", "bloch_eigenvalues", "floquet_multipliers",
           "period_doubling_test", "crossing_kind"]

#: A multiplier is real when ``|Im mu| <= REAL_TOL |mu|`` (blocks 0 and ``l/2`` are real
#: matrices, so their real eigenvalues give exactly real multipliers).
REAL_TOL = 1e-9


@dataclass(frozen=True)
class Multipliers:
    """Floquet data of one rotating wave: co-moving eigenvalues ``lam``, their Bloch
    ``block`` (``j``), the multipliers ``mu`` over the period ``period``."""

    lam: np.ndarray
    block: np.ndarray
    mu: np.ndarray
    period: float


def bloch_block(rows: np.ndarray, period: int, j: int) -> np.ndarray:
    """Bloch block ``B_j = sum_s A[:m, s m:(s+1) m] w^{j s}``, ``w = exp(2 pi i / l)``, of a
    matrix ``A`` commuting with the shift by ``m = period`` of ``N = l m`` nodes, from its
    first ``m`` rows ``rows``; real for ``j = 0`` and ``j = l / 2``.

    Examples
    --------
    >>> import numpy as np
    >>> a = np.arange(16.0).reshape(4, 4)
    >>> bloch_block(a[:2], 2, 1).tolist()  # a[:2, :2] - a[:2, 2:]
    [[-2.0, -2.0], [-2.0, -2.0]]
    """
    m = int(period)
    l = rows.shape[1] // m
    cols = rows[:m].reshape(m, l, m)
    if j % l == 0:
        return cols.sum(axis=1)
    if 2 * (j % l) == l:
        return cols[:, 0::2].sum(axis=1) - cols[:, 1::2].sum(axis=1)
    return np.tensordot(cols, np.exp(2j * np.pi * j * np.arange(l) / l), axes=([1], [0]))


def bloch_eigenvalues(rows: np.ndarray, period: int, blocks=None, vectors0: bool = False):
    """Eigenvalues of a real matrix that commutes with the shift by ``period`` nodes, block
    by block (module docstring), from its first ``period`` rows ``rows`` (shape ``(m, N)``).

    ``blocks`` (default all ``0..l-1``) picks the blocks.  Blocks ``j`` and ``l - j`` are
    complex conjugates (``A`` is real), so only ``j <= l / 2`` are solved and the others
    are their conjugates.  Returns ``(lam, block)``, ordered by block; with ``vectors0``
    also the eigenvectors of block 0 on one period (its columns belong to the first
    eigenvalues; block 0 must be among ``blocks``).

    Examples
    --------
    >>> import numpy as np
    >>> a = np.array([[0., 1., 2., 1.], [1., 0., 1., 2.], [2., 1., 0., 1.], [1., 2., 1., 0.]])
    >>> lam, j = bloch_eigenvalues(a[:2], 2)
    >>> bool(np.allclose(np.sort(lam.real), np.sort(np.linalg.eigvalsh(a))))
    True
    """
    m = int(period)
    l = rows.shape[1] // m
    want = range(l) if blocks is None else sorted({int(b) % l for b in blocks})
    lams, labels = [], []
    solved: dict[int, np.ndarray] = {}
    vec0 = None
    for j in want:
        k = min(j, l - j)
        if k not in solved:
            b = bloch_block(rows, m, k)
            if k == 0 and vectors0:
                solved[k], vec0 = np.linalg.eig(b)
            else:
                solved[k] = np.linalg.eigvals(b)
        lam = solved[k] if k == j else np.conj(solved[k])
        lams.append(lam)
        labels.append(np.full(lam.size, j))
    out = np.concatenate(lams).astype(complex), np.concatenate(labels)
    return (*out, vec0) if vectors0 else out


def floquet_multipliers(lam: np.ndarray, block: np.ndarray, mode: int, c: float
                        ) -> Multipliers:
    """``mu = exp(lambda T - 2 pi i sign(c) j / l)``, ``T = 1 / (l |c|)`` (module docstring).

    Examples
    --------
    >>> m = floquet_multipliers(np.array([0.0, 0.0]), np.array([0, 1]), 2, 0.05)
    >>> m.period, [complex(round(z.real, 12), round(z.imag, 12)) for z in m.mu]
    (10.0, [(1+0j), (-1+0j)])
    """
    period = 1.0 / (mode * abs(c))
    phase = -2j * np.pi * np.sign(c) * np.asarray(block) / mode
    mu = np.exp(np.asarray(lam, dtype=complex) * period + phase)
    # blocks 0 and l/2 are real matrices: keep their real eigenvalues' multipliers real
    real = np.abs(mu.imag) <= REAL_TOL * np.abs(mu)
    mu = np.where(real, mu.real + 0j, mu)
    return Multipliers(np.asarray(lam, dtype=complex), np.asarray(block), mu, period)


def period_doubling_test(mu: np.ndarray) -> float | None:
    """Test function of period doubling: ``log |mu*|`` for the real negative multiplier
    ``mu*`` nearest the unit circle (``None`` if there is none).  It changes sign where
    ``mu*`` passes ``-1``.

    Examples
    --------
    >>> period_doubling_test(np.array([1.0, -0.5, -2.0, 0.3 + 0.4j]))  # -0.5 and -2: |log|
    -0.6931471805599453
    >>> period_doubling_test(np.array([1.0, 0.5])) is None
    True
    """
    mu = np.asarray(mu, dtype=complex)
    neg = mu[(np.abs(mu.imag) <= REAL_TOL * np.abs(mu)) & (mu.real < 0)]
    if neg.size == 0:
        return None
    logs = np.log(np.abs(neg.real))
    return float(logs[int(np.argmin(np.abs(logs)))])


#: A crossing multiplier counts as ``+1`` / ``-1`` when its argument is within this of
#: ``0`` / ``pi`` (radians); otherwise it is one of a complex pair (torus).
ARG_TOL = 1e-6


def crossing_kind(mu: complex | None, lam: complex, oscillating: bool) -> str:
    """Kind of a bifurcation where eigenvalue ``lam`` (multiplier ``mu``) crosses.

    Equilibria (``oscillating`` false): ``branch-point`` for a real ``lam``, ``hopf`` for a
    complex pair.  Rotating waves: by the multiplier's argument on the unit circle,
    ``branch-point`` (``+1``), ``period-doubling`` (``-1``) or ``torus`` (a complex pair);
    without multipliers (``mu`` ``None``: no Bloch structure) a complex ``lam`` is a torus
    and a real one a branch point.

    Examples
    --------
    >>> crossing_kind(-1.0 + 0j, 0.0, True), crossing_kind(1j, 0.0, True)
    ('period-doubling', 'torus')
    >>> crossing_kind(None, 0.3j, False)
    'hopf'
    """
    complex_lam = abs(complex(lam).imag) > 1e-8
    if not oscillating:
        return "hopf" if complex_lam else "branch-point"
    if mu is None:
        return "torus" if complex_lam else "branch-point"
    arg = abs(float(np.angle(mu)))
    if arg <= ARG_TOL:
        return "branch-point"
    if arg >= np.pi - ARG_TOL:
        return "period-doubling"
    return "torus"
