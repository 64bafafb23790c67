"""Validated options of the convergence studies, their initial profile, and the critical gain.

:class:`ConvergenceOptions` holds the numerics of
:func:`twistkit.experiments.convergence.convergence_study` (the paper's graphon) and of
:func:`twistkit.experiments.graphon_convergence.graphon_convergence_study` (a general graphon);
:class:`InitialProfile` is the smooth periodic initial deviation ``g(x)`` that both studies give
the network (at its nodes) and the continuum limit (on its grid); :func:`finite_n_critical_gain`
is the finite-``n`` critical ``b1`` that both report per size.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.expressions import parse_expr
from twistkit.graphs import check_sparsity
from twistkit.params import Params, RunSettings
from twistkit.theory.spectrum import graph_critical_b1

__all__ = [
    "ConvergenceOptions",
    "InitialProfile",
    "default_profile",
    "check_sizes",
    "check_ns",
    "check_initial",
    "check_options",
    "finite_n_critical_gain",
]


def default_profile(x: np.ndarray) -> np.ndarray:
    """The default smooth periodic initial deviation ``0.8 sin(2 pi x) + 0.5 cos(4 pi x + 1)``.

    Examples
    --------
    >>> float(default_profile(0.0)) == 0.5 * float(np.cos(1.0))
    True
    """
    x = np.asarray(x, dtype=float)
    return 0.8 * np.sin(2 * np.pi * x) + 0.5 * np.cos(4 * np.pi * x + 1.0)


#: Most Gauss-Legendre points per cell (:class:`ConvergenceOptions`): the rule with k points
#: is exact to degree 2k - 1, and its error on a cell of width 1/n is O(n^(-2k)); far fewer
#: already reach rounding (the tests compare 4 and 8), and NumPy's ``leggauss(k)`` solves a
#: k x k eigenproblem.
MAX_QUAD_POINTS = 64


def _int(name: str, value: Any, low: int, allowed: str | None = None) -> int:
    allowed = allowed or f"an integer {name} >= {low}"
    if isinstance(value, bool) or isinstance(value, str):
        raise ParameterError(name, value, allowed, "not an integer")
    try:
        iv = int(value)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(name, value, allowed, "not an integer") from None
    if iv != value:
        raise ParameterError(name, value, allowed, "not an integer")
    if iv < low:
        raise ParameterError(name, value, allowed)
    return iv


def check_sizes(ns: Any, q: int | None = None) -> tuple[int, ...]:
    """Validate a list of network sizes: integers ``n >= 3``, at least two distinct; sorted.

    With the twist ``q`` also ``n > 2 q`` (a twisted state needs it); the options do not know
    ``q``, the studies check it (:func:`check_ns`).

    Examples
    --------
    >>> check_sizes([256, 64, 128])
    (64, 128, 256)
    """
    if isinstance(ns, str | bytes) or not isinstance(ns, Sequence | np.ndarray):
        raise ParameterError("n", ns, "a list of at least two distinct integers n >= 3",
                             "not a list of sizes")
    allowed = "integers n >= 3" if q is None else f"integers n > 2 q (q = {q}), n >= 3"
    low = 3 if q is None else max(3, 2 * q + 1)
    out = []
    for v in ns:
        if isinstance(v, bool):
            raise ParameterError("n", v, allowed)
        try:
            iv = int(v)
        except (TypeError, ValueError, OverflowError):
            raise ParameterError("n", v, "a list of " + allowed, "not an integer") from None
        if iv != v or iv < low:
            raise ParameterError("n", v, allowed)
        out.append(iv)
    if len(out) < 2 or len(set(out)) != len(out):
        raise ParameterError("n", list(ns), "at least two distinct sizes")
    return tuple(sorted(out))


def check_ns(ns: Any, q: int) -> list[int]:
    """:func:`check_sizes` with ``n > 2 q``, as a sorted list.

    Examples
    --------
    >>> check_ns((16, 8), 2)
    [8, 16]
    """
    return list(check_sizes(ns, q))


@dataclass(frozen=True)
class InitialProfile:
    """The smooth periodic initial deviation ``g(x)`` of a convergence study.

    The network starts at ``u_k(0) = 2 pi q k/n + g(x_k)`` (``x_k = k/n``) and the continuum
    limit at ``u(0, x) = 2 pi q x + g(x)`` on its own grid, so ``g`` is a function of
    ``x in [0, 1)``, not an array of samples: each size needs its own points.  The name is
    recorded in the result (``ConvergenceResult.initial``) for provenance.

    Parameters
    ----------
    func : callable
        ``g(x)``: maps an array of positions in ``[0, 1)`` to finite values of the same shape;
        it should be smooth and 1-periodic (the rate measured is that of the network, not of
        a kink in ``g``).  Default :func:`default_profile`.
    name : str
        A short description of ``g`` (an expression, or a name), non-empty.

    Examples
    --------
    >>> import numpy as np
    >>> g = InitialProfile.from_expr("0.3*sin(2*pi*x)")
    >>> g.name, bool(np.allclose(g(np.array([0.25])), 0.3))
    ('0.3*sin(2*pi*x)', True)
    >>> InitialProfile().name
    'default: 0.8 sin(2 pi x) + 0.5 cos(4 pi x + 1)'
    """

    func: Callable[[np.ndarray], Any] = default_profile
    name: str = "default: 0.8 sin(2 pi x) + 0.5 cos(4 pi x + 1)"

    def __post_init__(self) -> None:
        if not callable(self.func):
            raise ParameterError("initial", self.func, "a function g(x) of positions in [0, 1)",
                                 "not callable")
        if not isinstance(self.name, str) or not self.name.strip():
            raise ParameterError("initial", self.name, "a non-empty name of the profile",
                                 "no name")

    @classmethod
    def from_expr(cls, text: str) -> InitialProfile:
        """``g(x)`` from an expression in ``x`` (:func:`twistkit.expressions.parse_expr`, no eval).

        Examples
        --------
        >>> float(InitialProfile.from_expr("cos(2*pi*x)")(np.array([0.5]))[0])
        -1.0
        """
        x0 = np.linspace(0.0, 1.0, 5)
        parse_expr(text, "initial", variables={"x": x0})  # validate once, at construction
        return cls(lambda x: parse_expr(text, "initial", variables={"x": x}), str(text))

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """``g(x)`` as a float array of the shape of ``x`` (``ParameterError`` otherwise)."""
        x = np.asarray(x, dtype=float)
        v = np.asarray(self.func(x), dtype=float)
        if v.shape != x.shape:
            if v.ndim == 0:
                v = np.full(x.shape, float(v))
            else:
                raise ParameterError("initial", self.name, f"a profile of shape {x.shape}",
                                     f"returned shape {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ParameterError("initial", self.name, "a finite profile g(x)", "not finite")
        return v

    def describe(self) -> dict[str, str]:
        """The profile's name and function, for provenance."""
        func = getattr(self.func, "__qualname__", type(self.func).__name__)
        module = getattr(self.func, "__module__", None)
        return {"name": self.name, "function": f"{module}.{func}" if module else func}


