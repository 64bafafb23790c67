"""Initial conditions: one typed spec, :class:`InitialCondition`, and its one parser.

Every command that integrates takes ``--init KIND`` with the same meaning, and the API takes
the same object (``ModelSpec(init=...)``, :func:`parse_initial`).  The state a run starts
from is the deviation ``v(0) = u(0) - hat u(0)`` from the ``q``-twisted target
``hat u_k(0) = theta_k = 2 pi q x_k`` (``x_k = k/n`` on the network, the grid points on the
continuum limit), drawn with ``numpy.random.default_rng(seed)`` where it is random:

``paper``
    The paper's random initial condition (section 5), the default: ``v_k(0)`` i.i.d.
    uniform on ``[-pi, pi]`` (each phase uniform on one turn of the circle centred on its
    target phase).
``uniform``
    Phases ``u_k(0)`` i.i.d. uniform on the circle ``[0, 2 pi)``, each deviation taken as
    its representative in ``[-pi, pi)`` (the same law as ``paper``, drawn as phases: the
    basin experiments' default).
``gaussian:EPS``
    The ``q``-twisted target plus i.i.d. ``N(0, EPS^2)`` deviations, ``EPS > 0`` (a start
    near the target: ``gaussian:1e-3``).
``twisted:Q``
    The exact ``Q``-twisted state ``u_k(0) = 2 pi Q x_k`` (integer ``Q``, ``|Q| < n/2``;
    ``Q = 0`` is the in-phase state, ``Q = q`` the target itself).
``file:PATH``
    The ``n`` phases ``u_k(0)`` of a ``.npy`` (1-D, real) or text file (numbers separated by
    whitespace or commas), read once by :func:`twistkit.inputs.read_input_file`; its
    SHA-256 is recorded.  The length must be the run's ``n`` and the values finite.
``profile:EXPR``
    The target plus the smooth deviation ``g(x_k)``, ``g`` an expression in ``x``
    (:func:`twistkit.expressions.parse_expr`, no eval): the convergence studies' start,
    which gives every ``n`` and the continuum limit the same profile.

:class:`InitialProfile` is the smooth deviation ``g(x)`` itself (a function and its name).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.expressions import parse_expr
from twistkit.inputs import pinned, split_pinned

__all__ = ["INIT_KINDS", "INIT_ALLOWED", "InitialCondition", "InitialProfile", "PAPER",
           "default_profile", "parse_initial", "read_initial_file", "from_description"]

#: The kinds of :class:`InitialCondition` (``--init``).
INIT_KINDS = ("paper", "uniform", "gaussian", "twisted", "file", "profile")
#: What ``--init`` accepts: the ``allowed`` part of every error line.
INIT_ALLOWED = "paper, uniform, gaussian:EPS (EPS > 0), twisted:Q (integer Q), file:PATH " \
    "or profile:EXPR"

def default_profile(x: np.ndarray) -> np.ndarray:
    """The default smooth periodic initial deviation ``0.8 sin(2 pi x) + 0.5 cos(4 pi x + 1)``.

    Examples
    --------
    >>> float(default_profile(0.0)) == 0.5 * float(np.cos(1.0))
    True
    """
    x = np.asarray(x, dtype=float)
    return 0.8 * np.sin(2 * np.pi * x) + 0.5 * np.cos(4 * np.pi * x + 1.0)


@dataclass(frozen=True)
class InitialProfile:
    """A smooth periodic initial deviation ``g(x)`` (the convergence studies' start).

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


_FILE_ALLOWED = "file:PATH, a .npy (1-D, real) or text file of the n initial phases"


@dataclass(frozen=True)
class InitialCondition:
    """Where a run starts: one of the kinds of the module docstring.

    Build it with :func:`parse_initial` (``"gaussian:1e-3"``) or the class methods; the
    fields are checked in the constructor.

    Parameters
    ----------
    kind : str
        One of :data:`INIT_KINDS`.
    eps : float, optional
        ``gaussian``: the standard deviation ``EPS > 0`` of the deviations.
    q : int, optional
        ``twisted``: the twist ``Q`` (an integer; ``|Q| < n/2`` is checked against the run).
    path : str, optional
        ``file``: the file; its phases and SHA-256 are read when the spec is made.
    expr : str, optional
        ``profile``: the expression ``g(x)``.
    phases : ndarray, optional
        ``file``: the phases read (set by :func:`parse_initial`; compared by the digest).
    sha256 : str, optional
        ``file``: the SHA-256 of the file's bytes.

    Examples
    --------
    >>> import numpy as np, twistkit as tk
    >>> prob = tk.KuramotoProblem(tk.Params(n=8, q=1, kappa=0.25))
    >>> ic = parse_initial("twisted:2")
    >>> ic.text, bool(np.allclose(prob.theta + ic.deviation(prob, 0), 4 * np.pi * prob.x))
    ('twisted:2', True)
    >>> float(np.abs(parse_initial("gaussian:1e-3").deviation(prob, 0)).max()) < 1e-2
    True
    """

    kind: str = "paper"
    eps: float | None = None
    q: int | None = None
    path: str | None = None
    expr: str | None = None
    phases: Any = field(default=None, compare=False, repr=False)
    sha256: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in INIT_KINDS:
            raise ParameterError("init", self.kind, INIT_ALLOWED, "unknown")
        if self.kind == "gaussian":
            eps = _number(self.eps, f"gaussian:{self.eps}")
            if not (np.isfinite(eps) and eps > 0):
                raise ParameterError("init", f"gaussian:{self.eps}",
                                     "gaussian:EPS with a finite EPS > 0")
            object.__setattr__(self, "eps", eps)
        if self.kind == "twisted":
            q = self.q
            if isinstance(q, bool) or not isinstance(q, int | np.integer):
                raise ParameterError("init", f"twisted:{q}", "twisted:Q with an integer Q",
                                     "not an integer")
            object.__setattr__(self, "q", int(q))
        if self.kind == "file":
            if self.phases is None or self.sha256 is None:
                raise ParameterError("init", f"file:{self.path}", _FILE_ALLOWED,
                                     "not read (use parse_initial)")
            arr = np.array(self.phases, dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, "phases", arr)
        if self.kind == "profile":
            object.__setattr__(self, "_profile", InitialProfile.from_expr(str(self.expr)))

    @property
    def text(self) -> str:
        """The ``--init`` text of this spec (``file:PATH`` without the digest)."""
        return {"gaussian": f"gaussian:{self.eps!r}", "twisted": f"twisted:{self.q}",
                "file": f"file:{self.path}", "profile": f"profile:{self.expr}"}.get(
                    self.kind, self.kind)

    @property
    def pinned_text(self) -> str:
        """:attr:`text`, a file's with its digest (``file:PATH#sha256=HEX``): parsed again,
        it refuses a file whose contents changed."""
        if self.kind == "file":
            return f"file:{pinned(str(self.path), str(self.sha256))}"
        return self.text

    @property
    def random(self) -> bool:
        """Whether the start depends on the seed (``paper``, ``uniform``, ``gaussian``)."""
        return self.kind in ("paper", "uniform", "gaussian")

    @property
    def profile(self) -> InitialProfile:
        """``profile:EXPR``: its :class:`InitialProfile` (``ParameterError`` otherwise)."""
        if self.kind != "profile":
            raise ParameterError("init", self.text, "profile:EXPR (a smooth deviation g(x) "
                                 "shared by every size and the continuum limit)",
                                 "not a profile")
        return object.__getattribute__(self, "_profile")

    def describe(self) -> dict[str, Any]:
        """The spec as plain JSON: ``kind``, ``text`` and its parameter (``sha256`` for a
        file), for provenance and configurations."""
        out: dict[str, Any] = {"kind": self.kind, "text": self.text}
        for name in ("eps", "q", "path", "expr", "sha256"):
            value = getattr(self, name)
            if value is not None:
                out[name] = value
        return out

    def check_size(self, n: int) -> None:
        """Refuse (``ParameterError`` naming ``init``) a spec that does not fit ``n`` unknowns:
        ``twisted:Q`` needs ``|Q| < n/2``, ``file:PATH`` exactly ``n`` phases."""
        if self.kind == "twisted" and 2 * abs(int(self.q or 0)) >= n:
            raise ParameterError("init", self.text, f"twisted:Q with |Q| < n/2 (n = {n})")
        if self.kind == "file" and len(self.phases) != n:
            raise ParameterError("init", self.text, f"a file of exactly n = {n} phases",
                                 f"{len(self.phases)} values")

    def draw(self, theta: np.ndarray, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The initial deviation ``v(0)`` for target phases ``theta`` at positions ``x``.

        Parameters
        ----------
        theta : ndarray, shape (n,)
            The target's phases at ``t = 0``, ``2 pi q x_k``.
        x : ndarray, shape (n,)
            The positions ``x_k`` in ``[0, 1)``.
        rng : numpy.random.Generator
            The random numbers of the random kinds.

        Returns
        -------
        ndarray, shape (n,)

        Examples
        --------
        >>> x = np.arange(1, 5) / 4
        >>> v = parse_initial("paper").draw(2 * np.pi * x, x, np.random.default_rng(0))
        >>> bool(np.all(np.abs(v) <= np.pi))
        True
        """
        theta = np.asarray(theta, dtype=float)
        n = theta.size
        self.check_size(n)
        if self.kind == "paper":
            return rng.uniform(-np.pi, np.pi, size=n)
        if self.kind == "uniform":
            u = rng.uniform(0.0, 2 * np.pi, n)
            return np.mod(u - theta + np.pi, 2 * np.pi) - np.pi
        if self.kind == "gaussian":
            return float(self.eps or 0.0) * rng.standard_normal(n)
        if self.kind == "twisted":
            return 2 * np.pi * int(self.q or 0) * np.asarray(x, dtype=float) - theta
        if self.kind == "file":
            return np.asarray(self.phases, dtype=float) - theta
        return self.profile(np.asarray(x, dtype=float))

    def deviation(self, problem: Any, seed: int) -> np.ndarray:
        """The initial deviation of ``problem`` (a model of :mod:`twistkit.models`), random
        kinds drawn with ``numpy.random.default_rng(seed)``; ``paper`` is the model's own
        :meth:`~twistkit.models.base.Problem.initial_deviation` (the same numbers)."""
        self.check_size(problem.n)
        if self.kind == "paper":
            return np.asarray(problem.initial_deviation(seed), dtype=float)
        return self.draw(problem.theta, problem.x, np.random.default_rng(seed))


#: The default initial condition.
PAPER = InitialCondition()


def _number(value: Any, shown: str) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ParameterError("init", shown, "gaussian:EPS with a finite EPS > 0",
                             "not a number") from None


def parse_initial(text: Any) -> InitialCondition:
    """The :class:`InitialCondition` of an ``--init`` value (or ``None``: ``paper``).

    The one parser of the option (no eval): numbers are read by
    :func:`twistkit.expressions.parse_expr`, a file by :func:`twistkit.inputs.read_input_file`
    (its phases and SHA-256 kept; ``file:PATH#sha256=HEX`` also checks the digest); an
    :class:`InitialCondition` is returned as it is.

    Parameters
    ----------
    text : str, InitialCondition or None
        ``paper``, ``uniform``, ``gaussian:EPS``, ``twisted:Q``, ``file:PATH`` or
        ``profile:EXPR``.

    Returns
    -------
    InitialCondition

    Raises
    ------
    ParameterError
        Naming ``init``, with what is allowed.

    Examples
    --------
    >>> parse_initial("gaussian:1e-3").eps, parse_initial("twisted:2").q
    (0.001, 2)
    >>> parse_initial(None).kind
    'paper'
    >>> try:
    ...     parse_initial("gaussian:-1")
    ... except ValueError as err:
    ...     print(err.allowed)
    gaussian:EPS with a finite EPS > 0
    """
    if text is None:
        return PAPER
    if isinstance(text, InitialCondition):
        return text
    if not isinstance(text, str):
        raise ParameterError("init", type(text).__name__, INIT_ALLOWED, "not a string")
    s = text.strip()
    kind, sep, arg = s.partition(":")
    kind = kind.strip().lower()
    if kind in ("paper", "uniform"):
        if sep:
            raise ParameterError("init", text, INIT_ALLOWED, f"{kind} takes no value")
        return InitialCondition(kind)
    if kind not in INIT_KINDS:
        raise ParameterError("init", text, INIT_ALLOWED, "unknown")
    if not arg.strip():
        raise ParameterError("init", text, INIT_ALLOWED, f"{kind} needs a value")
    if kind == "gaussian":
        try:
            eps = float(parse_expr(arg, "init"))
        except ParameterError:
            raise ParameterError("init", text, "gaussian:EPS with a finite EPS > 0",
                                 "not a number") from None
        if not (np.isfinite(eps) and eps > 0):
            raise ParameterError("init", text, "gaussian:EPS with a finite EPS > 0")
        return InitialCondition("gaussian", eps=eps)
    if kind == "twisted":
        try:
            val = float(parse_expr(arg, "init"))
        except ParameterError:
            raise ParameterError("init", text, "twisted:Q with an integer Q",
                                 "not a number") from None
        if not (np.isfinite(val) and val == round(val)):
            raise ParameterError("init", text, "twisted:Q with an integer Q", "not an integer")
        return InitialCondition("twisted", q=int(val))
    if kind == "file":
        path, digest = split_pinned(arg.strip())
        return read_initial_file(path, digest)
    try:
        return InitialCondition("profile", expr=arg.strip())
    except ParameterError as err:
        raise ParameterError("init", text, "profile:EXPR, an expression in x",
                             err.reason or "invalid") from None


def read_initial_file(path: str, sha256: str | None = None) -> InitialCondition:
    """``file:PATH``: the phases of a ``.npy`` or text file, read once, with their SHA-256
    (``sha256``: the digest the bytes must have, as a configuration recorded it).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "u0.txt"
    >>> _ = p.write_text("0 1.5 3")
    >>> ic = read_initial_file(str(p))
    >>> ic.phases.tolist(), len(ic.sha256)
    ([0.0, 1.5, 3.0], 64)
    """
    from twistkit.models.perturbations import read_node_values

    values, digest = read_node_values("init", path, _FILE_ALLOWED, sha256, f"file:{path}")
    return InitialCondition("file", path=path, phases=values, sha256=digest)


def from_description(d: dict[str, Any] | None) -> InitialCondition:
    """The spec of a :meth:`InitialCondition.describe` dictionary (``None``: ``paper``); a file
    is read again and must have the recorded SHA-256.

    Examples
    --------
    >>> from_description(parse_initial("gaussian:0.5").describe()).eps
    0.5
    """
    if d is None:
        return PAPER
    if d.get("kind") == "file":
        return read_initial_file(str(d["path"]), d.get("sha256"))
    return parse_initial(str(d["text"]))
