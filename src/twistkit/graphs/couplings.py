"""Graphs and their coupling operators.

Every graph exposes one operation, :meth:`Coupling.apply`, which returns the normalised
weighted sums ``(1/n) sum_j w_kj z_j`` for a complex vector ``z``.  With
``z_j = exp(i u_j)`` the coupling term of eq. (1) is

    (1/n) sum_j w_kj sin(u_j - u_k + sigma) = Im( exp(-i (u_k - sigma)) (1/n) sum_j w_kj z_j ),

so a single complex "matrix-vector product" serves the Kuramoto model for any graph.

The operator is chosen by the structure of the graph: O(n) window sums for the circulant
nearest-neighbour ring (:class:`RingCoupling`, :class:`WindowCoupling`) and the mean field
(:class:`CompleteCoupling`); an O(nnz) sparse product for sparse graphs
(:class:`SparseCoupling`, SciPy CSR); a BLAS product for dense ones (:class:`DenseCoupling`);
and :class:`SumCoupling` for a deterministic window plus sparse random edges (the
``w-random`` graph of the nearest-neighbour graphon).  Random graphs, graphons and
adjacency files are built in :mod:`twistkit.graphs`; :func:`make_graph` and
:class:`GraphSpec` build any of them by name.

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
from typing import Any

import numpy as np

from twistkit.errors import ParameterError

__all__ = [
    "MAX_COUPLING",
    "RING",
    "COMPLETE",
    "CIRCULANT",
    "DENSE",
    "Coupling",
    "circulant_dense",
    "RingCoupling",
    "CompleteCoupling",
    "DenseCoupling",
    "WindowCoupling",
    "SparseCoupling",
    "SumCoupling",
    "CirculantCoupling",
    "LowRankCoupling",
    "low_rank_factors",
    "ring_radius",
]

#: Largest mean coupling ``(1/n) sum_j w_kj`` of a graph (``int W`` of a kernel): a coupling
#: of strength ``c`` turns the phases at rates up to ``c``, and a phase beyond ``1e12`` is
#: not resolved in double precision even over one unit of time (the bound of
#: :func:`twistkit.guards.check_phase_range`).  Adjacency files and kernels beyond it are
#: refused, naming the option that gave them.
MAX_COUPLING = 1e12


#: Structures a compiled kernel applies directly (:meth:`Coupling.compiled_form`): a sliding
#: window, the total sum, a circulant row, a dense matrix.
RING, COMPLETE, CIRCULANT, DENSE = 0, 1, 2, 3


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

    An abstract base: the subclasses' constructors take the graph's data (``n``, ``kappa``,
    weights).

    Attributes
    ----------
    n : int
        Number of nodes.
    kind : str
        Name of the graph kind (``"ring"``, ``"complete"``, ``"sparse"``, ...).
    circulant : bool
        Whether ``w_kj`` depends only on ``(j - k) mod n``.

    Examples
    --------
    >>> import numpy as np
    >>> g = CompleteCoupling(4)
    >>> isinstance(g, Coupling), g.n, g.circulant
    (True, 4, True)
    >>> g.apply(np.array([1.0, 2.0, 3.0, 6.0]))          # (1/n) sum_j w_kj z_j
    array([3., 3., 3., 3.])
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
        ``Omega_D^n`` of eq. (3) of the paper.  It is computed from the actual weights.
        """
        k = np.arange(1, self.n + 1)
        theta = 2 * np.pi * q * k / self.n
        z = np.exp(1j * theta)
        return np.imag(np.exp(-1j * (theta - sigma)) * self.apply(z))

    def compiled_form(self) -> tuple[int, int, np.ndarray | None] | None:
        """``(structure, p, weights)`` for the compiled kernels, or ``None`` when they have no
        loop for this graph (its own :meth:`apply` is then used)."""
        return None

    def describe(self) -> dict:
        """JSON-serialisable description stored in output attributes."""
        return {"kind": self.kind, "n": self.n, "circulant": self.circulant}