def check_initial(initial: Any) -> InitialProfile:
    """``None`` -> the default profile; anything but an :class:`InitialProfile` is refused.

    Examples
    --------
    >>> check_initial(None) == InitialProfile()
    True
    """
    if initial is None:
        return InitialProfile()
    if not isinstance(initial, InitialProfile):
        raise ParameterError("initial", initial, "an InitialProfile (wrap a function g(x) as "
                             "InitialProfile(g, name)) or None", "not an InitialProfile")
    return initial


@dataclass(frozen=True)
class ConvergenceOptions:
    """Numerics of a convergence study (validated on construction).

    One class for both studies; :func:`~twistkit.experiments.convergence.convergence_study`
    (paper's graphon, Fourier CL) uses every field,
    :func:`~twistkit.experiments.graphon_convergence.graphon_convergence_study` (Nystrom CL)
    ignores ``quad_points`` and ``max_modes`` and reads ``modes`` differently (below).

    Parameters
    ----------
    ns : sequence of int, optional
        Network sizes, at least two distinct integers ``>= 3`` (stored sorted); the studies
        also need ``n > 2 q``.  Default ``None``: each study's own default
        (``DEFAULT_NS = 128 .. 16384`` for the paper's graphon, ``64 .. 512`` for a graphon).
    t_end : float
        ``T`` of the maximum over ``[0, T]``, ``> 0``.
    seeds : int
        Random graphs per size, ``>= 1`` (seeds ``graph_seed .. graph_seed + seeds - 1``);
        the studies use 1 on deterministic graphs.
    graph_seed : int
        First graph seed, ``>= 0`` (used when the graph is given by name).
    sparsity : float, optional
        ``gamma`` of ``alpha_n = n^-gamma`` for ``sparse-random`` graphs,
        ``0 < gamma < 1/2`` (used when the graph is given by name).
    modes : int, optional
        Paper's graphon: initial CL resolution ``M`` (default 256, ``>= 8``), doubled until
        the CL's own error is small (up to ``max_modes``).  Graphon: the number of Nystrom
        nodes (default: the smallest multiple of ``lcm(ns)`` that is ``>= max(512, 4 max(ns))``;
        it must be an even multiple of ``lcm(ns)``, at most 16384).
    save_every : float, optional
        Output interval over which the maximum in ``t`` is taken (default ``t_end / 40``).
    rtol, atol : float
        Integrator tolerances, ``0 < tol < 1``.
    method : str
        Integrator name (default SciPy's ``"DOP853"``, the reference).
    quad_points : int
        Gauss-Legendre points per cell of the step-function ``L2`` distance,
        ``1 .. MAX_QUAD_POINTS`` (paper's graphon only).
    max_modes : int
        Largest CL resolution of the doubling, ``>= 8`` (paper's graphon only).
    critical : bool
        Also compute the finite-``n`` critical ``b1`` per size (:func:`finite_n_critical_gain`).
    max_dense_n : int
        Largest non-circulant network whose critical gain is computed (dense Jacobian),
        ``>= 1``.

    Raises
    ------
    ParameterError
        If a value is malformed or out of range (one line naming the field).

    Examples
    --------
    >>> o = ConvergenceOptions(ns=[256, 64, 128], t_end=5)
    >>> o.ns, o.settings().save_every, o.settings().method
    ((64, 128, 256), 0.125, 'DOP853')
    >>> ConvergenceOptions(ns=[64])
    Traceback (most recent call last):
    ...
    twistkit.errors.ParameterError: n = [64] is out of range; allowed: at least two distinct sizes
    """

    ns: Sequence[int] | None = None
    t_end: float = 20.0
    seeds: int = 1
    graph_seed: int = 0
    sparsity: float | None = None
    modes: int | None = None
    save_every: float | None = None
    rtol: float = 1e-10
    atol: float = 1e-12
    method: str = "DOP853"
    quad_points: int = 4
    max_modes: int = 4096
    critical: bool = True
    max_dense_n: int = 1024
    _settings: RunSettings = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.ns is not None:
            object.__setattr__(self, "ns", check_sizes(self.ns))
        object.__setattr__(self, "seeds", _int("seeds", self.seeds, 1))
        object.__setattr__(self, "graph_seed", _int("graph_seed", self.graph_seed, 0))
        if self.sparsity is not None:
            object.__setattr__(self, "sparsity", check_sparsity(self.sparsity))
        if self.modes is not None:
            object.__setattr__(self, "modes", _int("modes", self.modes, 8))
        qp = _int("quad_points", self.quad_points, 1)
        if qp > MAX_QUAD_POINTS:  # leggauss(k) solves a k x k eigenproblem: 1e9 ran away
            raise ParameterError("quad_points", qp, f"1 <= quad_points <= {MAX_QUAD_POINTS}",
                                 "too large: more points do not change the double-precision "
                                 "integral")
        object.__setattr__(self, "quad_points", qp)
        object.__setattr__(self, "max_modes", _int("max_modes", self.max_modes, 8))
        object.__setattr__(self, "max_dense_n", _int("max_dense_n", self.max_dense_n, 1))
        if not isinstance(self.critical, bool | np.bool_):
            raise ParameterError("critical", self.critical, "True or False", "not a boolean")
        object.__setattr__(self, "critical", bool(self.critical))
        # the integrator part: RunSettings' own checks (t_end, save_every, rtol, atol, method)
        t_end: Any = self.t_end
        if isinstance(t_end, numbers.Real) and not isinstance(t_end, bool):
            t_end = float(t_end)
        else:
            t_end = parse_expr(t_end, "t_end")
        settings = RunSettings(
            t_end=t_end, save_every=self.save_every if self.save_every is not None
            else t_end / 40, rtol=self.rtol, atol=self.atol, method=self.method,
        )
        object.__setattr__(self, "t_end", settings.t_end)
        if self.save_every is not None:
            object.__setattr__(self, "save_every", settings.save_every)
        object.__setattr__(self, "rtol", settings.rtol)
        object.__setattr__(self, "atol", settings.atol)
        object.__setattr__(self, "method", settings.method)
        object.__setattr__(self, "_settings", settings)

    def settings(self) -> RunSettings:
        """The integrator settings of every run (``save_every`` resolved to ``t_end / 40``).

        Examples
        --------
        >>> ConvergenceOptions(t_end=2).settings().t_eval()[:3].tolist()
        [0.0, 0.05, 0.1]
        """
        return self._settings

    def sizes(self, default: Sequence[int], params: Params) -> list[int]:
        """``ns`` (or ``default``) checked against the twist: ``n > 2 q``.

        Examples
        --------
        >>> import twistkit as tk
        >>> ConvergenceOptions().sizes((8, 16), tk.Params(q=1))
        [8, 16]
        """
        return check_ns(self.ns if self.ns is not None else tuple(default), params.q)

    def replace(self, **changes: Any) -> ConvergenceOptions:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The fields as a JSON-serialisable dict."""
        d = {f.name: getattr(self, f.name) for f in fields(self) if f.init}
        d["ns"] = None if self.ns is None else list(self.ns)
        return d


def check_options(options: Any) -> ConvergenceOptions:
    """``None`` -> the default :class:`ConvergenceOptions`; anything else must be one.

    Examples
    --------
    >>> check_options(None).t_end
    20.0
    """
    if options is None:
        return ConvergenceOptions()
    if not isinstance(options, ConvergenceOptions):
        raise ParameterError("options", options, "a ConvergenceOptions or None",
                             "not a ConvergenceOptions")
    return options


def finite_n_critical_gain(
    coupling: Any, params: Params, options: ConvergenceOptions
) -> tuple[float | None, int | None]:
    """The finite-``n`` critical ``b1`` of the twisted state on one network of a study.

    The value of ``b1`` below which the linearisation of eq. (eqn:dsys) at the target has an
    eigenvalue with positive real part (the neutral mode ``1`` excluded):
    :func:`twistkit.theory.spectrum.graph_critical_b1` (FFT of the circulant eigenvalues of
    eq. (eqn:ls) on circulant graphs, deflated dense Jacobian otherwise, up to
    ``options.max_dense_n`` nodes).  ``(None, None)`` when ``options.critical`` is off or the
    network is too large for the dense route.  Both studies call it on the first graph of
    each size.

    Parameters
    ----------
    coupling : Coupling
        The network's coupling operator.
    params : Params
        ``q`` and ``sigma`` are used.
    options : ConvergenceOptions
        ``critical`` and ``max_dense_n``.

    Returns
    -------
    (float or None, int or None)
        The critical gain and its mode (the mode is ``None`` on non-circulant graphs).

    Examples
    --------
    >>> import twistkit as tk
    >>> from twistkit.graphs import make_graph
    >>> from twistkit.theory.spectrum import finite_n_critical_b1
    >>> p = tk.Params(q=1, kappa=0.4, sigma=0.5)
    >>> b, mode = finite_n_critical_gain(make_graph("ring", 48, 0.4), p, ConvergenceOptions())
    >>> (b, mode) == finite_n_critical_b1(48, 1, 0.4, 0.5)
    True
    >>> finite_n_critical_gain(make_graph("ring", 48, 0.4), p, ConvergenceOptions(critical=False))
    (None, None)
    """
    if not options.critical:
        return None, None
    return graph_critical_b1(coupling, params.q, params.sigma, max_dense_n=options.max_dense_n)
