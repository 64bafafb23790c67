"""Matrix-free operators of a branch: the co-moving Jacobian, its Bloch blocks, the
circulant preconditioner and the bordered systems of Newton and the tangent.

Every product costs one Jacobian-vector product of the model (``problem.jvp``: O(n) on a
ring by windowed sums, O(n log n) on the CL grid by FFT) and one spectral derivative
(FFT); nothing of size ``n^2`` is formed.

The preconditioner is the circulant matrix nearest (in the Frobenius norm, T. Chan 1988) to
the co-moving Jacobian ``A = dF/dv + c D`` at the state: with ``z = exp(i (theta + v))``,
offset weights ``w(d)`` of the coupling (``problem.circulant_row()``) and the circular
autocorrelation ``R(d) = (1/n) sum_k conj(z_k) z_{k+d}`` (one FFT), its symbol is

    lambda_k = (1/n) sum_d w(d) Re(e^{i sigma} R(d)) (e^{2 pi i k d / n} - 1)
               - b1 - 3 b3 <v^2> + 2 pi i k c,

which at ``v = 0`` is exactly the twisted state's Jacobian
(:func:`twistkit.theory.spectrum.circulant_eigenvalues`).  Bordered systems
``[[A, B], [C, E]]`` are preconditioned by block elimination with ``A`` replaced by that
circulant: ``y = S^{-1} (g - C P^{-1} f)``, ``x = P^{-1} f - P^{-1} B y`` with the small
Schur complement ``S = E - C P^{-1} B``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.fft as sfft
from scipy.sparse.linalg import LinearOperator

from twistkit.continuation.jacobian import spectral_derivative

__all__ = ["Linearisation", "comoving_matvec", "circulant_symbol", "CirculantInverse",
           "BlochBlock",
           "bordered_operator", "bordered_preconditioner", "coupling_apply",
           "symmetric_part_matvec", "essential_edge", "SYMBOL_FLOOR"]

#: ``|c|`` up to which the co-moving speed counts as zero (sigma = 0, where ``c`` is the
#: phase condition's multiplier at rounding level), as
#: :data:`twistkit.continuation.problem.SYMMETRIC_C`.
SYMMETRIC_C = 1e-12
#: Smallest modulus of a preconditioner eigenvalue, relative to the largest (a twisted
#: state at its bifurcation has a zero eigenvalue; the bordering carries that direction).
SYMBOL_FLOOR = 1e-10


class Linearisation:
    """``A = dF/dv + c D`` at ``(v, c, p)`` of a branch's equations ``rep``, with what every
    product shares computed once: ``a = e^{i sigma} conj(z)``, ``z = exp(i (theta + v))``
    and the diagonal ``delta = Re(a S(z)) + b1 + 3 b3 v^2``, so that a product is one
    coupling product ``S(z dv)`` (the model's windowed sums on the ring or FFT convolution,
    O(n) / O(n log n)) and, for ``c != 0``, one spectral derivative:
    ``A dv = Re(a S(z dv)) - delta dv + c D dv``, the model's ``jvp`` (checked against it
    in the tests)."""

    def __init__(self, rep: Any, v: np.ndarray, c: float, p: float):
        prob = rep.model_at(p)
        self.apply = _coupling(prob)
        self.z = np.exp(1j * (rep.theta + v))
        self.a = np.exp(1j * prob.params.sigma) * np.conj(self.z)
        d1, d3 = rep._gain_shift(p)
        self.delta = (np.real(self.a * self.apply(self.z)) + prob.params.b1 + d1
                      + 3 * (prob.params.b3 + d3) * v * v)
        # c at rounding level (sigma = 0) is dropped, as the dense Jacobian drops it
        self.c = float(c) if abs(c) > SYMMETRIC_C else 0.0

    def __call__(self, dv: np.ndarray) -> np.ndarray:
        out = np.real(self.a * self.apply(self.z * dv))
        out -= self.delta * dv
        if self.c:
            out += self.c * spectral_derivative(dv)
        return out

    def transpose(self, y: np.ndarray) -> np.ndarray:
        """``A^T y = Re(z S(a y)) - delta y - c D y`` for an even coupling (``S`` symmetric)
        and the skew spectral derivative ``D``: one coupling product, as :meth:`__call__`."""
        out = np.real(self.z * self.apply(self.a * y))
        out -= self.delta * y
        if self.c:
            out -= self.c * spectral_derivative(y)
        return out


def _coupling(prob: Any):
    """The model's coupling product ``S(u) = (1/n) sum_d w(d) u_{k+d}``: the graph's own
    (KM: windowed sums on the ring), the grid convolution (CL), else by FFT."""
    from twistkit.models.continuum import ContinuumProblem
    from twistkit.models.network import KuramotoProblem

    if isinstance(prob, KuramotoProblem):
        return prob.graph.apply
    if isinstance(prob, ContinuumProblem):
        return prob.convolve
    return lambda u: coupling_apply(prob, u)


def comoving_matvec(rep: Any, v: np.ndarray, c: float, p: float, dv: np.ndarray
                    ) -> np.ndarray:
    """``(dF/dv + c D) dv`` at ``(v, c, p)`` of a branch's equations ``rep`` (the model's
    analytic ``jvp`` with the gain shift of ``rep``, plus the spectral derivative)."""
    d1, d3 = rep._gain_shift(p)
    out = rep.model_at(p).jvp(v, dv)
    if d1 or d3:
        out = out - (d1 + 3 * d3 * v * v) * dv
    if c:
        out = out + c * spectral_derivative(dv)
    return out


def circulant_symbol(rep: Any, v: np.ndarray, c: float, p: float) -> np.ndarray:
    """Eigenvalues ``lambda_k`` (``k = 0..n-1``, FFT order) of the circulant nearest to the
    co-moving Jacobian at ``(v, c, p)`` (module docstring)."""
    prob = rep.model_at(p)
    n = rep.n
    params = prob.params
    row = prob.circulant_row()
    if row is None:
        raise ValueError("the matrix-free path needs a circulant coupling")
    z = np.exp(1j * (rep.theta + v))
    zh = sfft.fft(z)
    # R(d) = (1/n) sum_k conj(z_k) z_{k+d}
    corr = sfft.ifft(np.abs(zh) ** 2) / n
    cd = np.asarray(row, dtype=float) * np.real(np.exp(1j * params.sigma) * corr) / n
    d1, d3 = rep._gain_shift(p)
    gain = params.b1 + d1 + 3 * (params.b3 + d3) * float(np.mean(v * v))
    lam = n * sfft.ifft(cd) - cd.sum() - gain
    k = sfft.fftfreq(n, d=1.0 / n)
    if n % 2 == 0:
        k[n // 2] = 0.0
    return lam + 2j * np.pi * k * c


class CirculantInverse:
    """``P^{-1}`` for the circulant ``P`` of symbol ``lam`` (FFT), with ``|lam|`` floored at
    :data:`SYMBOL_FLOOR` of its largest."""

    def __init__(self, lam: np.ndarray):
        lam = np.asarray(lam, dtype=complex)
        floor = SYMBOL_FLOOR * max(float(np.max(np.abs(lam))), 1.0)
        small = np.abs(lam) < floor
        lam = np.where(small, floor + 0j, lam)
        self.inv = 1.0 / lam
        # a real circulant: real vectors by half-length real FFTs
        self.half = self.inv[: lam.size // 2 + 1]

    def __call__(self, f: np.ndarray) -> np.ndarray:
        if np.isrealobj(f):
            return sfft.irfft(sfft.rfft(f) * self.half, f.shape[-1])
        return sfft.ifft(sfft.fft(f) * self.inv)


class BlochBlock:
    """Bloch block ``j`` of a shift-invariant operator on ``n = l m`` nodes as an ``m``-dim
    operator: ``B_j phi = (A psi)[:m]`` with ``psi_{s m + i} = w^{j s} phi_i``,
    ``w = exp(2 pi i / l)``; real for ``j = 0`` and ``j = l / 2``."""

    def __init__(self, n: int, period: int, j: int):
        self.n, self.m, self.l = n, period, n // period
        self.j = j % self.l
        self.real = self.j == 0 or 2 * self.j == self.l
        ph = np.exp(2j * np.pi * self.j * np.arange(self.l) / self.l)
        if self.real:
            ph = ph.real.round()
        self.phase = ph

    def tile(self, phi: np.ndarray) -> np.ndarray:
        """``psi`` of the block vector ``phi``."""
        return (self.phase[:, None] * phi[None, :]).reshape(-1)

    def operator(self, matvec) -> LinearOperator:
        """The block of the real operator ``matvec`` (a function of a real vector)."""
        m = self.m
        if self.real:
            return LinearOperator((m, m), matvec=lambda x: matvec(self.tile(
                np.asarray(x, dtype=float).ravel()))[:m], dtype=float)

        def cmv(x: np.ndarray) -> np.ndarray:
            psi = self.tile(np.asarray(x, dtype=complex).ravel())
            return (matvec(psi.real) + 1j * matvec(psi.imag))[:m]

        return LinearOperator((m, m), matvec=cmv, dtype=complex)

    def preconditioner(self, inverse: CirculantInverse):
        """The block's restriction of the circulant inverse, as a function of a block vector
        (the tiled vector has Fourier modes ``k = j mod l`` only, which ``P^{-1}`` keeps)."""
        m = self.m

        def apply(x: np.ndarray) -> np.ndarray:
            return inverse(self.tile(np.asarray(x).ravel()))[:m]

        return apply


def bordered_operator(top, cols: np.ndarray, rows: np.ndarray, corner: np.ndarray
                      ) -> LinearOperator:
    """``[[A, B], [C, E]]`` with ``A`` the function ``top`` (n -> n), ``B = cols`` (n x e),
    ``C = rows`` (e x n), ``E = corner`` (e x e)."""
    n, e = cols.shape

    def mv(d: np.ndarray) -> np.ndarray:
        d = np.asarray(d, dtype=float).ravel()
        x, y = d[:n], d[n:]
        return np.concatenate([top(x) + cols @ y, rows @ x + corner @ y])

    return LinearOperator((n + e, n + e), matvec=mv, dtype=float)


def bordered_preconditioner(inverse: CirculantInverse, cols: np.ndarray, rows: np.ndarray,
                            corner: np.ndarray) -> LinearOperator:
    """Block elimination of ``[[P, B], [C, E]]`` with the circulant ``P`` (module
    docstring): one FFT solve per application after ``e`` of them here."""
    n, e = cols.shape
    pb = np.column_stack([inverse(cols[:, i]) for i in range(e)])
    schur = corner - rows @ pb
    try:
        sinv = np.linalg.inv(schur)
    except np.linalg.LinAlgError:
        sinv = np.linalg.pinv(schur)

    def mv(r: np.ndarray) -> np.ndarray:
        r = np.asarray(r, dtype=float).ravel()
        pf = inverse(r[:n])
        y = sinv @ (r[n:] - rows @ pf)
        return np.concatenate([pf - pb @ y, y])

    return LinearOperator((n + e, n + e), matvec=mv, dtype=float)


def coupling_apply(prob: Any, u: np.ndarray) -> np.ndarray:
    """``S(u)_k = (1/n) sum_d w(d) u_{k+d}`` of a circulant coupling (offset weights
    ``prob.circulant_row()``), by FFT."""
    row = np.asarray(prob.circulant_row(), dtype=float)
    n = row.size
    # sum_d w(d) u_{k+d}: correlation, fft(u) * conj(fft(w)) for real w
    return sfft.ifft(sfft.fft(u) * np.conj(sfft.fft(row))) / n


def symmetric_part_matvec(rep: Any, v: np.ndarray, p: float, y: np.ndarray) -> np.ndarray:
    """``(A + A^T) y / 2`` for ``A = dF/dv`` at ``(v, p)`` (``c D`` is skew and drops out).

    With ``a = exp(i sigma) conj(z)`` the Jacobian is ``A y = Re(a S(z y)) - delta y`` and,
    for an even real coupling, ``A^T y = Re(z S(a y)) - delta y``: both are coupling
    products (the transpose is what Bendixson's bound on the real parts needs)."""
    prob = rep.model_at(p)
    z = np.exp(1j * (rep.theta + v))
    a = np.exp(1j * prob.params.sigma) * np.conj(z)
    ay = comoving_matvec(rep, v, 0.0, p, y)
    delta = np.real(a * coupling_apply(prob, z * y)) - ay  # delta * y
    aty = np.real(z * coupling_apply(prob, a * y)) - delta
    return 0.5 * (ay + aty)


def essential_edge(rep: Any, v: np.ndarray, p: float) -> float:
    """``max_k (-delta_k)``, the right edge of the range of the diagonal part of ``dF/dv``
    (``delta`` as in :func:`symmetric_part_matvec`): where the essential spectrum of the
    continuum operator ends and the eigenvalues of the ring cluster."""
    prob = rep.model_at(p)
    z = np.exp(1j * (rep.theta + v))
    a = np.exp(1j * prob.params.sigma) * np.conj(z)
    d1, d3 = rep._gain_shift(p)
    delta = (np.real(a * coupling_apply(prob, z)) + prob.params.b1 + d1
             + 3 * (prob.params.b3 + d3) * v * v)
    return float(np.max(-delta))
