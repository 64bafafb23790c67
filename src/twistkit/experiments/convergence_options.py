"""Validated options of the convergence studies, their initial profile, and the critical gain.

:class:`ConvergenceOptions` holds the numerics (four groups: :class:`StudyNetworks`,
:class:`StudyRuns`, :class:`ContinuumResolution`, :class:`CriticalGain`) of
:func:`twistkit.experiments.convergence.convergence_study` (the paper's graphon) and of
:func:`twistkit.experiments.graphon_convergence.graphon_convergence_study` (a general graphon);
:class:`InitialProfile` is the smooth periodic initial deviation ``g(x)`` that both studies give
the network (at its nodes) and the continuum limit (on its grid); :func:`finite_n_critical_gain`
is the finite-``n`` critical ``b1`` that both report per size.
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.expressions import parse_expr
from twistkit.graphs import check_sparsity
from twistkit.models.initial import InitialCondition, InitialProfile, default_profile
from twistkit.params import Params, RunSettings
from twistkit.theory.spectrum import graph_critical_b1

__all__ = [
    "RANDOM_NETWORKS",
    "ConvergenceOptions",
    "StudyNetworks",
    "StudyRuns",
    "ContinuumResolution",
    "CriticalGain",
    "OPTION_GROUPS",
    "InitialProfile",
    "default_profile",
    "check_sizes",
    "check_ns",
    "check_initial",
    "check_options",
    "finite_n_critical_gain",
]

#: The random networks of the studies: each size is averaged over ``StudyNetworks.seeds``
#: graphs.
RANDOM_NETWORKS = ("w-random", "sparse-random")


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


def check_initial(initial: Any) -> InitialProfile:
    """``None`` -> the default profile; anything but an :class:`InitialProfile` is refused.

    Examples
    --------
    >>> check_initial(None) == InitialProfile()
    True
    """
    if initial is None:
        return InitialProfile()
    if isinstance(initial, InitialCondition):
        return initial.profile  # profile:EXPR; any other kind is refused naming init
    if not isinstance(initial, InitialProfile):
        raise ParameterError("initial", initial, "an InitialProfile (wrap a function g(x) as "
                             "InitialProfile(g, name)), a profile:EXPR InitialCondition or "
                             "None", "not an InitialProfile")
    return initial


@dataclass(frozen=True)
class StudyNetworks:
    """The networks of a convergence study: their sizes and random graphs.

    Parameters
    ----------
    ns : sequence of int, optional
        Network sizes, at least two distinct integers ``>= 3`` (stored sorted); the studies
        also need ``n > 2 q``.  Default ``None``: each study's own default
        (``DEFAULT_NS = 128 .. 16384`` for the paper's graphon, ``64 .. 512`` for a graphon).
    seeds : int
        Random graphs per size, ``>= 1`` (seeds ``graph_seed .. graph_seed + seeds - 1``);
        the studies use 1 on deterministic graphs.
    graph_seed : int
        First graph seed, ``>= 0`` (used when the graph is given by name).
    sparsity : float, optional
        ``gamma`` of ``alpha_n = n^-gamma`` for ``sparse-random`` graphs,
        ``0 < gamma < 1/2`` (used when the graph is given by name).

    Examples
    --------
    >>> StudyNetworks(ns=[256, 64, 128], seeds=2).ns
    (64, 128, 256)
    """

    ns: Sequence[int] | None = None
    seeds: int = 1
    graph_seed: int = 0
    sparsity: float | None = None

    def __post_init__(self) -> None:
        if self.ns is not None:
            object.__setattr__(self, "ns", check_sizes(self.ns))
        object.__setattr__(self, "seeds", _int("seeds", self.seeds, 1))
        object.__setattr__(self, "graph_seed", _int("graph_seed", self.graph_seed, 0))
        if self.sparsity is not None:
            object.__setattr__(self, "sparsity", check_sparsity(self.sparsity))

    def seeds_for(self, network: str) -> int:
        """Graphs per size of a study on ``network`` graphs: ``seeds`` on the random ones
        (``w-random``, ``sparse-random``), one on the others.

        Examples
        --------
        >>> StudyNetworks(seeds=3).seeds_for("w-random"), StudyNetworks(seeds=3).seeds_for("ring")
        (3, 1)
        """
        return self.seeds if network in RANDOM_NETWORKS else 1

    def runs_for(self, network: str) -> int:
        """Network runs of a study on ``network`` graphs over ``ns`` (one per size and graph,
        the network part of what its progress counts); ``ns`` must be given.

        Examples
        --------
        >>> StudyNetworks(ns=[64, 128], seeds=3).runs_for("sparse-random")
        6
        """
        if self.ns is None:
            raise ParameterError("ns", None, "the sizes of the study", "missing")
        return len(self.ns) * self.seeds_for(network)


@dataclass(frozen=True)
class StudyRuns:
    """The integration of every run of a convergence study (network and CL alike).

    Parameters
    ----------
    t_end : float
        ``T`` of the maximum over ``[0, T]``, ``> 0``.
    save_every : float, optional
        Output interval over which the maximum in ``t`` is taken (default ``t_end / 40``).
    rtol, atol : float
        Integrator tolerances, ``0 < tol < 1``.
    method : str
        Integrator name (default SciPy's ``"DOP853"``, the reference).

    Examples
    --------
    >>> StudyRuns(t_end=2).settings().t_eval()[:3].tolist()
    [0.0, 0.05, 0.1]
    """

    t_end: float = 20.0
    save_every: float | None = None
    rtol: float = 1e-10
    atol: float = 1e-12
    method: str = "DOP853"
    _settings: RunSettings = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # RunSettings' own checks (t_end, save_every, rtol, atol, method)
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
        """The integrator settings of every run (``save_every`` resolved to ``t_end / 40``)."""
        return self._settings


@dataclass(frozen=True)
class ContinuumResolution:
    """The continuum limit's resolution and the quadrature of the ``L2`` distance.

    Parameters
    ----------
    modes : int, optional
        Paper's graphon: initial CL resolution ``M`` (default 256, ``>= 8``), doubled until
        the CL's own error is small (up to ``max_modes``).  Graphon: the number of Nystrom
        nodes (default: the smallest multiple of ``lcm(ns)`` that is ``>= max(512, 4 max(ns))``;
        it must be an even multiple of ``lcm(ns)``, at most 16384).
    max_modes : int
        Largest CL resolution of the doubling, ``>= 8`` (paper's graphon only).
    quad_points : int
        Gauss-Legendre points per cell of the step-function ``L2`` distance,
        ``1 .. MAX_QUAD_POINTS`` (paper's graphon only).

    Examples
    --------
    >>> ContinuumResolution(modes=64.0).modes
    64
    """

    modes: int | None = None
    max_modes: int = 4096
    quad_points: int = 4

    def __post_init__(self) -> None:
        if self.modes is not None:
            object.__setattr__(self, "modes", _int("modes", self.modes, 8))
        object.__setattr__(self, "max_modes", _int("max_modes", self.max_modes, 8))
        qp = _int("quad_points", self.quad_points, 1)
        if qp > MAX_QUAD_POINTS:  # leggauss(k) solves a k x k eigenproblem
            raise ParameterError("quad_points", qp, f"1 <= quad_points <= {MAX_QUAD_POINTS}",
                                 "too large: more points do not change the double-precision "
                                 "integral")
        object.__setattr__(self, "quad_points", qp)


@dataclass(frozen=True)
class CriticalGain:
    """Whether and up to which size a study computes the finite-``n`` critical ``b1``.

    Parameters
    ----------
    critical : bool
        Also compute the finite-``n`` critical ``b1`` per size (:func:`finite_n_critical_gain`).
    max_dense_n : int
        Largest non-circulant network whose critical gain is computed (dense Jacobian),
        ``>= 1``.

    Examples
    --------
    >>> CriticalGain(critical=False).max_dense_n
    1024
    """

    critical: bool = True
    max_dense_n: int = 1024

    def __post_init__(self) -> None:
        object.__setattr__(self, "max_dense_n", _int("max_dense_n", self.max_dense_n, 1))
        if not isinstance(self.critical, bool | np.bool_):
            raise ParameterError("critical", self.critical, "True or False", "not a boolean")
        object.__setattr__(self, "critical", bool(self.critical))


#: The groups of :class:`ConvergenceOptions`: field name -> class.
OPTION_GROUPS: dict[str, Any] = {
    "networks": StudyNetworks, "runs": StudyRuns, "resolution": ContinuumResolution,
    "critical_gain": CriticalGain,
}


@dataclass(frozen=True)
class ConvergenceOptions:
    """Numerics of a convergence study, in four groups, each validated on construction.

    One class for both studies; :func:`~twistkit.experiments.convergence.convergence_study`
    (paper's graphon, Fourier CL) uses every field,
    :func:`~twistkit.experiments.graphon_convergence.graphon_convergence_study` (Nystrom CL)
    ignores ``quad_points`` and ``max_modes`` and reads ``modes`` differently
    (:class:`ContinuumResolution`).

    Parameters
    ----------
    networks : StudyNetworks
        Sizes and random graphs.
    runs : StudyRuns
        ``T``, output interval and integrator.
    resolution : ContinuumResolution
        The CL's resolution and the quadrature of the distance.
    critical_gain : CriticalGain
        The finite-``n`` critical gains.

    Raises
    ------
    ParameterError
        If a group is not of its class (a value out of range is refused by its group, in one
        line naming the field).

    Examples
    --------
    >>> o = ConvergenceOptions(StudyNetworks(ns=[256, 64, 128]), StudyRuns(t_end=5))
    >>> o.networks.ns, o.settings().save_every, o.settings().method
    ((64, 128, 256), 0.125, 'DOP853')
    >>> o.replace(t_end=2, modes=64).runs.t_end
    2.0
    >>> StudyNetworks(ns=[64])
    Traceback (most recent call last):
    ...
    twistkit.errors.ParameterError: n = [64] is out of range;
    allowed: at least two distinct sizes
    """

    networks: StudyNetworks = field(default_factory=StudyNetworks)
    runs: StudyRuns = field(default_factory=StudyRuns)
    resolution: ContinuumResolution = field(default_factory=ContinuumResolution)
    critical_gain: CriticalGain = field(default_factory=CriticalGain)

    def __post_init__(self) -> None:
        for name, cls in OPTION_GROUPS.items():
            if not isinstance(getattr(self, name), cls):
                raise ParameterError(name, getattr(self, name), f"a {cls.__name__}",
                                     f"not a {cls.__name__}")

    def settings(self) -> RunSettings:
        """The integrator settings of every run (:meth:`StudyRuns.settings`).

        Examples
        --------
        >>> ConvergenceOptions(runs=StudyRuns(t_end=2)).settings().t_eval()[:3].tolist()
        [0.0, 0.05, 0.1]
        """
        return self.runs.settings()

    def sizes(self, default: Sequence[int], params: Params) -> list[int]:
        """``networks.ns`` (or ``default``) checked against the twist: ``n > 2 q``.

        Examples
        --------
        >>> import twistkit as tk
        >>> ConvergenceOptions().sizes((8, 16), tk.Params(q=1))
        [8, 16]
        """
        ns = self.networks.ns
        return check_ns(ns if ns is not None else tuple(default), params.q)

    def replace(self, **changes: Any) -> ConvergenceOptions:
        """A copy with some groups, or some fields of the groups, changed (validated again
        by their groups): ``o.replace(t_end=2)`` is
        ``o.replace(runs=dataclasses.replace(o.runs, t_end=2))``."""
        groups = {k: changes.pop(k) for k in list(changes) if k in OPTION_GROUPS}
        for name in OPTION_GROUPS:
            group: Any = groups.get(name, getattr(self, name))
            if not isinstance(group, OPTION_GROUPS[name]):
                continue  # refused by __post_init__
            mine = {k: changes.pop(k) for k in list(changes) if k in _init_fields(group)}
            if mine:
                groups[name] = replace(group, **mine)
        if changes:
            key = next(iter(changes))
            raise ParameterError(key, changes[key], "a field of " + ", ".join(
                cls.__name__ for cls in OPTION_GROUPS.values()), "unknown")
        return replace(self, **groups)

    def to_dict(self) -> dict[str, Any]:
        """The fields of every group as one JSON-serialisable dict."""
        d: dict[str, Any] = {}
        for name in OPTION_GROUPS:
            group = getattr(self, name)
            d.update({k: getattr(group, k) for k in _init_fields(group)})
        d["ns"] = None if self.networks.ns is None else list(self.networks.ns)
        return d


def _init_fields(obj: Any) -> list[str]:
    return [f.name for f in fields(obj) if f.init]


def check_options(options: Any) -> ConvergenceOptions:
    """``None`` -> the default :class:`ConvergenceOptions`; anything else must be one.

    Examples
    --------
    >>> check_options(None).runs.t_end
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

    The value of ``b1`` below which the linearisation of eq. (1) at the target has an
    eigenvalue with positive real part (the neutral mode ``1`` excluded):
    :func:`twistkit.theory.spectrum.graph_critical_b1` (FFT of the circulant eigenvalues of
    eq. (12) on circulant graphs, deflated dense Jacobian otherwise, up to
    ``max_dense_n`` nodes).  ``(None, None)`` when ``critical`` is off or the
    network is too large for the dense route.  Both studies call it on the first graph of
    each size.

    Parameters
    ----------
    coupling : Coupling
        The network's coupling operator.
    params : Params
        ``q`` and ``sigma`` are used.
    options : ConvergenceOptions
        Its ``critical_gain``: ``critical`` and ``max_dense_n``.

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
    >>> off = ConvergenceOptions(critical_gain=CriticalGain(critical=False))
    >>> finite_n_critical_gain(make_graph("ring", 48, 0.4), p, off)
    (None, None)
    """
    gain = options.critical_gain
    if not gain.critical:
        return None, None
    return graph_critical_b1(coupling, params.q, params.sigma, max_dense_n=gain.max_dense_n)
