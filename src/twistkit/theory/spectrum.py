"""Linear stability of the q-twisted state: the CL spectrum (section 3) and the exact
spectrum of the finite-n Kuramoto Jacobian.

Continuum limit
---------------
Linearising the CL eq. (eqn:csys) about ``u = 2 pi q x + Omega t`` gives the operator ``L`` of
section 3.  It is diagonal in the Fourier basis: ``phi = 1`` has ``lambda = -b1`` and
``phi = exp(+2 pi i l x)``, ``l in N``, has::

    lambda_l = chi_1(l, q) cos(sigma) - b1 - i chi_2(l, q) sin(sigma)

(``exp(-2 pi i l x)`` has the complex conjugate).  With the box-kernel multipliers
``S(m) = sin(2 pi m kappa) / (pi m)``, ``S(0) = 2 kappa``::

    chi_1(l, q) = (S(l - q) + S(l + q)) / 2 - S(q),
    chi_2(l, q) = (S(l - q) - S(l + q)) / 2,

which is the printed case distinction of section 3 written once (``l = q`` is the
``S(0) = 2 kappa`` case).  Hence ``chi_1(l, q) -> -S(q) = -sin(2 pi q kappa)/(pi q)`` as
``l -> inf`` with ``|chi_1(l, q) + S(q)| <= 1 / (pi (l - q))`` for ``l > q``; this bound is
what justifies truncating the supremum in the stability condition eq. (eqn:ls).

Finite n
--------
At the twisted state ``v = 0`` the Jacobian of eq. (eqn:dsys1) on a circulant graph is the
circulant matrix with first row ``c(d) = w(d) cos(2 pi q d/n + sigma)/n`` (``d != 0``) and
diagonal ``-sum_{d != 0} c(d) - b1``.  Its eigenvector ``exp(2 pi i m k/n)`` has eigenvalue
``lambda_m = sum_d c(d) exp(2 pi i m d/n)`` (an FFT), exactly.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from twistkit.errors import ParameterError
from twistkit.graphs.coupling_kernels import box_multiplier
from twistkit.guards import require_memory

__all__ = [
    "box_multiplier",
    "chi1",
    "chi2",
    "chi1_limit",
    "varphi",
    "zeta0",
    "kappa_q",
    "b1q",
    "cl_eigenvalues",
    "critical_b1",
    "sup_mode_eigen_real",
    "finite_n_eigenvalues",
    "finite_n_critical_b1",
    "is_stable",
]


# ----------------------------------------------------------------------------- checks
def check_q(q) -> int:
    """Validate the twist ``q`` (an integer ``>= 1``)."""
    if isinstance(q, bool):
        raise ParameterError("q", q, "an integer q >= 1", "not an integer")
    if isinstance(q, float) and q.is_integer():
        q = int(q)
    if not isinstance(q, int | np.integer):
        raise ParameterError("q", q, "an integer q >= 1", "not an integer")
    if q < 1:
        raise ParameterError("q", q, "an integer q >= 1")
    return int(q)


def check_kappa(kappa) -> float:
    """Validate ``0 < kappa <= 1/2``."""
    try:
        k = float(kappa)
    except (TypeError, ValueError):
        raise ParameterError("kappa", kappa, "0 < kappa <= 1/2", "not a number") from None
    if not (0.0 < k <= 0.5):
        raise ParameterError("kappa", kappa, "0 < kappa <= 1/2")
    return k


def check_sigma(sigma) -> float:
    """Validate a finite ``sigma`` in ``(-pi/2, pi/2)`` (where the theory holds)."""
    try:
        s = float(sigma)
    except (TypeError, ValueError):
        raise ParameterError("sigma", sigma, "-pi/2 < sigma < pi/2", "not a number") from None
    if not (abs(s) < math.pi / 2):
        raise ParameterError("sigma", sigma, "-pi/2 < sigma < pi/2")
    return s


def check_b3(b3) -> float:
    """Validate a finite cubic gain ``b3 >= 0``."""
    b = float(b3)
    if not (math.isfinite(b) and b >= 0):
        raise ParameterError("b3", b3, "a finite number b3 >= 0")
    return b


def check_b1(b1) -> float:
    try:
        b = float(b1)
    except (TypeError, ValueError):
        raise ParameterError("b1", b1, "a finite number b1 >= 0", "not a number") from None
    if not (math.isfinite(b) and b >= 0):
        raise ParameterError("b1", b1, "a finite number b1 >= 0")
    return b


# ----------------------------------------------------------------------------- CL spectrum
def chi1(l, q: int, kappa: float):
    """``chi_1(l, q)`` of section 3 (real part of the eigenvalue of mode ``l`` over cos sigma).

    Vectorised over ``l`` (integers ``>= 0``; ``chi_1(0, q) = 0``).
    """
    q = check_q(q)
    kappa = check_kappa(kappa)
    if np.ndim(l) == 0:  # one mode: memoised (the theory figures ask for ~20,000)
        return _chi1_one(l.item() if isinstance(l, np.generic | np.ndarray) else l, q, kappa)
    l = np.asarray(l)
    out = 0.5 * (box_multiplier(l - q, kappa) + box_multiplier(l + q, kappa)) - box_multiplier(
        q, kappa
    )
    return out if np.ndim(out) else float(out)


@functools.lru_cache(maxsize=1 << 16)
def _chi1_one(l, q: int, kappa: float) -> float:
    """:func:`chi1` of one mode: the same operations on numbers (the same bits)."""
    return float(0.5 * (box_multiplier(l - q, kappa) + box_multiplier(l + q, kappa))
                 - box_multiplier(q, kappa))


def chi2(l, q: int, kappa: float):
    """``chi_2(l, q)`` of section 3 (minus the imaginary part over sin sigma). Vectorised."""
    q = check_q(q)
    kappa = check_kappa(kappa)
    if np.ndim(l) == 0:
        return _chi2_one(l.item() if isinstance(l, np.generic | np.ndarray) else l, q, kappa)
    l = np.asarray(l)
    out = 0.5 * (box_multiplier(l - q, kappa) - box_multiplier(l + q, kappa))
    return out if np.ndim(out) else float(out)


@functools.lru_cache(maxsize=1 << 16)
def _chi2_one(l, q: int, kappa: float) -> float:
    """:func:`chi2` of one mode: the same operations on numbers (the same bits)."""
    return float(0.5 * (box_multiplier(l - q, kappa) - box_multiplier(l + q, kappa)))


def chi1_limit(q: int, kappa: float) -> float:
    """``lim_{l -> inf} chi_1(l, q) = -sin(2 pi q kappa)/(pi q)``."""
    return -float(box_multiplier(check_q(q), check_kappa(kappa)))


def varphi(zeta):
    """``varphi(zeta) = sin(zeta)(2 - cos zeta)/zeta`` of section 3 (``varphi(0) = 1``)."""
    z = np.asarray(zeta, dtype=float)
    safe = np.where(z == 0, 1.0, z)
    out = np.where(z == 0, 1.0, np.sin(safe) * (2 - np.cos(safe)) / safe)
    return out if out.ndim else float(out)


def zeta0() -> float:
    """The unique root of ``varphi(zeta) = 1`` in ``(0, pi)`` (section 3), ``2.1391...``.

    ``varphi(zeta) - 1 = (sin zeta (2 - cos zeta) - zeta)/zeta``; the numerator ``g`` is
    solved by Brent's method to ``xtol = 4 eps`` and polished with Newton steps.
    """
    import scipy.optimize as sopt  # SciPy's root finders load with the first use

    g = lambda z: math.sin(z) * (2 - math.cos(z)) - z  # noqa: E731
    dg = lambda z: math.cos(z) * (2 - math.cos(z)) + math.sin(z) ** 2 - 1  # noqa: E731
    z = sopt.brentq(g, 1.0, 3.0, xtol=1e-16, rtol=4 * np.finfo(float).eps, maxiter=200)
    for _ in range(3):
        step = g(z) / dg(z)
        if abs(step) < 1e-17:
            break
        z -= step
    return float(z)


def kappa_q(q: int) -> float:
    """``kappa_q = zeta_0 / (2 pi q)``: ``chi_1(q, q)`` changes sign there (prop:3a(ii))."""
    return zeta0() / (2 * math.pi * check_q(q))


def b1q(q: int, kappa: float, sigma: float) -> float:
    """``b_{1q} = chi_1(q, q) cos(sigma)``, eq. (eqn:b1q)."""
    return float(chi1(q, q, kappa)) * math.cos(float(sigma))


def cl_eigenvalues(l, q: int, kappa: float, sigma: float, b1: float):
    """Eigenvalue of ``L`` for ``phi = exp(+2 pi i l x)`` (section 3), vectorised over ``l``.

    ``l = 0`` gives ``-b1`` (``phi = 1``); ``l >= 1`` gives
    ``chi_1(l,q) cos(sigma) - b1 - i chi_2(l,q) sin(sigma)``; the mode ``exp(-2 pi i l x)``
    has the complex conjugate.
    """
    l = np.asarray(l)
    lam = chi1(l, q, kappa) * math.cos(sigma) - b1 - 1j * chi2(l, q, kappa) * math.sin(sigma)
    lam = np.where(l == 0, -b1 + 0j, lam)
    return lam if lam.ndim else complex(lam)


def sup_mode_eigen_real(
    q: int,
    kappa: float,
    sigma: float,
    *,
    exclude: int | None = None,
    l_max: int = 1_000_000,
    stop_below: float | None = None,
) -> tuple[float, int, float, int]:
    """``sup_{l in N, l != exclude} chi_1(l, q) cos(sigma)`` with a justified truncation.

    The search over ``l <= L`` (``L`` growing geometrically) stops as soon as the best value
    found exceeds ``cos(sigma) lim + |cos sigma| / (pi (L - q))``, the bound on every
    ``l > L`` (module docstring): the supremum is then attained and exact.  If ``l_max`` is
    reached first, the supremum lies in ``[max(best, cos(sigma) lim), max(best, bound)]``.
    With ``stop_below``, the search also stops once that upper end is below ``stop_below``
    (enough to decide a sign, e.g. ``mu_j < 0``).

    Returns
    -------
    (value, mode, upper_bound, L)
        ``value`` the supremum (lower end of the bracket if not attained), ``mode`` the ``l``
        of the best value found, ``upper_bound`` a rigorous upper bound, ``L`` the range
        searched.
    """
    q = check_q(q)
    kappa = check_kappa(kappa)
    cs = math.cos(float(sigma))
    lim = chi1_limit(q, kappa) * cs
    big_l = max(64, 8 * q)
    while True:
        l = np.arange(1, big_l + 1)
        vals = chi1(l, q, kappa) * cs
        if exclude is not None and 1 <= exclude <= big_l:
            vals[exclude - 1] = -np.inf
        i = int(np.argmax(vals))
        best, mode = float(vals[i]), int(l[i])
        tail = lim + abs(cs) / (math.pi * (big_l - q))
        if best > tail:
            return best, mode, best, big_l
        if big_l >= l_max or (stop_below is not None and max(best, tail) < stop_below):
            return max(best, lim), mode, max(best, tail), big_l
        big_l = min(4 * big_l, l_max)


def critical_b1(q: int, kappa: float, sigma: float) -> tuple[float, int]:
    """Smallest ``b1`` above which eq. (eqn:ls) holds for every ``l in N``, and its mode.

    Returns ``(b1c, mode)`` with ``b1c = sup_{l >= 1} chi_1(l, q) cos(sigma)`` and ``mode`` the
    ``l`` attaining it, which need not be ``q`` (e.g. small ``kappa``).  The supremum over
    ``N`` is reduced to a finite maximum by the tail bound
    ``|chi_1(l,q) - lim| <= 1/(pi (l - q))`` (:func:`sup_mode_eigen_real`).  Because
    ``chi_1(q,q) - lim = kappa + sin(4 pi q kappa)/(4 pi q) > 0``, the supremum is always
    attained.  ``b1c`` may be ``<= 0``: the twisted state is then stable for every ``b1 > 0``.
    """
    value, mode, _, _ = sup_mode_eigen_real(q, kappa, sigma)
    return value, mode


# ----------------------------------------------------------------------------- finite n
def _offset_weights(n: int, kappa: float, graph: str) -> np.ndarray:
    from twistkit.graphs import make_graph

    return np.asarray(make_graph(graph, n, kappa).offset_weights(), dtype=float)


def finite_n_eigenvalues(
    n: int, q: int, kappa: float, sigma: float, b1: float, graph: str = "ring"
) -> np.ndarray:
    """Exact spectrum of the KM Jacobian at the q-twisted state (circulant), by FFT.

    Parameters
    ----------
    n, q, kappa, sigma, b1
        As in :class:`twistkit.params.Params`; ``graph`` is ``"ring"`` or ``"complete"``.

    Returns
    -------
    ndarray of complex, shape (n,)
        ``lam[m]`` is the eigenvalue of the eigenvector ``exp(2 pi i m k / n)``, ``m = 0..n-1``
        (``m`` and ``n - m`` are complex conjugates; ``lam[0] = -b1``).  Mode ``m`` is the
        finite-n counterpart of the CL mode ``exp(2 pi i m x)`` (``cl_eigenvalues``).
    """
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 3:
        raise ParameterError("n", n, "an integer n >= 3")
    q = check_q(q)
    if 2 * q >= n:
        raise ParameterError("q", q, f"an integer 1 <= q < n/2 (n = {n})")
    # the coupling row, its FFT and the eigenvalues: about 6 complex arrays of size n
    require_memory("n", n, 96.0 * n, f"the spectrum of {n} modes")
    kappa = check_kappa(kappa)
    return circulant_eigenvalues(_offset_weights(int(n), kappa, graph), q, sigma, b1)


def circulant_eigenvalues(
    offset_weights: np.ndarray, q: int, sigma: float, b1: float = 0.0
) -> np.ndarray:
    """Spectrum of the KM Jacobian at the q-twisted state of any circulant graph, by FFT.

    With offset weights ``w(d) = w_{k, k+d}`` the Jacobian is circulant and its eigenvalue on
    ``exp(2 pi i m k/n)`` is
    ``lam_m = (1/n) sum_{d != 0} w(d) cos(2 pi q d/n + sigma) (exp(2 pi i m d/n) - 1) - b1``.
    """
    w = np.asarray(offset_weights, dtype=float)
    n = w.size
    d = np.arange(n)
    c = w * np.cos(2 * np.pi * q * d / n + sigma) / n
    c[0] = 0.0
    # sum_d c(d) exp(+2 pi i m d / n) = n * ifft(c)[m]
    lam = n * np.fft.ifft(c) - c.sum()
    lam -= b1
    lam[0] = -b1 + 0j
    return lam


def finite_n_critical_b1(
    n: int, q: int, kappa: float, sigma: float, graph: str = "ring"
) -> tuple[float, int]:
    """Finite-n analogue of :func:`critical_b1`: ``max_{m != 0} Re lambda_m(b1 = 0)``.

    Returns ``(b1c, mode)`` with ``mode`` in ``1..n//2`` (``m`` and ``n - m`` share the real
    part).  The ``n``-node twisted state is linearly stable iff ``b1 > max(b1c, 0)``.
    """
    lam = finite_n_eigenvalues(n, q, kappa, sigma, 0.0, graph)
    half = np.arange(1, n // 2 + 1)
    re = lam.real[half]
    i = int(np.argmax(re))
    return float(re[i]), int(half[i])


def graph_critical_b1(
    graph, q: int, sigma: float, *, max_dense_n: int = 1024
) -> tuple[float | None, int | None]:
    """Critical ``b1`` of the twisted state on any graph: FFT if circulant, else dense.

    Circulant graphs use :func:`circulant_eigenvalues` and return the mode in ``1..n//2``.
    For a non-circulant graph the Jacobian ``J`` at the target (``b1 = b3 = 0``) still has
    ``J 1 = 0`` (its rows sum to zero); that neutral direction is deflated exactly by a
    Householder reflection and the largest real part of the remaining ``n - 1`` eigenvalues
    is returned (mode ``None``).  ``(None, None)`` above ``max_dense_n`` nodes.
    """
    n = graph.n
    if graph.circulant:
        lam = circulant_eigenvalues(graph.offset_weights(), q, sigma, 0.0)
        half = np.arange(1, n // 2 + 1)
        i = int(np.argmax(lam.real[half]))
        return float(lam.real[half][i]), int(half[i])
    if n > max_dense_n:
        return None, None
    w = graph.dense()
    k = np.arange(1, n + 1)
    th = 2 * np.pi * q * k / n
    c = w * np.cos(th[None, :] - th[:, None] + sigma) / n
    np.fill_diagonal(c, 0.0)
    jac = c - np.diag(c.sum(axis=1))
    # Householder H with H e_1 = 1/sqrt(n); H J H has a zero first column.
    v = -np.full(n, 1 / math.sqrt(n))
    v[0] += 1.0
    beta = 2.0 / (v @ v)
    hj = jac - beta * np.outer(v, v @ jac)
    hjh = hj - beta * np.outer(hj @ v, v)
    eig = np.linalg.eigvals(hjh[1:, 1:])
    return float(np.max(eig.real)), None


def is_stable(
    q: int, kappa: float, sigma: float, b1: float, n: int | None = None, graph: str = "ring"
) -> bool:
    """Linear (asymptotic) stability of the twisted state at gain ``b1``.

    CL (``n=None``): eq. (eqn:ls) for every ``l in N`` and ``-b1 < 0``.  Finite ``n``: every
    eigenvalue of the exact circulant spectrum has negative real part.
    """
    b1 = check_b1(b1)
    if n is None:
        b1c, _ = critical_b1(q, kappa, sigma)
    else:
        b1c, _ = finite_n_critical_b1(n, q, kappa, sigma, graph)
    return bool(b1 > 0 and b1 > b1c)