class RingCoupling(Coupling):
    """The ``floor(n kappa)``-nearest-neighbour ring of section 1.3 (self-loop included).

    Applied in O(n) by prefix sums.

    Parameters
    ----------
    n : int
        Number of nodes, ``>= 3``.
    kappa : float
        Neighbourhood size, ``0 < kappa < 1/2`` here (``p = floor(n kappa)`` neighbours on
        each side; use :class:`CompleteCoupling` when the window covers every node).

    Examples
    --------
    >>> g = RingCoupling(10, 0.2)
    >>> g.p, g.offset_weights().tolist()
    (2, [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0])
    """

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

    def dense(self) -> np.ndarray:
        """The band of ones, built from :meth:`offset_weights` (O(n^2) writes, no products)."""
        return circulant_dense(self.offset_weights())

    def offset_weights(self) -> np.ndarray:
        w = np.zeros(self.n)
        w[: self.p + 1] = 1.0
        if self.p:
            w[-self.p :] = 1.0
        return w

    def twisted_sums(self, q: int, sigma: float) -> np.ndarray:
        """The same value at every node (a read-only view, no array of size ``n``): the
        correctly rounded sum (``math.fsum``) of the ``2 p + 1`` terms over the window, over
        ``n``.  At ``sigma = 0`` the terms of ``d`` and ``-d`` cancel exactly, so the sum
        is 0 without forming them (8e6 terms at n = 1e7)."""
        if sigma == 0.0:
            val = 0.0
        else:
            d = np.arange(-self.p, self.p + 1)
            val = math.fsum(np.sin(2 * np.pi * q * d / self.n + sigma)) / self.n
        return np.broadcast_to(np.float64(val), (self.n,))

    def compiled_form(self) -> tuple[int, int, np.ndarray | None] | None:
        return RING, self.p, None

    def describe(self) -> dict:
        return {**super().describe(), "kappa": self.kappa, "p": self.p}


class CompleteCoupling(Coupling):
    """The complete simple graph (``kappa = 1/2``): every ``w_kj = 1``, self-loop included.

    Parameters
    ----------
    n : int
        Number of nodes, ``>= 3``.

    Examples
    --------
    >>> import numpy as np
    >>> CompleteCoupling(3).apply(np.array([0.0, 3.0, 6.0]))
    array([3., 3., 3.])
    """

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

    def compiled_form(self) -> tuple[int, int, np.ndarray | None] | None:
        return COMPLETE, 0, None

    def twisted_sums(self, q: int, sigma: float) -> np.ndarray:
        d = np.arange(self.n)
        val = math.fsum(np.sin(2 * np.pi * q * d / self.n + sigma)) / self.n
        return np.broadcast_to(np.float64(val), (self.n,))  # read-only, no n-array


class DenseCoupling(Coupling):
    """Any weight matrix, applied as a dense matrix-vector product (O(n^2)).

    This is the reference implementation the fast operators are tested against.

    Parameters
    ----------
    weights : ndarray, shape (n, n)
        ``W[k, j] = w_kj`` (row ``k`` receives).
    circulant : bool, optional
        Detected from the matrix when omitted.

    Examples
    --------
    >>> import numpy as np
    >>> g = DenseCoupling(np.ones((4, 4)))
    >>> g.circulant, np.allclose(g.dense(), CompleteCoupling(4).dense())
    (True, True)
    """

    kind = "dense"
    info: dict[str, Any]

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
        self.info = {}
        self.circulant = circulant

    def apply(self, z: np.ndarray) -> np.ndarray:
        # Real BLAS products of the real and imaginary parts: ``complex @ real`` would make
        # NumPy copy the whole n x n matrix to complex on every call.
        return _real_matmul(self.w, z) / self.n

    def dense(self) -> np.ndarray:
        return self.w.copy()

    def compiled_form(self) -> tuple[int, int, np.ndarray | None] | None:
        if self.circulant:
            return CIRCULANT, 0, self.offset_weights()
        return DENSE, 0, self.w

    def describe(self) -> dict:
        return {**super().describe(), **self.info}


def circulant_dense(w: np.ndarray) -> np.ndarray:
    """The circulant matrix ``W[k, j] = w[(j - k) mod n]`` of the offset weights ``w``
    (``S_k = (1/n) sum_d w(d) z_{k+d}``, :meth:`Coupling.offset_weights`).

    Examples
    --------
    >>> circulant_dense(np.array([1.0, 2.0, 0.0])).tolist()
    [[1.0, 2.0, 0.0], [0.0, 1.0, 2.0], [2.0, 0.0, 1.0]]
    """
    n = w.shape[0]
    d = (np.arange(n)[None, :] - np.arange(n)[:, None]) % n
    return w[d]


