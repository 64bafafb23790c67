"""Linear stability of the q-twisted state: the CL spectrum (section 3) and the exact
spectrum of the finite-n Kuramoto Jacobian.

Continuum limit
---------------
Linearising the CL eq. (6) about ``u = 2 pi q x + Omega t`` gives the operator ``L`` of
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
what justifies truncating the supremum in the stability condition eq. (12).

Finite n
--------
At the twisted state ``v = 0`` the Jacobian of eq. (4) on a circulant graph is the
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
    r"""The gain $b_{1q} = \chi_1(q, q)\cos\sigma$ where mode $q$ crosses (eq. (14) of the paper).

    The bifurcation of section 4 of the paper occurs at $b_1 = b_{1q}$; it is the critical gain
    :func:`critical_b1` when mode $q$ is the first to lose stability.

    Parameters
    ----------
    q : int
        Winding number, ``q >= 1``.
    kappa : float
        Coupling range, ``0 < kappa <= 1/2``.
    sigma : float
        Phase lag, ``|sigma| < pi/2``.

    Returns
    -------
    float
        $b_{1q}$.

    Examples
    --------
    >>> round(b1q(1, 0.5, 0.0), 12)          # complete graph: chi_1(q, q) = 1/2
    0.5
    >>> round(b1q(1, 0.4, 0.0), 6)
    0.137219
    """
    return float(chi1(q, q, kappa)) * math.cos(float(sigma))


def cl_eigenvalues(l, q: int, kappa: float, sigma: float, b1: float):
    r"""Eigenvalues of the continuum limit linearised at the twisted state, by Fourier mode.

    For $\phi = e^{2\pi i \ell x}$ (section 3 of the paper) the eigenvalue is
    $\lambda_0 = -b_1$ and, for $\ell \ge 1$,

    $$\lambda_\ell = \chi_1(\ell, q)\cos\sigma - b_1 - i\,\chi_2(\ell, q)\sin\sigma ;$$

    the mode $e^{-2\pi i \ell x}$ has the complex conjugate. Vectorised over ``l``.

    Parameters
    ----------
    l : int or array of int
        Mode numbers ``>= 0``.
    q, kappa, sigma, b1
        As in :class:`twistkit.Params`.

    Returns
    -------
    complex or ndarray of complex
        $\lambda_\ell$, with the shape of ``l``.

    Examples
    --------
    >>> import numpy as np
    >>> lam = cl_eigenvalues(np.array([0, 1, 2]), 2, 0.4, 0.0, 0.5)
    >>> np.round(lam.real, 6).tolist()
    [-0.5, -0.204631, 0.027978]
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
    r"""Critical gain $b_{1c}$ of the q-twisted state in the continuum limit, and its mode.

    The state is linearly stable when $b_1 > \chi_1(\ell, q)\cos\sigma$ for every
    $\ell \ge 1$ (eq. (12) of the paper), that is for $b_1 > \max(b_{1c}, 0)$ with

    $$b_{1c} = \sup_{\ell \ge 1} \chi_1(\ell, q)\cos\sigma .$$

    The mode attaining the supremum need not be $q$ (e.g. at small $\kappa$). The supremum
    over all $\ell$ is reduced to a finite maximum by the tail bound
    $|\chi_1(\ell, q) - \lim| \le 1/(\pi(\ell - q))$; because
    $\chi_1(q, q) - \lim = \kappa + \sin(4\pi q\kappa)/(4\pi q) > 0$ it is always attained.

    Parameters
    ----------
    q : int
        Winding number of the target, ``q >= 1``.
    kappa : float
        Coupling range, ``0 < kappa <= 1/2``.
    sigma : float
        Phase lag, ``|sigma| < pi/2``.

    Returns
    -------
    tuple of (float, int)
        ``(b1c, mode)``; ``b1c <= 0`` means the state is stable for every ``b1 > 0``.

    Examples
    --------
    >>> import math
    >>> b1c, mode = critical_b1(2, 0.4, math.pi / 3)
    >>> round(b1c, 6), mode
    (0.263989, 2)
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
    r"""Exact spectrum of the network's Jacobian at the q-twisted state (circulant), by FFT.

    Parameters
    ----------
    n, q, kappa, sigma, b1
        As in :class:`twistkit.Params`.
    graph : str
        ``"ring"`` or ``"complete"``.

    Returns
    -------
    ndarray of complex, shape (n,)
        ``lam[m]`` is the eigenvalue $\lambda_m$ of the eigenvector $e^{2\pi i m k/n}$,
        ``m = 0..n-1`` (``m`` and ``n - m`` are complex conjugates; $\lambda_0 = -b_1$). Mode
        ``m`` is the finite-n counterpart of the continuum mode $e^{2\pi i m x}$
        (:func:`cl_eigenvalues`).

    Examples
    --------
    >>> lam = finite_n_eigenvalues(8, 1, 0.25, 0.0, 0.1)
    >>> [round(float(x), 6) for x in lam.real[:5]]
    [-0.1, -0.151777, -0.276777, -0.401777, -0.453553]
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
    r"""Critical gain of n nodes: $b_{1c}(n) = \max_{m \ne 0} \operatorname{Re}\lambda_m(b_1 = 0)$.

    The finite-n analogue of :func:`critical_b1`: the $n$-node twisted state is linearly stable
    if and only if $b_1 > \max(b_{1c}(n), 0)$.

    Parameters
    ----------
    n : int
        Number of oscillators.
    q, kappa, sigma
        As in :class:`twistkit.Params`.
    graph : str
        ``"ring"`` or ``"complete"``.

    Returns
    -------
    tuple of (float, int)
        ``(b1c, mode)`` with ``mode`` in ``1..n//2`` (``m`` and ``n - m`` share the real part).

    Examples
    --------
    >>> import math
    >>> b1c, mode = finite_n_critical_b1(40, 2, 0.4, math.pi / 3)
    >>> round(b1c, 6), mode
    (0.261084, 2)
    """
    lam = finite_n_eigenvalues(n, q, kappa, sigma, 0.0, graph)
    half = np.arange(1, n // 2 + 1)
    re = lam.real[half]
    i = int(np.argmax(re))
    return float(re[i]), int(half[i])


def graph_critical_b1(
    graph, q: int, sigma: float, *, max_dense_n: int = 1024
) -> tuple[float | None, int | None]:
    r"""Critical gain of the twisted state on any graph: by FFT if circulant, else dense.

    Circulant graphs use the circulant spectrum and return the mode in ``1..n//2``. For a
    non-circulant graph the Jacobian $J$ at the target ($b_1 = b_3 = 0$) still has
    $J\mathbf 1 = 0$ (its rows sum to zero); that neutral direction is deflated exactly by a
    Householder reflection and the largest real part of the remaining $n - 1$ eigenvalues is
    returned (mode ``None``).

    Parameters
    ----------
    graph : Coupling
        The graph (:func:`twistkit.make_graph`, :func:`twistkit.read_adjacency`).
    q : int
        Winding number of the target.
    sigma : float
        Phase lag.
    max_dense_n : int
        Largest non-circulant graph whose dense spectrum is computed.

    Returns
    -------
    tuple of (float or None, int or None)
        ``(b1c, mode)``; ``(None, None)`` for a non-circulant graph above ``max_dense_n`` nodes.

    Examples
    --------
    >>> import math
    >>> from twistkit.graphs import make_graph
    >>> b1c, mode = graph_critical_b1(make_graph("ring", 40, 0.4), 2, math.pi / 3)
    >>> round(b1c, 6), mode
    (0.261084, 2)
    >>> g = make_graph("sparse-random", 40, 0.4, graph_seed=1, sparsity=0.3)
    >>> graph_critical_b1(g, 1, 0.3)[1] is None
    True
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
    r"""Linear (asymptotic) stability of the twisted state at gain $b_1$.

    Continuum limit (``n=None``): $b_1 > \chi_1(\ell, q)\cos\sigma$ for every $\ell \ge 1$
    (eq. (12) of the paper) and $-b_1 < 0$. Finite ``n``: every eigenvalue of the exact
    circulant spectrum has a negative real part.

    Parameters
    ----------
    q, kappa, sigma, b1
        As in :class:`twistkit.Params`.
    n : int, optional
        Number of nodes of the network; ``None`` for the continuum limit.
    graph : str
        ``"ring"`` or ``"complete"`` (with ``n``).

    Returns
    -------
    bool

    Examples
    --------
    >>> import math
    >>> is_stable(2, 0.4, math.pi / 3, 0.3), is_stable(2, 0.4, math.pi / 3, 0.1)
    (True, False)
    >>> is_stable(2, 0.4, math.pi / 3, 0.3, n=40)
    True
    """
    b1 = check_b1(b1)
    if n is None:
        b1c, _ = critical_b1(q, kappa, sigma)
    else:
        b1c, _ = finite_n_critical_b1(n, q, kappa, sigma, graph)
    return bool(b1 > 0 and b1 > b1c)
