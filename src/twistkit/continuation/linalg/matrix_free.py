"""Matrix-free linear algebra of continuation: Newton-Krylov on the bordered systems and
Lanczos / Arnoldi on the Bloch blocks (:mod:`.operators` for the products).

* **Newton and the tangent**: each linear system of the bordered Newton (pseudo-arclength
  hyperplane, prescribed amplitude or fixed parameter) and of the tangent is solved by
  restarted GMRES (:func:`scipy.sparse.linalg.gmres`) on the whole bordered operator,
  preconditioned by the block elimination of the bordered circulant
  (:func:`~.operators.bordered_preconditioner`).  GMRES because the co-moving Jacobian is
  non-symmetric for ``sigma != 0`` and the bordered matrix is indefinite in every case
  (MINRES and CG do not apply); a bordered Krylov solve instead of a block elimination with
  the exact Jacobian, because the latter needs ``e + 1`` inner solves per system and is
  ill-conditioned at folds, where the bordered matrix is not.
* **Eigenvalues**: per Bloch block of the ``Z_l`` symmetry (``j = 0..l/2``), the ``K``
  rightmost eigenvalues by ARPACK: implicitly restarted Lanczos (``eigsh``) where the
  operator is symmetric (``sigma = 0``, ``c = 0``: checked on random vectors), Arnoldi
  (``eigs``) otherwise; a fixed random start vector (seed 0) that has components in every
  reflection parity.  Floquet multipliers of rotating waves follow from the block
  eigenvalues (:func:`~twistkit.continuation.floquet.floquet_multipliers`).
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla

from twistkit.continuation.base import NewtonOptions, finite_option, integer_option
from twistkit.continuation.floquet import Multipliers, floquet_multipliers
from twistkit.continuation.jacobian import spectral_derivative
from twistkit.continuation.linalg.fold import locate_fold
from twistkit.continuation.linalg.operators import (
    BlochBlock,
    CirculantInverse,
    Linearisation,
    bordered_operator,
    bordered_preconditioner,
    circulant_symbol,
    essential_edge,
    symmetric_part_matvec,
)
from twistkit.continuation.locate import FoldResult
from twistkit.continuation.newton import Border, NewtonResult, Solver, newton_loop, wdot
from twistkit.errors import ParameterError

__all__ = ["MatrixFreeLinearAlgebra", "KrylovStats"]

#: ``|c|`` up to which the co-moving operator counts as the symmetric ``dF/dv`` (as
#: :data:`twistkit.continuation.problem.SYMMETRIC_C`).
SYMMETRIC_C = 1e-12
#: Eigenvalues computed per Bloch block (``LEADING + 1`` of the dense path).
BLOCK_K = 7
#: Eigenpairs nearest the shift computed per block in shift-invert mode (of which the
#: ``BLOCK_K`` rightmost are kept) and the shift's distance right of Bendixson's bound (as
#: the dense path's ``ARPACK_K`` and ``ARPACK_MARGIN``).
SHIFT_K = 3 * 6
SHIFT_MARGIN = 0.5
#: Symmetric blocks larger than this are solved for their isolated eigenvalues only: the
#: eigenvalues inside the essential spectrum of the ring (the range of the diagonal of
#: ``dF/dv``) cluster with spacing ``O(1/m^2)``, where Lanczos would need ``O(m)``
#: products per eigenvalue; the cluster is represented by its edge.  At the crossover the
#: full ``BLOCK_K`` eigenvalues take a few hundred products.
FULL_BLOCK_MAX = 4096
#: Eigenvalues, Lanczos vectors and restarts of the isolated-eigenvalue solve, and how far
#: right of the edge an eigenvalue counts as isolated.
ISOLATED_K = 3
ISOLATED_NCV = 20
ISOLATED_RESTARTS = 4
EDGE_GAP = 1e-6
#: Estimates (:meth:`MatrixFreeLinearAlgebra.estimates`): the Ritz values' relative
#: accuracy, the restarts of the isolated-eigenvalue Lanczos, and the distance from zero of
#: the stability and bifurcation test functions below which the point's spectrum is
#: computed to full accuracy after all.
ESTIMATE_TOL = 1e-7
ESTIMATE_RESTARTS = 1
ESTIMATE_MARGIN = 1e-3
#: Blocks of at most this size are solved densely from their matvecs (ARPACK needs
#: ``k < m - 1``); ``BLOCK_DENSE * m`` products, negligible.
BLOCK_DENSE = 32


@dataclass
class KrylovStats:
    """Counts of the matrix-free work: GMRES solves and their iterations, Newton iterations,
    eigenvalue problems and their operator products."""

    solves: int = 0
    krylov_iterations: int = 0
    newton_iterations: int = 0
    eigenproblems: int = 0
    eig_products: int = 0


@dataclass(frozen=True)
class MatrixFreeLinearAlgebra:
    """Newton-Krylov and Lanczos / Arnoldi without matrices (module docstring), validated on
    construction.

    Parameters
    ----------
    rtol : float
        Smallest relative residual asked of a GMRES solve, ``0 < rtol < 1``: inexact Newton
        asks each solve for the larger of ``rtol`` and the forcing term of Eisenstat and
        Walker (:func:`~twistkit.continuation.newton.forcing_term`); the absolute floor
        is ``0.01 tol`` of Newton.
    restart : int
        GMRES restart length, ``>= 5``.
    max_krylov : int
        Largest number of GMRES restarts per solve, ``>= 1``.
    eig_tol : float
        Relative accuracy of the Ritz values (ARPACK ``tol``), ``0 <= eig_tol < 1``
        (0: machine precision).

    Examples
    --------
    >>> MatrixFreeLinearAlgebra().matrix_free, MatrixFreeLinearAlgebra().name
    (True, 'matrix-free')
    """

    rtol: float = 1e-7
    restart: int = 60
    max_krylov: int = 20
    eig_tol: float = 1e-13

    matrix_free = True
    name = "matrix-free"

    def __post_init__(self) -> None:
        rtol = finite_option("rtol", self.rtol, "0 < rtol < 1")
        if not 0 < rtol < 1:
            raise ParameterError("rtol", self.rtol, "0 < rtol < 1")
        integer_option("restart", self.restart, 5, "an integer restart >= 5")
        integer_option("max_krylov", self.max_krylov, 1, "an integer max_krylov >= 1")
        et = finite_option("eig_tol", self.eig_tol, "0 <= eig_tol < 1")
        if not 0 <= et < 1:
            raise ParameterError("eig_tol", self.eig_tol, "0 <= eig_tol < 1")
        object.__setattr__(self, "_stats", KrylovStats())
        object.__setattr__(self, "_blocks", {})
        object.__setattr__(self, "_warm", {})
        object.__setattr__(self, "_estimate", False)

    @property
    def stats(self) -> KrylovStats:
        """The work done so far (reset with :meth:`reset_stats`)."""
        return self._stats  # type: ignore[attr-defined]

    def reset_stats(self) -> None:
        """Zero :attr:`stats`."""
        object.__setattr__(self, "_stats", KrylovStats())

    @contextlib.contextmanager
    def estimates(self) -> Iterator[None]:
        """Within it, :meth:`spectrum` of a symmetric operator (``sigma = 0``) is a cheap
        estimate: Ritz values to :data:`ESTIMATE_TOL` from at most
        :data:`ESTIMATE_RESTARTS` restarts of the Lanczos warm-started at the previous
        point's eigenvectors, unless the largest real part or the bifurcation test function
        (``unaligned_max``) lies within :data:`ESTIMATE_MARGIN` of zero, where the full
        computation decides the sign.  Used for the traced points of a branch; user points
        and the locating of events get full accuracy."""
        before = self._estimate  # type: ignore[attr-defined]
        object.__setattr__(self, "_estimate", True)
        try:
            yield
        finally:
            object.__setattr__(self, "_estimate", before)

    # ------------------------------------------------------------------ linear systems
    def _system(self, rep, y: np.ndarray, border: Border | None,
                fold: tuple[int, int] | None = None):
        """The bordered operator at ``y`` and its preconditioner; with ``fold = (n, m)``
        their restrictions to the states that repeat after ``m`` nodes (the ``Z_l``-fixed
        subspace of a symmetric ``y``, as the dense path's
        :class:`~twistkit.continuation.newton.BorderedFactors`): the operator acts on one
        period (``A`` on the tiled vector, the border rows summed over the copies), the
        circulant preconditioner is the one of the symbol's every ``l``-th entry."""
        n = rep.n
        v, c, p = y[:n], float(y[n]), float(y[n + 1])
        dvv = spectral_derivative(v)
        sym = circulant_symbol(rep, v, c, p)
        lin = Linearisation(rep, v, c, p)

        if border is None:
            cols = dvv[:, None]
            rows = rep.phase_row[None, :]
            corner = np.zeros((1, 1))
        else:
            cols = np.column_stack([dvv, rep.field_dp(v, p)])
            rows = np.vstack([rep.phase_row, border.row[:n]])
            corner = np.array([[0.0, 0.0], [border.row[n], border.row[n + 1]]])
        if fold is None:
            return (bordered_operator(lin, cols, rows, corner),
                    bordered_preconditioner(CirculantInverse(sym), cols, rows, corner))
        m = fold[1]
        l = n // m

        def top(phi: np.ndarray) -> np.ndarray:
            return lin(np.tile(phi, l))[:m]

        cols, rows = cols[:m], rows.reshape(rows.shape[0], l, m).sum(axis=1)
        return (bordered_operator(top, cols, rows, corner),
                bordered_preconditioner(CirculantInverse(sym[::l]), cols, rows, corner))

    def _folded(self, op, pre, fold: tuple[int, int] | None, rhs: np.ndarray, atol: float,
                rtol: float | None = None) -> np.ndarray | None:
        """:meth:`_solve` of the full system, on the fixed subspace of ``fold`` (the
        right-hand side has the symmetry; the solution is tiled back)."""
        if fold is None:
            return self._solve(op, pre, rhs, atol, rtol)
        n, m = fold
        d = self._solve(op, pre, np.concatenate([rhs[:m], rhs[n:]]), atol, rtol)
        return None if d is None else np.concatenate([np.tile(d[:m], n // m), d[m:]])

    def _solve(self, op, pre, rhs: np.ndarray, atol: float, rtol: float | None = None
               ) -> np.ndarray | None:
        """GMRES on ``op`` with the preconditioner ``pre`` to the relative residual ``rtol``
        (default :attr:`rtol`) or the absolute one ``atol``; ``None`` if it breaks down."""
        stats = self.stats
        count = [0]

        def cb(_):
            count[0] += 1

        d, info = spla.gmres(op, rhs, M=pre, rtol=self.rtol if rtol is None else rtol,
                             atol=atol, restart=self.restart, maxiter=self.max_krylov,
                             callback=cb, callback_type="pr_norm")
        stats.solves += 1
        stats.krylov_iterations += count[0]
        if info < 0 or not np.all(np.isfinite(d)):
            return None
        return np.asarray(d)

    def newton(self, rep, y0: np.ndarray, newton: NewtonOptions, border: Border | None = None,
               factors: object = None, fold: tuple[int, int] | None = None) -> NewtonResult:
        """Inexact Newton-GMRES on ``G = 0`` with the ``border`` equation (or at fixed
        ``p``): the loop of :func:`~twistkit.continuation.newton.newton_loop` with a fresh
        preconditioned bordered operator at every iterate, on the fixed subspace of
        ``fold`` where one is given (:meth:`_system`; ``factors``, the dense path's LU,
        are not used)."""
        atol = 0.01 * newton.tol

        def linearise(y: np.ndarray) -> Solver:
            self.stats.newton_iterations += 1
            op, pre = self._system(rep, y, border, fold)
            return lambda rhs, forcing: self._folded(op, pre, fold, rhs, atol,
                                                     max(forcing, self.rtol))

        # a fresh linearisation every iteration (the chord saves nothing without factors)
        return newton_loop(rep, y0, dataclasses.replace(newton, chord=False), border,
                           linearise)

    def tangent(self, rep, y: np.ndarray, prev: np.ndarray,
                fold: tuple[int, int] | None = None) -> tuple[np.ndarray, None]:
        """Unit tangent (``W`` norm) at ``y`` oriented like ``prev``: the bordered solve
        ``[G_x G_p; W prev] tau = (0, 1)`` by GMRES (no factors to reuse: ``None``)."""
        w = rep.weights
        border = Border(w * prev, 0.0)
        op, pre = self._system(rep, y, border, fold)
        rhs = np.zeros(y.size)
        rhs[-1] = 1.0
        t = self._folded(op, pre, fold, rhs, 1e-12)
        if t is None or not np.all(np.isfinite(t)) or not np.any(t):
            raise sla.LinAlgError("the bordered tangent system did not converge")
        return t / np.sqrt(wdot(t, t, w)), None

    def locate_fold(self, rep, x0: np.ndarray, p0: float, newton: NewtonOptions,
                    tangent: np.ndarray) -> FoldResult:
        """The fold near ``(x0, p0)`` by Newton on the minimally augmented system with
        bordered GMRES solves (:func:`~.fold.locate_fold`)."""
        return locate_fold(self, rep, x0, p0, newton, tangent)

    # ------------------------------------------------------------------ eigenvalues
    def _top(self, rep, v: np.ndarray, c: float, p: float):
        lin = Linearisation(rep, v, c, p)

        def top(d: np.ndarray) -> np.ndarray:
            self.stats.eig_products += 1
            return lin(d)
        return top

    def symmetric(self, rep, v: np.ndarray, c: float, p: float) -> bool:
        """Whether the co-moving operator is symmetric at the state (``|c|`` at rounding
        level and ``<a, A b> = <A a, b>`` to ``1e-12`` on two fixed random vectors)."""
        if abs(c) > SYMMETRIC_C:
            return False
        rng = np.random.default_rng(1)
        a, b = rng.standard_normal((2, rep.n))
        top = self._top(rep, v, 0.0, p)
        aa, ab = top(a), top(b)
        scale = float(np.linalg.norm(aa) * np.linalg.norm(b)) + 1e-300
        return abs(float(a @ ab - aa @ b)) <= 1e-12 * scale

    def block_eigs(self, rep, x: np.ndarray, p: float):
        """``(lam, block, vec0, symmetric)``: the :data:`BLOCK_K` rightmost eigenvalues of
        every Bloch block ``j <= l/2`` (blocks ``l - j`` as conjugates), their block labels,
        the block-0 eigenvectors on one period (columns: the first eigenvalues) and whether
        the Lanczos path was taken.  Remembered for the last point."""
        v, c = x[:-1], float(x[-1])
        sym = self.symmetric(rep, v, c, p)
        rough = bool(self._estimate and sym)  # type: ignore[attr-defined]
        key = (float(p), np.asarray(x, dtype=float).tobytes(), rough)
        cache = self._blocks  # type: ignore[attr-defined]
        if key in cache:
            return cache[key]
        n = rep.n
        period = rep._bloch_period(v) or n
        l = n // period
        top = self._top(rep, v, 0.0 if sym else c, p)
        shift = None if sym else self._shift(rep, v, c, p)
        edge = essential_edge(rep, v, p)
        lams, labels, vec0 = [], [], None
        for j in range(l // 2 + 1):
            blk = BlochBlock(n, period, j)
            lam, vec = self._block(blk, top, shift, j == 0, edge)
            if j == 0:
                vec0 = vec
            lams.append(lam)
            labels.append(np.full(lam.size, j))
            if not blk.real:
                lams.append(np.conj(lam))
                labels.append(np.full(lam.size, l - j))
        out = (np.concatenate(lams).astype(complex), np.concatenate(labels), vec0, sym)
        cache.clear()
        cache[key] = out
        return out

    def _shift(self, rep, v: np.ndarray, c: float, p: float):
        """``(s0, P)``: the shift right of the spectrum (Bendixson's bound, the top eigenvalue
        of the symmetric part by Lanczos, plus :data:`SHIFT_MARGIN`) and the circulant
        inverse of ``A - s0`` (the preconditioner of the shift-invert solves)."""
        def sym_mv(y: np.ndarray) -> np.ndarray:
            self.stats.eig_products += 1
            return symmetric_part_matvec(rep, v, p, np.asarray(y, dtype=float).ravel())

        n = rep.n
        op = spla.LinearOperator((n, n), matvec=sym_mv, dtype=float)
        v0 = np.random.default_rng(0).standard_normal(n)
        if n <= BLOCK_DENSE:
            top = float(np.max(np.linalg.eigvalsh(np.column_stack([sym_mv(e)
                                                                   for e in np.eye(n)]))))
        else:
            top = float(spla.eigsh(op, k=1, which="LA", v0=v0, tol=1e-8,
                                   ncv=min(n - 1, 30))[0][0])
        s0 = top + SHIFT_MARGIN
        return s0, CirculantInverse(circulant_symbol(rep, v, c, p) - s0)

    def _isolated(self, op, v0: np.ndarray, edge: float, j: int = 0):
        """The eigenvalues of a large symmetric block right of its essential spectrum (edge
        ``edge``), by Lanczos with at most :data:`ISOLATED_RESTARTS` restarts, and the edge
        itself for the cluster below it (:data:`FULL_BLOCK_MAX`)."""
        m = op.shape[0]
        warm = self._warm.get((j, m))  # type: ignore[attr-defined]
        if warm is not None:  # the previous point's isolated eigenvectors, plus a little noise
            v0 = warm + 1e-3 * np.linalg.norm(warm) / np.sqrt(m) * v0
        rough = self._estimate  # type: ignore[attr-defined]
        try:
            lam, vec = spla.eigsh(op, k=ISOLATED_K, which="LA", v0=v0,
                                  tol=ESTIMATE_TOL if rough else self.eig_tol,
                                  ncv=min(m - 1, ISOLATED_NCV),
                                  maxiter=ESTIMATE_RESTARTS if rough else ISOLATED_RESTARTS)
        except spla.ArpackNoConvergence as err:
            lam, vec = err.eigenvalues, err.eigenvectors
        lam = np.asarray(lam, dtype=float)
        keep = lam > edge + EDGE_GAP
        lam, vec = lam[keep], vec[:, keep]
        if lam.size:
            self._warm[(j, m)] = vec.sum(axis=1)  # type: ignore[attr-defined]
        order = np.argsort(-lam)
        # the cluster at the edge: one eigenvalue standing for it (no vector)
        lam = np.append(lam[order], edge)
        vec = np.column_stack([vec[:, order], np.zeros(m, dtype=vec.dtype)])
        return lam, vec

    def _block(self, blk: BlochBlock, matvec, shift, vectors: bool, edge: float = -np.inf):
        self.stats.eigenproblems += 1
        op = blk.operator(matvec)
        m = blk.m
        sym = shift is None
        k = min(BLOCK_K, m)
        if m <= BLOCK_DENSE:
            a = np.column_stack([op.matvec(e) for e in np.eye(m, dtype=op.dtype)])
            lam, vec = (np.linalg.eigh(0.5 * (a + a.conj().T)) if sym else np.linalg.eig(a))
            order = np.argsort(-lam.real)[:k]
            return lam[order], vec[:, order]
        v0 = np.random.default_rng(0).standard_normal(m).astype(op.dtype)
        ncv = min(m - 1, max(4 * k + 1, 40))
        if sym and m > FULL_BLOCK_MAX:
            return self._isolated(op, v0, edge, blk.j)
        if sym:
            tol = ESTIMATE_TOL if self._estimate else self.eig_tol  # type: ignore[attr-defined]
            lam, vec = spla.eigsh(op, k=k, which="LA", v0=v0, tol=tol, ncv=ncv,
                                  maxiter=100 * m)
        else:
            s0, inverse = shift
            pre = blk.preconditioner(inverse)
            shifted = spla.LinearOperator((m, m), matvec=lambda x: op.matvec(x) - s0 * x,
                                          dtype=op.dtype)
            mpre = spla.LinearOperator((m, m), matvec=pre, dtype=op.dtype)

            def solve(b: np.ndarray) -> np.ndarray:
                x, _ = spla.gmres(shifted, b, M=mpre, rtol=1e-13, atol=0.0,
                                  restart=self.restart, maxiter=self.max_krylov)
                return x

            opinv = spla.LinearOperator((m, m), matvec=solve, dtype=op.dtype)
            kk = min(SHIFT_K, m - 2)
            lam, vec = spla.eigs(op, k=kk, sigma=s0, OPinv=opinv, which="LM", v0=v0,
                                 tol=self.eig_tol, ncv=min(m - 1, 2 * kk + 1),
                                 maxiter=100 * m)
            keep = np.argsort(-lam.real)[:k]
            lam, vec = lam[keep], vec[:, keep]
        order = np.argsort(-lam.real)
        return lam[order], vec[:, order]

    def eigenpairs(self, rep, x: np.ndarray, p: float):
        """``(lam, vec)`` in the layout of the dense path: the ``BLOCK_K`` rightmost of all
        blocks, block-0 eigenvalues first with their vectors as the columns of ``vec``."""
        lam, block, vec0, _ = self.block_eigs(rep, x, p)
        order = np.argsort(-lam.real, kind="stable")[:BLOCK_K]
        n0 = int(np.sum(block == 0))
        zero = np.sort(order[order < n0])
        rest = order[order >= n0]
        return np.concatenate([lam[zero], lam[rest]]), vec0[:, zero]

    def spectrum(self, rep, x: np.ndarray, p: float):
        """The co-moving spectrum from the block eigenpairs, the translation mode removed as
        on the dense path (the equations' ``classify``,
        :func:`~twistkit.continuation.problem.classify_spectrum`)."""
        lam, vec = self.eigenpairs(rep, x, p)
        out = rep.classify(lam, vec, spectral_derivative(x[:-1]))
        if self._estimate and min(abs(out.max_re),  # type: ignore[attr-defined]
                                  abs(out.unaligned_max)) < ESTIMATE_MARGIN:
            object.__setattr__(self, "_estimate", False)
            try:
                return self.spectrum(rep, x, p)
            finally:
                object.__setattr__(self, "_estimate", True)
        return out

    def floquet(self, rep, x: np.ndarray, p: float, blocks: list[int] | None = None
                ) -> Multipliers | None:
        """Floquet multipliers of a rotating wave from the block eigenvalues (``None`` for an
        equilibrium or a state without the ``Z_l`` symmetry)."""
        v, c = x[:-1], float(x[-1])
        if abs(c) <= SYMMETRIC_C or rep._bloch_period(v) is None:
            return None
        lam, block, _, _ = self.block_eigs(rep, x, p)
        if blocks is not None:
            l = rep.n // rep._bloch_period(v)
            keep = np.isin(block, np.asarray(blocks) % l)
            lam, block = lam[keep], block[keep]
        return floquet_multipliers(lam, block, rep.mode, c)
