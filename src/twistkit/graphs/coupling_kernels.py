"""Translation-invariant coupling kernels ``W(x)`` beyond the paper's box.

A kernel is a function ``W(x) >= 0`` of the circular distance ``x in [0, 1/2]``; the graphon
is ``W(x, y) = W(dist(x, y))`` and the continuum limit eq. (6) becomes

    du/dt = omega + int_0^1 W(dist(x, y)) sin(u(y) - u(x) + sigma) dy + feedback.

Presets (``name:value``)
    ``box:kappa``   ``W = 1`` for ``x <= kappa`` (the paper's nearest-neighbour graphon),
    ``0 < kappa <= 1/2``;
    ``exp:ell``     ``W = exp(-x/ell)``, ``ell > 0``;
    ``cos:A``       ``W = 1 + A cos(2 pi x)`` (Abrams-Strogatz), ``|A| <= 1``;
    ``power:alpha`` ``W = x^(-alpha)``, ``alpha < 1`` (integrable; singular at 0 for
    ``alpha > 0``).
Expressions
    any expression in ``x`` of :func:`twistkit.expressions.parse_expr` (``abs exp cos sin min max``
    ..., no ``eval``), e.g. ``exp(-x/0.2)`` or ``1 + 0.8*cos(2*pi*x)``; it must be finite
    on ``[0, 1/2]``.
Samples (:func:`read_kernel_file`)
    values ``W(x_i)`` at ``x_i = i/(2(m-1))``, ``i = 0..m-1`` (one column), or two columns
    ``x W`` with ``0 = x_0 < ... < x_{m-1} = 1/2``; the kernel is their piecewise-linear
    interpolant.

Validation (:class:`~twistkit.errors.ParameterError` naming ``kernel``, or ``kernel_file``
for samples): negative somewhere, not finite, identically zero, or too strong (its mean
coupling ``int W``, or ``(1/n) sum_d w(d)`` of a network, not finite or above
:data:`~twistkit.graphs.couplings.MAX_COUPLING`: sums and products of such values overflow,
and the phases would turn faster than double precision resolves); an expression with
another variable.  Checked on a grid of 4097 points when the kernel is made, and on the
values each computation uses: the node weights ``W(d/n)`` of a network
(:meth:`CouplingKernel.weights`) and every quadrature node of the Fourier coefficients (the
continuum limit and the theory), so a kernel that is negative only between the grid points
is refused wherever it would enter a result.

Fourier coefficients
--------------------
``W_hat(m) = int_{-1/2}^{1/2} W(|x|) cos(2 pi m x) dx = 2 int_0^{1/2} W(x) cos(2 pi m x) dx``
(the convolution's multipliers; ``box`` gives ``S(m) = sin(2 pi m kappa)/(pi m)`` of
:mod:`twistkit.theory.spectrum`).  Analytic for ``box``, ``exp``
(``2 a (1 - (-1)^m e^(-a/2)) / (a^2 + 4 pi^2 m^2)``, ``a = 1/ell``) and ``cos``
(``W_hat(0) = 1``, ``W_hat(+-1) = A/2``, else 0).  Otherwise by composite Gauss-Legendre
quadrature on ``[0, 1/2]``: ``P = max(32, K/2)`` equal panels for modes ``|m| <= K`` (at most
one wavelength per panel), split at the sample knots, 16 points per panel; for ``power`` the
first panel ``[0, h]`` is mapped by ``x = h t^(1/(1 - alpha))``, which removes the
singularity, and graded geometrically towards ``t = 0`` (12 equal t-panels on
``[0.1, 1]``).  The stated error (:attr:`CouplingKernel.fourier_error`) is the largest
difference from the same panels with 10 points; for smooth ``W`` (presets, samples, smooth
expressions) both are at rounding level, a kink or jump of an expression inside a panel shows
up in it.

Finite n
--------
The ``n``-node network is the weighted circulant graph ``w_kj = W(d_kj / n)``,
``d_kj = min(|j - k|, n - |j - k|)``, self-loop ``w_kk = W(0)`` included as in the paper's
graphs (:func:`kernel_graph`; the box gives the paper's ring itself).  A singular ``W(0)``
(power law) is replaced by the cell average ``n int_{|x| < 1/(2n)} W = (2n)^alpha/(1 - alpha)``.
The self-loop only adds the constant ``w_kk sin(sigma)/n`` to every node, i.e. it shifts the
rotation speed ``Omega_D^n`` of the target and nothing else (it drops out of the Jacobian).
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.expressions import parse_expr
from twistkit.graphs.couplings import MAX_COUPLING, CirculantCoupling, Coupling
from twistkit.graphs.factory import make_graph
from twistkit.inputs import read_input_file


def box_multiplier(m: Any, kappa: float) -> Any:
    """Box-kernel multiplier ``S(m) = sin(2 pi m kappa)/(pi m)``, ``S(0) = 2 kappa``.

    ``S(m) = int_{-kappa}^{kappa} exp(2 pi i m s) ds``: the Fourier coefficient of the paper's
    box kernel (section 1.3), the one implementation behind the CL's multipliers
    (:func:`twistkit.models.continuum.box_kernel_multipliers`) and the spectrum
    (:func:`twistkit.theory.spectrum.chi1`).  Vectorised over ``m``.

    Examples
    --------
    >>> box_multiplier(0, 0.25), round(box_multiplier(1, 0.25), 12)
    (0.5, 0.318309886184)
    """
    if np.ndim(m) == 0:
        # a scalar (the spectrum asks for one at a time, tens of thousands of times per
        # figure): the same operations on a float, without the arrays' overhead (same bits)
        x = float(m)
        return float(2.0 * kappa) if x == 0 else float(np.sin(2 * np.pi * x * kappa)
                                                       / (np.pi * x))
    m = np.asarray(m, dtype=float)
    safe = np.where(m == 0, 1.0, m)
    out = np.where(m == 0, 2.0 * kappa, np.sin(2 * np.pi * safe * kappa) / (np.pi * safe))
    return out if out.ndim else float(out)

__all__ = [
    "CouplingKernel",
    "KERNEL_PRESETS",
    "parse_kernel",
    "read_kernel_file",
    "kernel_from_args",
    "kernel_graph",
]

#: Preset names and the allowed range of their parameter.
KERNEL_PRESETS = {
    "box": "0 < kappa <= 1/2",
    "exp": "ell > 0",
    "cos": "-1 <= A <= 1",
    "power": "alpha < 1",
}
_CHECK_POINTS = 4097
_GAUSS = 16
_GAUSS_CHECK = 10


def _gl(g: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(g)
    return (x + 1) / 2, w / 2


class CouplingKernel:
    """A translation-invariant coupling kernel ``W(x)``, ``x`` the circular distance.

    Build one with :func:`parse_kernel` (presets and expressions) or :func:`read_kernel_file`.

    Parameters
    ----------
    kind : {"box", "exp", "cos", "power", "expr", "samples"}
    value : float or None
        Preset parameter (``kappa``, ``ell``, ``A`` or ``alpha``).
    text : str
        The spec as given (stored in outputs).
    func : callable, optional
        ``W`` on arrays of ``x in [0, 1/2]`` (expressions, samples).
    knots : ndarray, optional
        Sample positions (panel breakpoints of the quadrature).
    sha256 : str, optional
        SHA-256 of the file the samples were read from (:func:`read_kernel_file`).
    name : str, optional
        The parameter its faults name (default ``kernel``; ``kernel_file`` for samples).

    Examples
    --------
    >>> k = parse_kernel("exp:0.2")
    >>> round(float(k.fourier(0)), 12) == round(0.4 * (1 - math.exp(-2.5)), 12)
    True
    """

    def __init__(self, kind: str, value: float | None, text: str, func: Any = None,
                 knots: np.ndarray | None = None, sha256: str | None = None,
                 name: str | None = None):
        self.kind = kind
        #: The parameter a fault of the kernel names (the option that gave it).
        self.name = name or ("kernel_file" if kind == "samples" else "kernel")
        #: SHA-256 of the sample file (``None`` for presets and expressions).
        self.sha256 = sha256
        #: The preset's parameter (nan for expressions and sample files).
        self.value: float = math.nan if value is None else float(value)
        self.text = text
        self._func = func
        self.knots = knots
        self._table = np.zeros(0)
        self._err = 0.0
        self._validate()

    # ------------------------------------------------------------------ values
    @property
    def is_box(self) -> bool:
        return self.kind == "box"

    @property
    def singular(self) -> bool:
        """``W(0) = inf`` (power law with ``alpha > 0``)."""
        return self.kind == "power" and self.value > 0

    def __call__(self, x: Any) -> np.ndarray:
        """``W(x)`` for circular distances ``x`` (any real ``x`` is reduced to ``[0, 1/2]``)."""
        x = np.asarray(x, dtype=float)
        x = np.abs(x - np.round(x))
        if self.kind == "box":
            return np.where(x <= self.value, 1.0, 0.0)
        if self.kind == "exp":
            return np.exp(-x / self.value)
        if self.kind == "cos":
            return 1.0 + self.value * np.cos(2 * np.pi * x)
        if self.kind == "power":
            with np.errstate(divide="ignore"):
                return np.where(x > 0, np.abs(x) ** (-self.value), np.inf if self.value > 0
                                else (1.0 if self.value == 0 else 0.0))
        return np.asarray(self._func(x), dtype=float)

    def _validate(self) -> None:
        x = np.linspace(0.0, 0.5, _CHECK_POINTS)
        if self.singular:
            x = x[1:]
        with np.errstate(over="ignore", invalid="ignore"):
            vals = self(x)
        self._check_values(vals, x)
        with np.errstate(over="ignore", invalid="ignore"):
            mean = 2.0 * float(np.sum((vals[1:] + vals[:-1]) * np.diff(x)) / 2.0)
        self._check_strength(mean, "int W on the check grid")

    def _check_values(self, vals: np.ndarray, x: np.ndarray | None = None,
                      where: str = "", require_positive: bool = True) -> None:
        """Refuse values ``W(x)`` that are not finite, negative or (``require_positive``) all
        zero; ``where`` says which points ``x`` are."""
        allowed = "a kernel W(x) >= 0, finite and not identically zero on [0, 1/2]"
        vals = np.asarray(vals, dtype=float)

        def detail(head: str, i: int) -> str:
            parts = [head]
            if x is not None:
                parts.append(f"at x = {float(x[i]):.6g}")
            if where:
                parts.append(where)
            return ", ".join(parts)

        bad = ~np.isfinite(vals)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise ParameterError(self.name, self.text, allowed,
                                 f"not finite ({detail(f'W = {vals[i]}', i)})")
        if vals.size and vals.min() < 0:
            i = int(np.argmin(vals))
            raise ParameterError(self.name, self.text, allowed,
                                 f"negative somewhere ({detail(f'min {vals[i]:.3g}', i)})")
        if require_positive and not np.any(vals > 0):
            raise ParameterError(self.name, self.text, allowed,
                                 "identically zero" + (f" ({where})" if where else ""))

    def _check_strength(self, mean: float, what: str) -> None:
        """Refuse a mean coupling (``what``) that is not finite or above
        :data:`~twistkit.graphs.couplings.MAX_COUPLING`."""
        if mean <= MAX_COUPLING:
            return
        shown = "overflows" if not math.isfinite(mean) else f"= {mean:.3g}"
        raise ParameterError(self.name, self.text, f"a kernel of mean coupling at most "
                             f"{MAX_COUPLING:.0e}", f"too strong ({what} {shown}: the phases "
                             "would turn faster than double precision resolves)")

    # ------------------------------------------------------------------ Fourier
    def fourier(self, m: Any) -> Any:
        """``W_hat(m) = int W(|x|) cos(2 pi m x) dx`` over the circle, vectorised over ``m``.

        Analytic for the box, exp and cos presets; a cached quadrature table otherwise (its
        error bound is :attr:`fourier_error`).
        """
        m = np.asarray(m)
        if self.kind == "box":
            return box_multiplier(m, self.value)
        mf = m.astype(float)
        if self.kind == "exp":
            a = 1.0 / self.value
            sign = np.where(np.rint(mf) % 2 == 0, 1.0, -1.0)
            out = 2 * a * (1 - sign * math.exp(-a / 2)) / (a * a + 4 * math.pi**2 * mf * mf)
        elif self.kind == "cos":
            am = np.abs(np.rint(mf))
            out = np.where(am == 0, 1.0, np.where(am == 1, self.value / 2, 0.0))
        else:
            k = np.abs(np.rint(mf)).astype(np.int64)
            kmax = int(k.max(initial=0))
            if kmax >= self._table.size:
                self._extend(kmax + 1)
            out = self._table[k]
        return out if np.ndim(out) else float(out)

    @property
    def fourier_error(self) -> float:
        """Error estimate of the quadrature table (``0.0`` for analytic presets)."""
        return float(self._err)

    def _nodes(self, size: int, g: int) -> tuple[np.ndarray, np.ndarray]:
        """Quadrature nodes and weights on ``[0, 1/2]`` resolving modes ``|m| < size``."""
        panels = max(32, int(math.ceil(size / 2)))
        edges = np.linspace(0.0, 0.5, panels + 1)
        if self.knots is not None:
            edges = np.union1d(edges, self.knots)
        s, w = _gl(g)
        lo, hi = edges[:-1], edges[1:]
        if self.kind == "power":
            lo, hi = lo[1:], hi[1:]
        x = (lo[:, None] + (hi - lo)[:, None] * s[None, :]).ravel()
        wt = ((hi - lo)[:, None] * w[None, :]).ravel()
        with np.errstate(over="ignore", invalid="ignore"):
            fx = self(x)
        if self.kind == "power":
            # int_0^h x^-alpha f(x) dx = (h^s / s) int_0^1 f(h t^(1/s)) dt, s = 1 - alpha;
            # t-panels graded geometrically towards 0 (f(h t^(1/s)) is bounded).
            h = edges[1]
            sexp = 1.0 - self.value
            tb = np.concatenate([[0.0], 0.1 * 0.25 ** np.arange(40, 0, -1),
                                 np.linspace(0.1, 1.0, 13)])
            tl, th = tb[:-1], tb[1:]
            t = (tl[:, None] + (th - tl)[:, None] * s[None, :]).ravel()
            tw = ((th - tl)[:, None] * w[None, :]).ravel()
            x0 = h * t ** (1.0 / sexp)
            x = np.concatenate([x0, x])
            wt = np.concatenate([tw * h**sexp / sexp, wt * fx])
            return x, wt
        self._check_values(fx, x, "a quadrature node of the Fourier coefficients",
                           require_positive=False)
        with np.errstate(over="ignore", invalid="ignore"):
            wf = wt * fx
            mean = 2.0 * float(np.sum(wf))
        self._check_strength(mean, "int W on the quadrature nodes")
        return x, wf

    def _quad_table(self, lo: int, size: int, g: int) -> np.ndarray:
        """``W_hat(m)`` for ``lo <= m < size`` on the panels resolving ``size`` modes."""
        x, wf = self._nodes(size, g)
        out = np.empty(size - lo)
        step = max(1, int(2_000_000 // max(1, x.size)))
        for m0 in range(lo, size, step):
            m = np.arange(m0, min(size, m0 + step))
            out[m0 - lo : m0 - lo + m.size] = 2 * (
                np.cos(2 * np.pi * m[:, None] * x[None, :]) @ wf)
        return out

    def _extend(self, need: int) -> None:
        """Grow the table in blocks ``[2^(b-1), 2^b)`` (first block ``[0, 64)``), each on its
        own panels, so that ``W_hat(m)`` does not depend on which modes were asked first."""
        while self._table.size < need:
            lo = self._table.size
            size = max(64, 2 * lo)
            fine = self._quad_table(lo, size, _GAUSS)
            coarse = self._quad_table(lo, size, _GAUSS_CHECK)
            self._table = np.concatenate([self._table, fine])
            self._err = max(self._err, float(np.max(np.abs(fine - coarse))))

    def multipliers(self, modes: int) -> np.ndarray:
        """Fourier multipliers ``W_hat(k)`` in FFT order for ``modes`` collocation points.

        The box gives :func:`twistkit.models.continuum.box_kernel_multipliers` (bit for bit).
        """
        if self.kind == "box":
            return np.asarray(box_multiplier(np.fft.fftfreq(modes, d=1.0 / modes), self.value))
        k = np.rint(np.fft.fftfreq(modes, d=1.0 / modes)).astype(np.int64)
        return np.asarray(self.fourier(k), dtype=float)

    def omega_shift(self, q: int, sigma: float) -> float:
        """``W_hat(q) sin(sigma)``: ``Omega = omega + W_hat(q) sin(sigma)`` (eq. (8)).

        For the box the expression of :attr:`twistkit.params.Params.Omega` (bit for bit).
        """
        if self.kind == "box":
            return math.sin(2 * math.pi * q * self.value) * math.sin(sigma) / (math.pi * q)
        return float(self.fourier(q)) * math.sin(sigma)

    # ------------------------------------------------------------------ tails
    def variation(self) -> float:
        """Total variation of ``W`` on ``(0, 1/2]`` (``inf`` for a singular power law).

        Analytic for presets; for expressions and samples the variation of the values on the
        4097-point check grid plus the knots (exact for samples).
        """
        if self.kind == "box":
            return 1.0 if self.value < 0.5 else 0.0
        if self.kind == "exp":
            return 1.0 - math.exp(-0.5 / self.value)
        if self.kind == "cos":
            return 2.0 * abs(self.value)
        if self.kind == "power":
            return math.inf if self.value > 0 else 0.5 ** (-self.value)
        x = np.linspace(0.0, 0.5, _CHECK_POINTS)
        if self.knots is not None:
            x = np.union1d(x, self.knots)
        return float(np.sum(np.abs(np.diff(self(x)))))

    def tail_bound(self, m: float) -> float:
        """A bound on ``|W_hat(m')|`` for every ``m' >= m > 0``.

        Integration by parts gives ``|W_hat(m)| <= V / (pi m)`` with ``V`` the total
        variation (:meth:`variation`); ``cos`` vanishes for ``m >= 2``.  For ``x^-alpha``,
        ``0 < alpha < 1``, splitting at ``1/m`` gives ``m^(alpha-1) (2/(1-alpha) + 2/pi)``.
        """
        if m <= 0:
            return math.inf
        if self.kind == "cos" and m >= 2:
            return 0.0
        if self.singular:
            a = self.value
            return m ** (a - 1) * (2 / (1 - a) + 2 / math.pi)
        return self.variation() / (math.pi * m) + self.fourier_error

    # ------------------------------------------------------------------ finite n
    def weights(self, n: int) -> np.ndarray:
        """Offset weights ``w(d) = W(min(d, n - d)/n)``, ``d = 0..n-1`` (module docstring).

        The box returns the ring's weights (``floor(n kappa)`` neighbours per side).  These
        are the values a network uses, so they are checked here (finite, ``>= 0``, not all
        zero, mean coupling ``(1/n) sum_d w(d)`` at most
        :data:`~twistkit.graphs.couplings.MAX_COUPLING`): a kernel negative at a node is
        refused even if it is not negative on the check grid.
        """
        n = int(n)
        if self.kind == "box":
            return np.asarray(kernel_graph(self, n).offset_weights(), dtype=float)
        d = np.arange(n)
        x = np.minimum(d, n - d) / n
        w = np.empty(n)
        with np.errstate(over="ignore", invalid="ignore"):
            w[1:] = self(x[1:])
            if self.singular:
                w[0] = (2.0 * n) ** self.value / (1.0 - self.value)
            else:
                w[0] = float(self(0.0))
        self._check_values(w, x, f"one of the node weights W(d/n) of n = {n}")
        with np.errstate(over="ignore", invalid="ignore"):
            mean = float(np.sum(w)) / n
        self._check_strength(mean, f"(1/n) sum_d W(d/n) of n = {n}")
        return w

    def describe(self) -> dict:
        """``kernel`` (the spec), ``family``, ``value`` and, once the quadrature table exists,
        ``fourier_error``."""
        d: dict[str, Any] = {"kernel": self.text, "family": self.kind}
        if not math.isnan(self.value):
            d["value"] = self.value
        if self.sha256 is not None:
            d["sha256"] = self.sha256
        if self._table.size:
            d["fourier_error"] = self.fourier_error
        return d

    def __repr__(self) -> str:
        return f"CouplingKernel({self.text!r})"


def parse_kernel(text: Any) -> CouplingKernel:
    """A kernel from a preset ``name:value`` or an expression in ``x`` (module docstring).

    A :class:`CouplingKernel` is returned unchanged.

    Examples
    --------
    >>> parse_kernel("box:0.4").is_box
    True
    >>> float(parse_kernel("1 + 0.5*cos(2*pi*x)").fourier(1))  # doctest: +ELLIPSIS
    0.25...
    """
    if isinstance(text, CouplingKernel):
        return text
    allowed = ("a preset box:KAPPA, exp:ELL, cos:A, power:ALPHA or an expression in x such "
               "as exp(-x/0.2)")
    if not isinstance(text, str) or not text.strip():
        raise ParameterError("kernel", text, allowed, "not a kernel")
    t = text.strip()
    if t.startswith("file:"):  # the description of a sampled kernel (read_kernel_file)
        return read_kernel_file(t[len("file:"):], name="kernel")
    if ":" in t:
        name, _, val = t.partition(":")
        name = name.strip().lower()
        if name not in KERNEL_PRESETS:
            raise ParameterError("kernel", text, allowed, "an unknown preset")
        v = parse_expr(val, f"kernel {name}")
        ok = {
            "box": 0 < v <= 0.5,
            "exp": v > 0,
            "cos": -1 <= v <= 1,
            "power": v < 1,
        }[name]
        if not ok:
            raise ParameterError("kernel", text, f"{name}: {KERNEL_PRESETS[name]}")
        return CouplingKernel(name, float(v), t)

    def func(x: np.ndarray) -> np.ndarray:
        return parse_expr(t, "kernel", variables={"x": x})

    func(np.linspace(0.0, 0.5, 5))  # syntax and variables are checked here
    return CouplingKernel("expr", None, t, func)


def read_kernel_file(path: Any, name: str = "kernel_file") -> CouplingKernel:
    """A sampled kernel from a text file (module docstring), its piecewise-linear interpolant.

    ``#`` starts a comment; one column ``W(x_i)`` on the equispaced grid of ``[0, 1/2]``,
    or two columns ``x W``.  At least two samples.  The file is read once by
    :func:`twistkit.inputs.read_input_file`; the kernel records the SHA-256 of its bytes
    (:attr:`CouplingKernel.sha256`, in :meth:`~CouplingKernel.describe`).  ``name``: the
    parameter every fault names (``kernel`` for ``--kernel file:PATH``).
    """
    import io

    allowed = "a text file of samples W(x_i) (one column) or 'x W' rows on [0, 1/2]"
    f = read_input_file(path, name, allowed=allowed)
    text = f.text(allowed)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # an empty file: refused below
            data = np.loadtxt(io.StringIO(text), comments="#", ndmin=2, dtype=float)
    except ValueError as err:
        raise ParameterError(name, str(path), allowed,
                             f"not readable ({type(err).__name__})") from None
    if data.size == 0:
        raise ParameterError(name, str(path), allowed, "empty")
    if data.shape[1] == 1:
        w = data[:, 0]
        x = np.linspace(0.0, 0.5, w.size)
    elif data.shape[1] == 2:
        x, w = data[:, 0], data[:, 1]
    else:
        raise ParameterError(name, str(path), allowed, "not one or two columns")
    if w.size < 2:
        raise ParameterError(name, str(path), allowed, "fewer than two samples")
    if (not np.all(np.isfinite(x)) or abs(x[0]) > 1e-12 or abs(x[-1] - 0.5) > 1e-12
            or np.any(np.diff(x) <= 0)):
        raise ParameterError(name, str(path), "increasing x from 0 to 1/2",
                             "bad sample positions")
    x = x.copy()
    x[0], x[-1] = 0.0, 0.5
    wv = w.copy()

    def func(xx: np.ndarray) -> np.ndarray:
        return np.interp(xx, x, wv)

    p = Path(path)
    return CouplingKernel("samples", None, f"file:{p}", func, knots=x, sha256=f.sha256,
                          name=name)


def kernel_from_args(kernel: str | None, kernel_file: str | None) -> CouplingKernel | None:
    """The kernel of the ``kernel`` / ``kernel_file`` options (at most one), or ``None``."""
    if kernel is not None and kernel_file is not None:
        raise ParameterError("kernel", kernel, "a kernel or a kernel file, not both",
                             "ambiguous")
    if kernel_file is not None:
        return read_kernel_file(kernel_file)
    if kernel is not None:
        return parse_kernel(kernel)
    return None


def kernel_graph(kernel: CouplingKernel | str, n: int) -> Coupling:
    """The ``n``-node network of a kernel: the weighted circulant graph ``w_kj = W(d/n)``.

    The box returns :func:`twistkit.graphs.make_graph` ``("ring", n, kappa)`` (the paper's
    graph, complete at ``kappa = 1/2``); other kernels a
    :class:`~twistkit.graphs.CirculantCoupling` applied by FFT.
    """
    kernel = parse_kernel(kernel)
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 3:
        raise ParameterError("n", n, "an integer n >= 3")
    if kernel.is_box:
        return make_graph("ring", int(n), kernel.value)
    return CirculantCoupling(kernel.weights(int(n)), kind="kernel", info=kernel.describe())
