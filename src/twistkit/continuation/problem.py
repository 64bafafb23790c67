"""The continuation problem: (relative) equilibria of the KM or the CL in a co-moving frame.

A state is ``x = (v, c)``: the deviation ``v`` from the q-twisted target on the ``N`` nodes
(KM) or collocation points (CL) and a speed ``c``.  The equations are

    G_v(x, p) = F(v; p) + c D v = 0,         (rotating wave v(x, t) = V(x - c t))
    G_c(x, p) = (1/N) sum_k cos(2 pi l x_k) v_k = 0,   (phase condition)

with ``F`` the model's vector field (eq. (1) or (6) in the target frame), ``D``
the spectral derivative (:func:`~.jacobian.spectral_derivative_matrix`) and ``l`` the mode of
the branch.  A travelling profile ``V(x - c t)`` solves ``v_t = F(v)`` iff ``F(V) + c V' = 0``.

* In the CL this is exact: rotating waves (sigma != 0) and, with ``c = 0`` by the reflection
  symmetry, the modulated equilibria (sigma = 0).  The phase condition removes the circle of
  solutions (translation symmetry); ``c`` is the extra unknown it pairs with.
* In the KM (finite ``n``) the translation symmetry is discrete, and continuous shifts are
  broken only by exponentially small terms; with the Fourier-interpolated shift ``D`` the
  same equations are solved: at ``sigma = 0`` the multiplier ``c`` comes out at rounding
  level (``docs/continuation.md``), at ``sigma != 0`` the profile is the periodic orbit
  ``v_k(t) = V(x_k - c t)`` up to that same exponentially small defect, which
  :func:`twistkit.continuation.driver.km_orbit_defect` measures by integrating the KM over
  the symmetry-reduced time ``1 / (n |c|)``.

The phase condition ``<cos(2 pi l x), v> = 0`` fixes the representative of the circle with
``v`` odd about ``x = 0`` to leading order (``v ~ a sin(2 pi l x)``), which is also the
representative chosen at the branch point.

The model is seen only through :class:`twistkit.models.base.Problem`: its ``rhs``, its dense
``jacobian`` (of the first ``rows`` rows where the symmetric solves need no more), the node
positions ``x``, the target phases ``theta``, ``continuous_parameters`` and ``with_params``.
"""

from __future__ import annotations

import numpy as np

from twistkit.continuation.floquet import (
    Multipliers,
    bloch_block,
    bloch_eigenvalues,
    floquet_multipliers,
)
from twistkit.continuation.jacobian import (
    spectral_derivative,
    spectral_derivative_matrix,
)
from twistkit.continuation.linalg import DenseJacobianError, LinearAlgebra
from twistkit.continuation.linalg.dense import DenseLinearAlgebra
from twistkit.continuation.points import Spectrum
from twistkit.errors import ParameterError
from twistkit.estimators import leading_term
from twistkit.models.base import Problem

__all__ = ["RelativeEquilibriumProblem", "with_parameter", "check_parameter", "LATTICES",
           "rightmost_symmetric",
           "classify_spectrum"]


def with_parameter(problem: Problem, name: str, value: float) -> Problem:
    """A copy of ``problem`` with parameter ``name`` set to ``value`` (:meth:`with_params`).

    ``omega`` is re-derived from eq. (26) if it was the default (``Params.replace``).
    ``name`` must be one of the model's ``continuous_parameters``: the network refuses
    ``kappa``, which enters it only through ``floor(n kappa)``.

    Examples
    --------
    >>> import twistkit as tk
    >>> prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4), modes=16)
    >>> with_parameter(prob, "sigma", 0.5).params.sigma
    0.5
    """
    check_parameter(problem, name)
    return problem.with_params(problem.params.replace(**{name: float(value)}))


def check_parameter(problem: Problem, name: str) -> None:
    """Refuse a continuation parameter the model does not vary continuously.

    Examples
    --------
    >>> import twistkit as tk
    >>> check_parameter(tk.ContinuumProblem(tk.Params(q=1), modes=16), "kappa") is None
    True
    """
    allowed = problem.continuous_parameters
    if name not in allowed:
        model = problem.describe().get("model", "this model")
        why = ("not continuous in the network (kappa enters via floor(n kappa))"
               if name == "kappa" else "not a continuous parameter of the model")
        raise ParameterError("param", name, f"one of {', '.join(allowed)} for {model}", why)