def _real_matmul(w: Any, z: np.ndarray) -> np.ndarray:
    """``sum_j w_kj z_j`` along the last axis of ``z`` with a real (dense or sparse) ``w``.

    Real and imaginary parts go through one real product with ``2 m`` right-hand sides, so
    neither NumPy nor SciPy upcasts the matrix to complex.
    """
    z = np.asarray(z)
    n = z.shape[-1]
    flat = z.reshape(-1, n)
    m = flat.shape[0]
    if np.iscomplexobj(flat):
        rhs = np.concatenate([flat.real, flat.imag], axis=0).T
        out = np.asarray(w @ rhs)
        res = out[:, :m] + 1j * out[:, m:]
    else:
        res = np.asarray(w @ flat.T.astype(float, copy=False))
    return res.T.reshape(z.shape)


class WindowCoupling(Coupling):
    """Circulant window of radius ``p``: ``w_kj = 1`` iff the cyclic distance is ``<= p``.

    The same O(n) prefix-sum operator as :class:`RingCoupling`, but parametrised by the
    radius instead of ``kappa`` (the deterministic part of a ``w-random`` graph, whose
    window is one or two nodes narrower than the ring's).  ``p = -1`` is the empty graph.

    Parameters
    ----------
    n : int
        Number of nodes, ``>= 1``.
    p : int
        Radius, ``>= -1``.

    Examples
    --------
    >>> import numpy as np
    >>> ring = RingCoupling(10, 0.2)
    >>> WindowCoupling(10, 2).offset_weights().tolist() == ring.offset_weights().tolist()
    True
    >>> WindowCoupling(5, -1).apply(np.ones(5)).tolist()
    [0.0, 0.0, 0.0, 0.0, 0.0]
    """

    kind = "window"
    circulant = True

    def __init__(self, n: int, p: int):
        if n < 1:
            raise ParameterError("n", n, "an integer n >= 1")
        if p < -1:
            raise ParameterError("p", p, "an integer p >= -1")
        self.n = int(n)
        self.p = int(p)
        self.full = 2 * self.p + 1 >= self.n

    def apply(self, z: np.ndarray) -> np.ndarray:
        n, p = self.n, self.p
        z = np.asarray(z)
        if p < 0:
            return np.zeros(z.shape, dtype=np.result_type(z, float))
        if self.full:
            return np.broadcast_to(z.mean(axis=-1, keepdims=True), z.shape).copy()
        ext = np.concatenate([z[..., n - p :], z, z[..., :p]], axis=-1)
        cs = np.cumsum(ext, axis=-1)
        out = cs[..., 2 * p :].copy()
        out[..., 1:] -= cs[..., : n - 1]
        return out / n

    def offset_weights(self) -> np.ndarray:
        if self.full:
            return np.ones(self.n)
        w = np.zeros(self.n)
        if self.p >= 0:
            w[: self.p + 1] = 1.0
        if self.p > 0:
            w[-self.p :] = 1.0
        return w

    def dense(self) -> np.ndarray:
        return circulant_dense(self.offset_weights())

    def describe(self) -> dict:
        return {**super().describe(), "p": self.p}


class SparseCoupling(Coupling):
    """Any weight matrix stored as SciPy CSR, applied in O(nnz) per product.

    Parameters
    ----------
    weights : scipy.sparse matrix or array
        ``W[k, j] = w_kj``, the weight of the edge ``j -> k`` (row ``k`` receives).
    circulant : bool, optional
        Detected from the matrix when omitted (O(nnz)).
    kind : str
        Name reported by :meth:`describe` (``"sparse"``, ``"w-random"``, ...).
    info : dict, optional
        Extra entries for :meth:`describe` (seed, sparsity, source file, ...).

    Examples
    --------
    >>> import numpy as np
    >>> import scipy.sparse as sp
    >>> g = SparseCoupling(sp.csr_matrix(np.ones((4, 4))))
    >>> g.n, g.circulant, g.apply(np.arange(4.0)).tolist()
    (4, True, [1.5, 1.5, 1.5, 1.5])
    """

    kind = "sparse"

    def __init__(
        self,
        weights: Any,
        circulant: bool | None = None,
        *,
        kind: str = "sparse",
        info: dict | None = None,
    ):
        import scipy.sparse as sp

        w = sp.csr_matrix(weights, dtype=float)
        if w.shape[0] != w.shape[1]:
            raise ParameterError("adjacency", w.shape, "a square n x n matrix", "not square")
        w.sum_duplicates()
        w.eliminate_zeros()
        self.n = int(w.shape[0])
        self.w = w
        self.kind = kind
        self.info = dict(info or {})
        self.circulant = _sparse_is_circulant(w) if circulant is None else bool(circulant)

    @property
    def nnz(self) -> int:
        return int(self.w.nnz)

    def apply(self, z: np.ndarray) -> np.ndarray:
        return _real_matmul(self.w, z) / self.n

    def dense(self) -> np.ndarray:
        return self.w.toarray()

    def offset_weights(self) -> np.ndarray:
        if not self.circulant:
            raise TypeError(f"{self.kind} graph is not circulant")
        return self.w.getrow(0).toarray().ravel()

    def describe(self) -> dict:
        return {**super().describe(), "nnz": self.nnz, **self.info}


