"""Graphs and their coupling operators.

Every graph exposes one operation, :meth:`Coupling.apply`, which returns the normalised
weighted sums ``(1/n) sum_j w_kj z_j`` for a complex vector ``z``.  With
``z_j = exp(i u_j)`` the coupling term of eq. (eqn:dsys) is

    (1/n) sum_j w_kj sin(u_j - u_k + sigma) = Im( exp(-i (u_k - sigma)) (1/n) sum_j w_kj z_j ),

so a single complex "matrix-vector product" serves the Kuramoto model for any graph.

The nearest-neighbour graph of section 1.3 has ``w_kj = 1`` iff ``|k - j| <= n kappa`` or
``|k - j| >= n (1 - kappa)`` (self-loop included), i.e. iff the cyclic distance of ``k`` and
``j`` is at most ``p = floor(n kappa)``.  Its sums are window sums of width ``2p + 1``,
computed in O(n) by prefix sums; at ``kappa = 1/2`` (or whenever ``2p + 1 >= n``) every node
is a neighbour and the sums are the mean field, also O(n).  :class:`DenseCoupling` is the
O(n^2) reference used by the tests.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

from .params import ParameterError

__all__ = [
    "Coupling",
    "RingCoupling",
    "CompleteCoupling",
    "DenseCoupling",
    "ring_radius",
    "make_graph",
    "GRAPH_KINDS",
]


def ring_radius(n: int, kappa: float) -> int:
    """``p = floor(n kappa)``, the number of neighbours on each side (section 1.3).

    A relative slack of ``1e-12`` makes products such as ``10 * 0.3`` (``2.9999999999999996``
    in floating point) count as the integers they denote.
    """
    return int(math.floor(n * kappa * (1.0 + 1e-12)))


class Coupling(ABC):
    """A weighted graph on ``n`` nodes, seen through its normalised coupling sums.

    Subclasses implement :meth:`apply`; :meth:`dense` gives the weight matrix (tests only).
    ``circulant`` is ``True`` when ``w_kj`` depends only on ``(j - k) mod n``; then
    :meth:`offset_weights` gives ``w(d) = w_{k, k+d}``.
    """

    n: int
    kind: str = "graph"
    circulant: bool = False

    @abstractmethod
    def apply(self, z: np.ndarray) -> np.ndarray:
        """Return ``(1/n) sum_j w_kj z_j`` along the last axis of ``z``."""

    def dense(self) -> np.ndarray:
        """The ``n x n`` weight matrix ``W`` (for tests and small graphs)."""
        eye = np.eye(self.n, dtype=complex)
        return np.real(self.apply(eye.T).T * self.n)

    def offset_weights(self) -> np.ndarray:
        """``w(d)`` for ``d = 0..n-1`` of a circulant graph."""
        if not self.circulant:
            raise TypeError(f"{self.kind} graph is not circulant")
        return self.dense()[0]

    def twisted_sums(self, q: int, sigma: float) -> np.ndarray:
        """``(1/n) sum_j w_kj sin(2 pi q (j - k)/n + sigma)`` for every node ``k``.

        For a circulant graph this is the same for every ``k``, and ``omega`` plus it is
        ``Omega_D^n`` of eq. (eqn:ts).  It is computed from the actual weights.
        """
        k = np.arange(1, self.n + 1)
        theta = 2 * np.pi * q * k / self.n
        z = np.exp(1j * theta)
        return np.imag(np.exp(-1j * (theta - sigma)) * self.apply(z))

    def describe(self) -> dict:
        """JSON-serialisable description stored in output attributes."""
        return {"kind": self.kind, "n": self.n, "circulant": self.circulant}


class RingCoupling(Coupling):
    """The ``floor(n kappa)``-nearest-neighbour ring of section 1.3 (self-loop included)."""

    kind = "ring"
    circulant = True

    def __init__(self, n: int, kappa: float):
        if n < 3:
            raise ParameterError("n", n, "an integer n >= 3")
        if not (0 < kappa <= 0.5):
            raise ParameterError("kappa", kappa, "0 < kappa <= 1/2")
        self.n = int(n)
        self.kappa = float(kappa)
        self.p = ring_radius(self.n, self.kappa)
        if 2 * self.p + 1 > self.n:
            raise ValueError("use CompleteCoupling when the window covers every node")

    def apply(self, z: np.ndarray) -> np.ndarray:
        n, p = self.n, self.p
        z = np.asarray(z)
        ext = np.concatenate([z[..., n - p :], z, z[..., :p]], axis=-1)
        cs = np.cumsum(ext, axis=-1)
        out = cs[..., 2 * p :].copy()
        out[..., 1:] -= cs[..., : n - 1]
        return out / n

    def offset_weights(self) -> np.ndarray:
        w = np.zeros(self.n)
        w[: self.p + 1] = 1.0
        if self.p:
            w[-self.p :] = 1.0
        return w

    def twisted_sums(self, q: int, sigma: float) -> np.ndarray:
        d = np.arange(-self.p, self.p + 1)
        val = math.fsum(np.sin(2 * np.pi * q * d / self.n + sigma)) / self.n
        return np.full(self.n, val)

    def describe(self) -> dict:
        return {**super().describe(), "kappa": self.kappa, "p": self.p}


class CompleteCoupling(Coupling):
    """The complete simple graph (``kappa = 1/2``): every ``w_kj = 1``, self-loop included."""

    kind = "complete"
    circulant = True

    def __init__(self, n: int):
        if n < 3:
            raise ParameterError("n", n, "an integer n >= 3")
        self.n = int(n)

    def apply(self, z: np.ndarray) -> np.ndarray:
        z = np.asarray(z)
        return np.broadcast_to(z.mean(axis=-1, keepdims=True), z.shape).copy()

    def offset_weights(self) -> np.ndarray:
        return np.ones(self.n)

    def twisted_sums(self, q: int, sigma: float) -> np.ndarray:
        d = np.arange(self.n)
        val = math.fsum(np.sin(2 * np.pi * q * d / self.n + sigma)) / self.n
        return np.full(self.n, val)


class DenseCoupling(Coupling):
    """Any weight matrix, applied as a dense matrix-vector product (O(n^2)).

    This is the reference implementation the fast operators are tested against.
    """

    kind = "dense"

    def __init__(self, weights: np.ndarray, circulant: bool | None = None):
        w = np.asarray(weights, dtype=float)
        if w.ndim != 2 or w.shape[0] != w.shape[1]:
            raise ParameterError("adjacency", w.shape, "a square n x n matrix", "not square")
        self.n = w.shape[0]
        self.w = w
        if circulant is None:
            circulant = bool(
                all(np.array_equal(np.roll(w[0], k), w[k]) for k in range(self.n))
            )
        self.circulant = circulant

    def apply(self, z: np.ndarray) -> np.ndarray:
        return (np.asarray(z) @ self.w.T) / self.n

    def dense(self) -> np.ndarray:
        return self.w.copy()


GRAPH_KINDS = ("ring", "complete")


def make_graph(kind: str, n: int, kappa: float) -> Coupling:
    """Build a graph by name.

    ``ring`` is the ``floor(n kappa)``-nearest-neighbour graph; it becomes the complete graph
    automatically when its window covers every node (``kappa = 1/2``).  ``complete`` requires
    ``kappa = 1/2``.
    """
    if kind == "ring":
        p = ring_radius(n, kappa)
        if 2 * p + 1 >= n:
            return CompleteCoupling(n)
        return RingCoupling(n, kappa)
    if kind == "complete":
        if kappa != 0.5:
            raise ParameterError(
                "kappa", kappa, "kappa = 1/2 for --graph complete (use --graph ring otherwise)"
            )
        return CompleteCoupling(n)
    raise ParameterError("graph", kind, "one of " + ", ".join(GRAPH_KINDS), "unknown")