class RelativeEquilibriumProblem:
    """Equations ``G(x, p) = 0`` of a (relative) equilibrium branch (module docstring).

    Parameters
    ----------
    problem : Problem
        The model at the base parameters (:class:`twistkit.KuramotoProblem`,
        :class:`twistkit.ContinuumProblem`, ...).
    param : str
        Continuation parameter (``b1``, ``b3``, ``sigma``; ``kappa`` for the CL).
    mode : int
        Wave number ``l`` of the branch (the critical mode where it bifurcates).
    lattice : {"node", "midpoint"}
        Where the representative's centre of oddness lies (the phase condition
        ``<cos(2 pi l (x - x_c)), v> = 0`` and the reflection ``x -> 2 x_c - x``): on a
        node (``x_c = 0``) or half a node spacing off (``x_c = 1 / (2 N)``).  On the
        discrete ring (or grid) these are two distinct families of solutions, pinned
        oppositely by the lattice (``docs/continuation.md``, *Two lattice families*).

    Examples
    --------
    >>> import twistkit as tk
    >>> prob = tk.ContinuumProblem(tk.Params(q=1, kappa=0.4, b1=0.1), modes=16)
    >>> rep = RelativeEquilibriumProblem(prob, "b1", mode=1)
    >>> rep.size
    17
    """

    def __init__(self, problem: Problem, param: str, mode: int, lattice: str = "node",
                 linalg: LinearAlgebra | None = None):
        check_parameter(problem, param)
        #: The linear algebra of Newton, the tangent and the spectra (dense by default).
        self.linalg: LinearAlgebra = DenseLinearAlgebra() if linalg is None else linalg
        self.base = problem
        self.model = problem.describe().get("model", "")
        self.param = param
        self.mode = int(mode)
        self.q = problem.params.q
        self.n = problem.n
        self.size = self.n + 1
        self.x_nodes = np.asarray(problem.x, dtype=float)
        self.offset = problem.node_offset
        self.theta = np.asarray(problem.theta, dtype=float)
        self._dmat: np.ndarray | None = None
        if lattice not in LATTICES:
            raise ParameterError("lattice", lattice, "one of " + ", ".join(LATTICES))
        self.lattice = lattice
        #: centre ``x_c`` of the representative's oddness (``lattice``)
        self.center = 0.0 if lattice == "node" else 0.5 / self.n
        ang = 2 * np.pi * self.mode * (self.x_nodes - self.center)
        self.phase_row = np.cos(ang) / self.n
        self.amp_row = 2 * np.sin(ang) / self.n
        self._refl = _reflection_permutation(self.x_nodes, self.center)
        # memoisation only (the model at recent p, the last Jacobian and Bloch spectrum)
        self._cache: dict[float, Problem] = {}
        self._last_jac: tuple | None = None
        self._bloch_last: tuple | None = None
        #: weights of the arclength norm on (v, c, p): rms of v, plain c and p
        self.weights = np.concatenate([np.full(self.n, 1.0 / self.n), [1.0, 1.0]])

    def classify(self, lam: np.ndarray, vec: np.ndarray | None, dv: np.ndarray) -> Spectrum:
        """:func:`classify_spectrum` (the translation mode removed), for the linear
        algebra objects."""
        return classify_spectrum(lam, vec, dv)

    @property
    def D(self) -> np.ndarray:
        """The dense spectral derivative (built on first use: ``N^2`` entries)."""
        if self._dmat is None:
            self._dmat = spectral_derivative_matrix(self.n)
        return self._dmat

    # ---------------------------------------------------------------- model at p
    def model_at(self, p: float) -> Problem:
        """The model problem with the continuation parameter at ``p`` (cached)."""
        p = float(p)
        if self.param in ("b1", "b3"):
            return self.base
        prob = self._cache.get(p)
        if prob is None:
            if len(self._cache) > 8:
                self._cache.clear()
            prob = self._cache[p] = with_parameter(self.base, self.param, p)
        return prob

    def _gain_shift(self, p: float) -> tuple[float, float]:
        """``(b1 - b1_base, b3 - b3_base)`` for the cheap b1 / b3 parameters."""
        bp = self.base.params
        if self.param == "b1":
            return p - bp.b1, 0.0
        if self.param == "b3":
            return 0.0, p - bp.b3
        return 0.0, 0.0

    def field(self, v: np.ndarray, p: float) -> np.ndarray:
        """``F(v; p)``, the model's vector field at parameter value ``p``."""
        d1, d3 = self._gain_shift(p)
        out = self.model_at(p).rhs(0.0, v)
        if d1 or d3:
            out = out - d1 * v - d3 * v**3
        return out

    def field_jacobian(self, v: np.ndarray, p: float, rows: int | None = None) -> np.ndarray:
        """``dF/dv`` at ``(v, p)`` (dense, analytic); with ``rows`` its first ``rows`` rows."""
        d1, d3 = self._gain_shift(p)
        jac = self.model_at(p).jacobian(v, rows=rows)
        if d1 or d3:
            k = jac.shape[0]
            jac[np.arange(k), np.arange(k)] -= d1 + 3 * d3 * v[:k] ** 2
        return jac

    def field_dp(self, v: np.ndarray, p: float) -> np.ndarray:
        """``dF/dp``: exact for b1 / b3, central differences otherwise."""
        if self.param == "b1":
            return -v
        if self.param == "b3":
            return -(v**3)
        h = 1e-6 * max(1.0, abs(p))
        return (self.field(v, p + h) - self.field(v, p - h)) / (2 * h)

    # ---------------------------------------------------------------- G and its Jacobian
    def residual(self, x: np.ndarray, p: float) -> np.ndarray:
        """``G(x, p)``, shape ``(N + 1,)``."""
        v, c = x[:-1], x[-1]
        return np.concatenate([self.field(v, p) + c * spectral_derivative(v), [self.phase_row @ v]])

    def jacobian(self, x: np.ndarray, p: float, rows: int | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """``(dG/dx, dG/dp)`` with shapes ``(N+1, N+1)`` and ``(N+1,)``.

        With ``rows = m`` only the state rows ``0..m-1`` and the phase-condition row are
        filled (rows ``m..N-1`` are left zero): at a state with the ``Z_l`` symmetry
        (period ``m = N / l``, :meth:`fold_period`) that is all the folded solves
        (:class:`~.palc._Factor`) and the Bloch blocks of :meth:`spectrum` read.  ``c D``
        is left out where ``|c| <= SYMMETRIC_C`` (sigma = 0, where ``c`` is the phase
        condition's multiplier at rounding level: entries below ``1e-12 |D|``; the Newton
        fixed point is that of the residual, which keeps it).
        The last one is remembered: :meth:`spectrum` at the same ``(x, p)`` (the tangent
        and the stability of a new point) reuses its block ``dF/dv + c D`` (read-only)."""
        if self.linalg.matrix_free:
            raise DenseJacobianError("a dense Jacobian was asked for on the matrix-free path")
        key = (float(p), np.asarray(x, dtype=float).tobytes(), rows)
        if self._last_jac is not None and self._last_jac[0] == key:
            return self._last_jac[1], self._last_jac[2]
        v, c = x[:-1], x[-1]
        k = self.n if rows is None else int(rows)
        gx = np.zeros((self.size, self.size))
        gx[:k, :-1] = self.field_jacobian(v, p, rows)
        if abs(c) > SYMMETRIC_C:
            gx[:k, :-1] += c * self.D[:k]
        gx[:-1, -1] = spectral_derivative(v)
        gx[-1, :-1] = self.phase_row
        gp = np.concatenate([self.field_dp(v, p), [0.0]])
        gx.flags.writeable = False
        gp.flags.writeable = False
        self._last_jac = (key, gx, gp)
        return gx, gp

    def _bloch_period(self, v: np.ndarray) -> int | None:
        """``m = N / l`` if ``v`` is invariant under the shift by ``m`` nodes (a mode-``l``
        branch of the ring's ``Z_l`` symmetry) and ``1 <= l <= BLOCH_MAX``, else ``None``
        (``l = 1``: the period is ``N``, one block, split by the reflection alone)."""
        l = self.mode
        if not 1 <= l <= BLOCH_MAX or self.n % l:
            return None
        m = self.n // l
        scale = max(float(np.max(np.abs(v))), 1e-300)
        return m if float(np.max(np.abs(np.roll(v, m) - v))) <= 1e-9 * scale else None

    def reflection(self, v: np.ndarray) -> np.ndarray | None:
        """The node permutation ``k -> k'`` with ``x_k' = -x_k`` (mod 1) if ``v`` is odd under
        it (``v_k' = -v_k``: the reflection-symmetric representative the phase condition
        selects at sigma = 0), else ``None``.  The Jacobian at such a state commutes with
        the reflection, so :func:`rightmost_symmetric` splits each real Bloch block into
        its even and odd parts."""
        refl = self._refl
        if refl is None:
            return None
        scale = max(float(np.max(np.abs(v))), 1e-300)
        return refl if float(np.max(np.abs(v[refl] + v))) <= 1e-9 * scale else None

    def fold_period(self, y: np.ndarray) -> int | None:
        """The period ``n / l`` of the state part of ``y = (v, c[, p])`` if it has the
        ``Z_l`` symmetry (:meth:`_bloch_period`): the linear solves of the continuation
        then work on the fixed subspace (:class:`~.palc._Factor`)."""
        return self._bloch_period(np.asarray(y)[: self.n])

    def _bloch_eigs(self, x: np.ndarray, p: float, period: int):
        """All co-moving eigenvalues by Bloch block (:func:`~.floquet.bloch_eigenvalues`)
        with their blocks and block 0's vectors, remembered for the last point (the
        spectrum and the Floquet multipliers of a point share them)."""
        key = (float(p), np.asarray(x, dtype=float).tobytes(), period)
        if self._bloch_last is not None and self._bloch_last[0] == key:
            return self._bloch_last[1]
        gx, _ = self.jacobian(x, p, rows=period)
        out = bloch_eigenvalues(gx[:period, :-1], period, vectors0=True)
        self._bloch_last = (key, out)
        return out

    def floquet(self, x: np.ndarray, p: float, blocks: list[int] | None = None
                ) -> Multipliers | None:
        """Floquet multipliers of the rotating wave ``x = (V, c)`` by the linear algebra
        :attr:`linalg` (:meth:`dense_floquet` on the dense path)."""
        return self.linalg.floquet(self, x, p, blocks)

    def dense_floquet(self, x: np.ndarray, p: float, blocks: list[int] | None = None
                      ) -> Multipliers | None:
        """Floquet multipliers of the rotating wave ``x = (V, c)`` over its period
        ``1 / (l |c|)``, from the Bloch blocks of ``A = dF/dv + c D``
        (:func:`~.floquet.floquet_multipliers`; ``blocks`` as for
        :func:`~.floquet.bloch_eigenvalues`).  ``None`` for an equilibrium (``|c|`` at
        rounding level) or a state without the ``Z_l`` symmetry."""
        v, c = x[:-1], float(x[-1])
        period = self._bloch_period(v)
        if abs(c) <= SYMMETRIC_C or period is None:
            return None
        key = (float(p), np.asarray(x, dtype=float).tobytes(), period)
        if self._bloch_last is not None and self._bloch_last[0] == key:
            lam, block, _ = self._bloch_last[1]
            if blocks is not None:
                keep = np.isin(block, np.asarray(blocks) % (self.n // period))
                lam, block = lam[keep], block[keep]
        else:
            gx, _ = self.jacobian(x, p, rows=period)
            lam, block = bloch_eigenvalues(gx[:period, :-1], period, blocks)
        return floquet_multipliers(lam, block, self.mode, c)

    # ---------------------------------------------------------------- observables
    def r(self, x: np.ndarray) -> float:
        """Mode-q amplitude of the deviation (:func:`twistkit.estimators.leading_term`)."""
        return float(leading_term(self.theta + x[:-1], self.q, offset=self.offset).r)

    def amplitude(self, x: np.ndarray) -> float:
        """Mode-l sine amplitude ``(2/N) sum_k sin(2 pi l x_k) v_k`` (the branch's own)."""
        return float(self.amp_row @ x[:-1])

    def spectrum(self, x: np.ndarray, p: float) -> Spectrum:
        """The co-moving spectrum by the linear algebra :attr:`linalg` (:meth:`dense_spectrum`
        on the dense path, Lanczos / Arnoldi on the Bloch blocks on the matrix-free one)."""
        return self.linalg.spectrum(self, x, p)

    def dense_spectrum(self, x: np.ndarray, p: float) -> Spectrum:
        """Eigenvalues in the co-moving frame with the neutral translation mode removed.

        The linearisation of ``v_t = F(v) + c v_x`` at ``V`` is ``A = dF/dv + c D``; the
        translation symmetry gives ``A D V = 0`` in the CL and, up to exponentially small
        terms, in the KM.  The eigenvalue removed is the one whose eigenvector is best
        aligned with ``D V`` (cosine ``> NEUTRAL_ALIGN``) among those with
        ``|lambda| < NEUTRAL_TOL``; if there is none (the discretisation does not resolve
        the translation, e.g. a non-smooth profile), nothing is removed and
        :attr:`Spectrum.neutral_found` is false.  :attr:`Spectrum.eigenvalues` are the others
        by decreasing real part (above ``DENSE_EIG_MAX`` unknowns only the ``LEADING``
        rightmost ones).  :attr:`Spectrum.aligned` is the eigenvalue best aligned with
        ``D V`` whatever its size (``None`` if no cosine exceeds ``NEUTRAL_ALIGN`` or no
        eigenvectors were computed), and :attr:`Spectrum.unaligned_max` the largest real part
        of the others: the test function of the bifurcation detector.  Where the aligned
        eigenvalue (the translation, pinned by the discreteness of the ring or grid) grows
        past ``NEUTRAL_TOL`` it is kept in the spectrum returned (the point is reported
        unstable, as it is: the state slides along the lattice), but a bifurcation is an
        eigenvalue of the other modes crossing, see ``docs/continuation.md``.

        At ``sigma = 0`` and ``c = 0`` both models are gradient systems: ``dF/dv`` is
        symmetric (``cos(u_j - u_k)`` times a symmetric coupling, eq. (1) /
        (6)), checked here to rounding on the matrix itself.  Then the real
        symmetric eigensolver is used (LAPACK ``syevr``; above ``DENSE_EIG_MAX`` only the
        ``LEADING + 1`` rightmost pairs), about 10x cheaper than the nonsymmetric
        eigenproblem; otherwise :func:`_rightmost` (dense, or ARPACK above ``DENSE_EIG_MAX``).
        """
        v, c = x[:-1], x[-1]
        dv = spectral_derivative(v)
        period = self._bloch_period(v)
        symmetric = done = False
        if period is not None and abs(c) <= SYMMETRIC_C:
            # Bloch blocks from the first period's rows alone; a commutes with the shift,
            # so it is symmetric iff every block is Hermitian (checked in the solver)
            gx, _ = self.jacobian(x, p, rows=period)
            got = rightmost_symmetric(gx[:period, :-1], period, self.reflection(v),
                                       check=True)
            if got is not None:
                lam, vec = got
                symmetric = done = True
        if not done and period is not None:
            # a rotating wave (or a non-symmetric Jacobian): all eigenvalues, block by
            # block (dense, l eigenproblems of N / l; block-0 vectors for the neutral mode)
            lam, _, vec = self._bloch_eigs(x, p, period)
            done = True
        if not done:
            gx, _ = self.jacobian(x, p)
            a = gx[:-1, :-1]
            scale = float(np.max(np.abs(a))) if a.size else 0.0
            symmetric = abs(c) <= SYMMETRIC_C and \
                float(np.max(np.abs(a - a.T))) <= 1e-12 * max(scale, 1.0)
            lam, vec = rightmost_symmetric(a) if symmetric else _rightmost(a)
        return classify_spectrum(lam, vec, dv, a if not done else None)


def classify_spectrum(lam: np.ndarray, vec: np.ndarray | None, dv: np.ndarray,
                      a: np.ndarray | None = None) -> Spectrum:
    """The :class:`Spectrum` of eigenvalues ``lam`` (with the eigenvectors ``vec`` of Bloch
    block 0 on one period, or of the whole matrix, as columns for the first eigenvalues):
    the translation mode aligned with ``dv = D V`` removed (``NEUTRAL_TOL``,
    ``NEUTRAL_ALIGN``, :meth:`RelativeEquilibriumProblem.spectrum`).  ``a``: the matrix,
    whose eigenvectors are computed when ``vec`` is ``None`` and a candidate exists."""
    neutral: complex | None = None
    if vec is not None and vec.shape[0] < dv.size:  # Bloch block 0: the first period
        dv = dv[: vec.shape[0]]
    nrm = float(np.linalg.norm(dv))
    best, best_align = -1, NEUTRAL_ALIGN
    small = np.flatnonzero(np.abs(lam) < NEUTRAL_TOL) if nrm > 0 else np.zeros(0, int)
    if vec is None and small.size and a is not None:
        # eigenvectors only when a candidate exists (inverse iteration from D V would
        # align with D V at every shift, since D V is itself an eigenvector)
        lam, vec = np.linalg.eig(a)
        small = np.flatnonzero(np.abs(lam) < NEUTRAL_TOL)
    aligned: complex | None = None
    if vec is not None and nrm > 0 and vec.shape[1]:
        # columns are the block-0 eigenvectors (Bloch) or all of them
        cos = np.abs(vec.conj().T @ dv) / np.maximum(np.linalg.norm(vec, axis=0) * nrm,
                                                     1e-300)
        top = int(np.argmax(cos))
        if cos[top] > NEUTRAL_ALIGN:
            aligned = complex(lam[top])
        for i in small:
            if i < cos.size and cos[i] > best_align:
                best, best_align = int(i), float(cos[i])
    if best >= 0:
        neutral = complex(lam[best])
        lam = np.delete(lam, best)
    lam = np.asarray(lam, dtype=complex)
    lam = lam[np.argsort(-lam.real)]
    rest = lam
    if aligned is not None and not (neutral is not None and neutral == aligned):
        rest = np.delete(lam, int(np.argmin(np.abs(lam - aligned))))
    unaligned_max = float(rest[0].real) if rest.size else -np.inf
    return Spectrum(lam, neutral, aligned, unaligned_max)


#: Centres of the representative of a modulated state (:class:`RelativeEquilibriumProblem`).
LATTICES = ("node", "midpoint")

#: ``|c|`` up to which ``c D`` is dropped from a symmetric ``dF/dv`` in ``spectrum`` (at
#: sigma = 0 the multiplier ``c`` comes out at rounding level).
SYMMETRIC_C = 1e-12
#: Largest ``l`` for which ``spectrum`` block-diagonalises a mode-``l`` state's Jacobian.
BLOCH_MAX = 16


#: An eigenvalue is the neutral translation mode only if it is this small (in the KM and
#: on coarse CL grids the translation is broken: rate 2e-4 at n = 100, 5e-3 at M = 32) ...
NEUTRAL_TOL = 1e-2
#: ... and its eigenvector's cosine with ``D V`` is above this (0.92 for the unstable
#: direction of an under-resolved profile that must not be removed, see the docs).
NEUTRAL_ALIGN = 0.9


#: Largest matrix whose full spectrum is computed densely in ``spectrum``.
DENSE_EIG_MAX = 200
#: Number of rightmost eigenvalues computed above ``DENSE_EIG_MAX``.
LEADING = 6


def _rightmost(a: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """All eigenvalues (small ``a``; no vectors) or ``LEADING`` rightmost pairs (ARPACK).

    Above ``DENSE_EIG_MAX`` the ``ARPACK_K`` eigenpairs nearest the shift ``s0`` are
    computed with ARPACK in shift-invert mode (one LU) and the ``LEADING`` rightmost of them
    returned.  ``s0`` is Bendixson's bound on the real parts (every eigenvalue of ``a`` has
    ``Re lambda <= lambda_max((a + a^T) / 2)``; the top eigenvalue of the symmetric part by
    Lanczos) plus ``ARPACK_MARGIN``: just right of the spectrum (a Gershgorin bound would
    lie far to the right when ``c D`` is large, where the eigenvalues nearest the shift are
    ordered by their imaginary parts and the rightmost pair can be missed).  The starting
    vectors are fixed, so the result does not depend on ARPACK's random start.  Dense
    fallback if ARPACK does not converge.  Tested against the dense eigenvalues of the same
    matrices.
    """
    k_all = a.shape[0]
    if k_all <= DENSE_EIG_MAX:
        return np.linalg.eigvals(a), None
    import scipy.sparse.linalg as spla

    v0 = np.full(k_all, k_all**-0.5)
    try:
        top = spla.eigsh(0.5 * (a + a.T), k=1, which="LA", v0=v0, tol=1e-10)[0]
        s0 = float(top[0]) + ARPACK_MARGIN
        lam, vec = spla.eigs(a, k=min(ARPACK_K, k_all - 2), sigma=s0, which="LM", tol=1e-10,
                             v0=v0)
    except (spla.ArpackNoConvergence, RuntimeError):
        return np.linalg.eigvals(a), None
    order = np.argsort(-lam.real)[:LEADING]
    return lam[order], vec[:, order]


#: Eigenpairs ARPACK computes near the shift in :func:`_rightmost` (of which the ``LEADING``
#: rightmost are kept) and the shift's distance right of Bendixson's bound.
ARPACK_K = 3 * LEADING
ARPACK_MARGIN = 0.5


def _reflection_permutation(x: np.ndarray, center: float = 0.0) -> np.ndarray | None:
    """Index ``k'`` of the node at ``2 x_c - x_k`` (mod 1) for every node ``k`` of the
    equispaced grid ``x`` (``None`` if the grid is not symmetric under that reflection).

    Examples
    --------
    >>> _reflection_permutation(np.arange(1, 5) / 4).tolist()  # KM nodes x = k / n
    [2, 1, 0, 3]
    >>> _reflection_permutation(np.arange(1, 5) / 4, center=1 / 8).tolist()  # midpoints
    [3, 2, 1, 0]
    """
    n = x.size
    off = float(x[0]) * n
    j = np.rint(((2 * center - x) % 1.0) * n - off).astype(int) % n
    ok = np.allclose(np.cos(2 * np.pi * (x[j] + x - 2 * center)), 1.0, atol=1e-9) and \
        np.array_equal(np.sort(j), np.arange(n))
    return j if ok else None


def _parity_bases(rho: np.ndarray, sign: np.ndarray):
    """Orthonormal bases of the even and odd subspaces of the signed permutation
    ``(R w)_a = sign_a w_{rho_a}`` (an involution), each as ``(i1, c1, i2, c2)``: basis vector
    ``b`` is ``c1[b] e_{i1[b]} + c2[b] e_{i2[b]}``."""
    a = np.arange(rho.size)
    pair = a < rho
    fixed = a == rho
    r2 = np.sqrt(0.5)
    fe = a[fixed & (sign > 0)]
    fo = a[fixed & (sign < 0)]
    pa, pb, ps = a[pair], rho[pair], sign[pair] * r2
    one = np.ones
    even = (np.concatenate([fe, pa]), np.concatenate([one(fe.size), np.full(pa.size, r2)]),
            np.concatenate([fe, pb]), np.concatenate([np.zeros(fe.size), ps]))
    odd = (np.concatenate([fo, pa]), np.concatenate([one(fo.size), np.full(pa.size, r2)]),
           np.concatenate([fo, pb]), np.concatenate([np.zeros(fo.size), -ps]))
    return even, odd


def _restrict(b: np.ndarray, basis) -> np.ndarray:
    """``Q^T b Q`` for the sparse orthonormal basis ``Q`` of :func:`_parity_bases`."""
    i1, c1, i2, c2 = basis
    # the rows first (contiguous gathers), then the columns of the k x N result
    rows = c1[:, None] * b[i1] + c2[:, None] * b[i2]
    return rows[:, i1] * c1 + rows[:, i2] * c2


def _expand(vec: np.ndarray, basis, m: int) -> np.ndarray:
    """``Q vec``: coefficients in the basis of :func:`_parity_bases` back to ``m`` nodes."""
    i1, c1, i2, c2 = basis
    out = np.zeros((m, vec.shape[1]), dtype=vec.dtype)
    out[i1] += c1[:, None] * vec
    out[i2] += c2[:, None] * vec
    return out


def rightmost_symmetric(a: np.ndarray, period: int | None = None,
                         reflection: np.ndarray | None = None, check: bool = False):
    """Eigenpairs of a symmetric ``a``: all of them up to ``DENSE_EIG_MAX``, else the
    ``LEADING + 1`` rightmost ones (LAPACK ``syevr`` with an index range; the extra one
    leaves ``LEADING`` after the neutral mode is removed).

    With ``period = m`` (``a`` commutes with the shift by ``m`` of ``N = l m`` nodes: the
    Jacobian at a state with that symmetry) ``a`` is block-diagonalised by the discrete
    Fourier transform over the ``l`` copies (Bloch decomposition): the spectrum is the union
    of those of the Hermitian ``m x m`` blocks ``B_j = sum_s a[:m, s m:(s+1) m] w^{j s}``,
    ``w = exp(2 pi i / l)``, ``l`` eigenproblems of size ``N / l``.  ``a`` is real, so
    ``B_{l-j} = conj(B_j)`` has the same eigenvalues: only ``j <= l / 2`` are solved.

    With ``reflection`` (the node permutation ``k -> k'``, ``x_k' = -x_k``, under which the
    state is odd, so ``a`` commutes with it) each real block (``j = 0`` and ``j = l / 2``)
    commutes with the reflection restricted to it, a signed permutation of the ``m`` nodes
    of one period (sign ``(-1)^s`` for a node mapped into copy ``s`` in the antiperiodic
    block ``j = l / 2``); it splits into its even and odd parts (:func:`_parity_bases`), two
    eigenproblems of about ``m / 2`` (dihedral symmetry ``D_l``).

    The vectors returned are those of block 0 (invariant under the shift; the translation
    mode ``D V`` lives there; with ``reflection`` only its even part, where ``D V`` of an
    odd ``V`` lies) on the first period; those eigenvalues come first, in the order of the
    columns.

    ``a`` may be just the first ``m`` rows (shape ``(m, N)``) when ``period`` is given: the
    blocks need no more.  With ``check``, ``None`` is returned unless every block is
    Hermitian to ``1e-12`` of the largest entry (equivalent to ``a`` being symmetric, as
    the Fourier transform that block-diagonalises it is unitary).
    """
    import scipy.linalg as sla

    n = a.shape[1]
    keep = n if n <= DENSE_EIG_MAX else LEADING + 1

    def top(b, vectors=True):
        k = b.shape[0]
        if k == 0:
            return np.zeros(0), np.zeros((0, 0))
        idx = None if keep >= k else [k - keep, k - 1]
        out = sla.eigh(0.5 * (b + b.conj().T), subset_by_index=idx, driver="evr",
                       check_finite=False, eigvals_only=not vectors)
        return out if vectors else (out, None)

    if period is None or n % period:
        return top(a)
    l, m = n // period, period
    tol = 1e-12 * max(float(np.max(np.abs(a[:m]))), 1.0)
    lams, vec0 = [], None
    for j in range(l // 2 + 1):
        b = a[:m] if l == 1 else bloch_block(a, m, j)  # one copy: the matrix itself
        real = j == 0 or 2 * j == l  # w^j = +-1: a real block
        if check and float(np.max(np.abs(b - b.conj().T))) > tol:
            return None
        if real and reflection is not None:
            rho = reflection[:m] % m
            sign = np.ones(m) if j == 0 else (-1.0) ** (reflection[:m] // m)
            even, odd = _parity_bases(rho, sign)
            lam, vec = top(_restrict(b, even), vectors=j == 0)
            lam_odd, _ = top(_restrict(b, odd), vectors=False)
            if j == 0:
                vec0 = _expand(vec, even, m)
            lams.extend([lam, lam_odd])
        else:
            lam, vec = top(b, vectors=j == 0)
            if j == 0:
                vec0 = vec
            lams.append(lam)
            if not real:  # B_{l-j} = conj(B_j): the same eigenvalues again
                lams.append(lam)
    lam_all = np.concatenate(lams)
    order = np.argsort(-lam_all)[:keep]
    # block-0 eigenvalues first: column i of the vectors belongs to eigenvalue i
    zero = np.sort(order[order < lams[0].size])
    rest = order[order >= lams[0].size]
    assert vec0 is not None
    return np.concatenate([lam_all[zero], lam_all[rest]]), vec0[:, zero]