def _sparse_is_circulant(w: Any) -> bool:
    """``True`` iff ``w[k, j]`` depends only on ``(j - k) mod n`` (O(nnz))."""
    import scipy.sparse as sp

    n = w.shape[0]
    coo = w.tocoo()
    shifted = sp.csr_matrix(
        (coo.data, ((coo.row + 1) % n, (coo.col + 1) % n)), shape=w.shape
    )
    diff = shifted - w
    diff.eliminate_zeros()
    return diff.nnz == 0


class SumCoupling(Coupling):
    """The sum of several coupling operators on the same nodes (weights add).

    Parameters
    ----------
    parts : list of Coupling
        At least one operator, all on the same ``n`` nodes.
    kind : str
        Name reported by :meth:`describe`.
    info : dict, optional
        Extra entries for :meth:`describe`.

    Examples
    --------
    >>> import numpy as np
    >>> g = SumCoupling([WindowCoupling(6, 1), WindowCoupling(6, 0)])
    >>> g.dense()[0].tolist()      # the self-loop counted twice
    [2.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    """

    kind = "sum"

    def __init__(self, parts: list[Coupling], *, kind: str = "sum", info: dict | None = None):
        if not parts:
            raise ValueError("SumCoupling needs at least one part")
        n = parts[0].n
        if any(p.n != n for p in parts):
            raise ValueError("all parts of a SumCoupling must have the same n")
        self.n = n
        self.parts = list(parts)
        self.kind = kind
        self.info = dict(info or {})
        self.circulant = all(p.circulant for p in parts)

    def apply(self, z: np.ndarray) -> np.ndarray:
        out = self.parts[0].apply(z)
        for p in self.parts[1:]:
            out = out + p.apply(z)
        return out

    def dense(self) -> np.ndarray:
        return np.sum([p.dense() for p in self.parts], axis=0)

    def offset_weights(self) -> np.ndarray:
        if not self.circulant:
            raise TypeError(f"{self.kind} graph is not circulant")
        return np.sum([p.offset_weights() for p in self.parts], axis=0)

    @property
    def nnz(self) -> int:
        """Number of stored sparse edges plus the edges of the window parts."""
        total = 0
        for p in self.parts:
            if hasattr(p, "nnz"):
                total += p.nnz
            elif isinstance(p, WindowCoupling):
                total += self.n * (self.n if p.full else 2 * p.p + 1)
        return total

    def describe(self) -> dict:
        return {
            **super().describe(),
            "nnz": self.nnz,
            "parts": [p.describe() for p in self.parts],
            **self.info,
        }


class CirculantCoupling(Coupling):
    """A weighted circulant graph ``w_kj = w((j - k) mod n)``, applied by FFT in O(n log n).

    The weighted rings of translation-invariant kernels (:mod:`twistkit.graphs.coupling_kernels`).
    ``S_k = sum_d w(d) z_{k+d}`` is a circular correlation, so
    ``S = ifft(conj(fft(w)) fft(z))``; :meth:`dense` and :meth:`offset_weights` give the same
    graph for the dense references (:class:`DenseCoupling` of :meth:`dense` is the O(n^2)
    check in the tests).

    Parameters
    ----------
    weights : array (n,)
        ``w(d) = w_{k, k+d}``, ``d = 0..n-1`` (``w(0)`` is the self-loop), finite, ``>= 0``.
    kind : str
        Name reported by :meth:`describe`.
    info : dict, optional
        Extra entries for :meth:`describe` (the kernel).

    Examples
    --------
    >>> g = CirculantCoupling([1.0, 0.5, 0.0, 0.5])
    >>> bool(np.allclose(g.apply(np.ones(4)), 0.5))
    True
    """

    circulant = True

    def __init__(self, weights: Any, *, kind: str = "circulant", info: dict | None = None):
        import scipy.fft as sfft

        w = np.asarray(weights, dtype=float)
        if w.ndim != 1 or w.size < 3:
            raise ParameterError("weights", w.shape, "a row of n >= 3 offset weights")
        if not np.all(np.isfinite(w)) or w.min() < 0:
            raise ParameterError("weights", "row", "finite weights w(d) >= 0", "invalid")
        self.n = int(w.size)
        self.w = w
        self.kind = kind
        self.info = dict(info or {})
        self._fw = np.conj(sfft.fft(w))

    def apply(self, z: np.ndarray) -> np.ndarray:
        import scipy.fft as sfft

        z = np.asarray(z)
        return sfft.ifft(sfft.fft(z, axis=-1) * self._fw, axis=-1) / self.n

    def offset_weights(self) -> np.ndarray:
        return self.w.copy()

    def dense(self) -> np.ndarray:
        d = (np.arange(self.n)[None, :] - np.arange(self.n)[:, None]) % self.n
        return self.w[d]

    def twisted_sums(self, q: int, sigma: float) -> np.ndarray:
        d = np.arange(self.n)
        val = math.fsum(self.w * np.sin(2 * np.pi * q * d / self.n + sigma)) / self.n
        return np.full(self.n, val)

    def describe(self) -> dict:
        return {**super().describe(), **self.info}


class LowRankCoupling(Coupling):
    """``(1/n) L (R z)``: a weight matrix ``W = L R`` of rank ``r``, O(n r) per product.

    Examples
    --------
    >>> c = LowRankCoupling(np.ones((4, 1)), np.ones((1, 4)))
    >>> c.apply(np.arange(4.0)).tolist()
    [1.5, 1.5, 1.5, 1.5]
    """

    kind = "low-rank"

    def __init__(self, left: np.ndarray, right: np.ndarray, *, info: dict | None = None):
        self.left = np.ascontiguousarray(left, dtype=float)
        self.right = np.ascontiguousarray(right, dtype=float)
        self.n = int(self.left.shape[0])
        self.rank = int(self.left.shape[1])
        self.info = dict(info or {})
        self._rt = np.ascontiguousarray(self.right.T)
        self._lt = np.ascontiguousarray(self.left.T)

    def apply(self, z: np.ndarray) -> np.ndarray:
        z = np.asarray(z)
        return (z @ self._rt) @ self._lt / self.n

    def dense(self) -> np.ndarray:
        return self.left @ self.right

    def describe(self) -> dict:
        return {**super().describe(), "rank": self.rank, **self.info}


def low_rank_factors(w: np.ndarray, tol: float = 1e-12, max_rank: int | None = None,
                     seed: int = 0) -> tuple[np.ndarray, np.ndarray] | None:
    """``(L, R)`` with ``||W - L R||_F <= tol ||W||_F`` and ``rank <= max_rank``, or ``None``.

    Randomised range finder (Halko, Martinsson & Tropp 2011, alg. 4.1) with ``max_rank + 8``
    Gaussian probes (default ``max_rank = n/8``, at most 128), then the SVD of ``Q^T W``
    truncated at ``tol`` relative to its largest singular value.  The error is measured on the
    whole matrix, O(n^2 r), so an accepted factorisation is exact to ``tol``.
    """
    n = w.shape[0]
    k = max(1, min(128, n // 8) if max_rank is None else int(max_rank))
    probes = min(n, k + 8)
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(w @ rng.standard_normal((w.shape[1], probes)))
    b = q.T @ w
    u, sv, vt = np.linalg.svd(b, full_matrices=False)
    if sv.size == 0 or sv[0] == 0:
        return None
    r = int(np.sum(sv > tol * sv[0]))
    if r > k:
        return None
    left = q @ (u[:, :r] * sv[:r])
    right = vt[:r]
    norm = float(np.linalg.norm(w))
    if np.linalg.norm(w - left @ right) > tol * max(norm, 1e-300) * 10:
        return None
    return left, right
