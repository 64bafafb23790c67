"""Validated model parameters, run settings and the safe expression parser.

The symbols follow the paper (section 1): ``n`` oscillators, a ``q``-twisted target,
neighbourhood size ``kappa`` (``kappa = 1/2`` is the complete graph), phase lag ``sigma``,
natural frequency ``omega`` and the feedback gains ``b1`` (linear) and ``b3`` (cubic) of
eq. (eqn:dsys).  The default ``omega`` is eq. (omega),
``omega = -sin(2 pi q kappa) sin(sigma) / (pi q)``, which makes the rotation speed of the
continuum-limit twisted solution, eq. (eqn:Omega), vanish.
"""

from __future__ import annotations

import ast
import functools
import math
import operator
import warnings
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

__all__ = [
    "ParameterError",
    "Params",
    "RunSettings",
    "parse_int",
    "DEFAULT_MAX_STEPS",
    "available_memory",
    "require_memory",
    "require_time",
    "RUNAWAY_S",
    "MIN_S_PER_OSC_EVAL",
    "MAX_WORKERS",
    "format_bytes",
    "default_omega",
    "parse_expr",
    "parse_number",
    "check_backend",
    "check_method",
    "method_names",
    "backend_names",
    "register_method_name",
    "register_backend_name",
    "numba_available",
]


class ParameterError(ValueError):
    """A parameter is malformed or outside its allowed range.

    ``str(err)`` is a single line naming the parameter and the allowed range; the CLI prints
    it and exits with status 2.

    Parameters
    ----------
    name : str
        The parameter's name (as in the library, never a CLI flag).
    value : Any
        The value given.
    allowed : str
        The allowed range or values, in words.
    reason : str, optional
        What is wrong with it (default ``"out of range"``).

    Examples
    --------
    >>> err = ParameterError("kappa", 0.7, "0 < kappa <= 1/2")
    >>> str(err)
    'kappa = 0.7 is out of range; allowed: 0 < kappa <= 1/2'
    >>> err.name, err.value
    ('kappa', 0.7)
    """

    def __init__(self, name: str, value: Any, allowed: str, reason: str | None = None):
        self.name = name
        self.value = value
        self.allowed = allowed
        why = reason or "out of range"
        self.reason = why
        super().__init__(f"{name} = {_shown(value)} is {why}; allowed: {allowed}")


def _shown(value: Any, limit: int = 120) -> str:
    """``repr(value)``, cut to ``limit`` characters (messages never echo huge inputs)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 24] + f"... ({len(text)} chars)"


# --------------------------------------------------------------------------- memory
#: Fraction of the available memory a single request may plan to use.
MEMORY_FRACTION = 0.8


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation: ``MemAvailable`` of ``/proc/meminfo``
    (Linux), else free physical pages (``os.sysconf``); ``None`` if neither is known."""
    import os

    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (OSError, ValueError, AttributeError):
        return None


def format_bytes(nbytes: float) -> str:
    """``1.5 GiB`` style."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(nbytes) < 1024 or unit == "PiB":
            return f"{nbytes:.3g} {unit}"
        nbytes /= 1024
    return f"{nbytes:.3g} PiB"  # pragma: no cover


def require_memory(name: str, value: Any, nbytes: float, what: str) -> None:
    """Refuse a request whose estimated memory ``nbytes`` cannot fit.

    Raises :class:`ParameterError` naming ``name`` (the size parameter), how much ``what``
    needs and how much memory is available, when ``nbytes`` exceeds
    :data:`MEMORY_FRACTION` of :func:`available_memory`.  Called before allocating, so a huge
    size gives one line instead of a ``MemoryError``.

    Examples
    --------
    >>> require_memory("n", 10, 80, "the state")  # fits
    >>> require_memory("n", 10**15, 8e15, "the state")  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: n = 1000000000000000 is too large: the state needs about 7.11 PiB ...
    """
    avail = available_memory()
    if avail is None or not nbytes > MEMORY_FRACTION * avail:
        return
    raise ParameterError(
        name, value, f"a request that fits in memory ({format_bytes(avail)} available)",
        f"too large: {what} needs about {format_bytes(nbytes)}",
    )


#: Seconds above which a run's *lower bound* of time makes it refused before it starts
#: (:func:`require_time`): a day.  The bounds are optimistic (typically 10 to 100 times below
#: the real time), so only runs out of all proportion are refused.
RUNAWAY_S = 86400.0
#: A lower bound on the seconds per oscillator and right-hand-side evaluation of any run:
#: 4 ns (the compiled kernels take 6-10 ns per oscillator and evaluation at n = 1000 to 1e7
#: in ``twistkit benchmark``).  The bounds of :func:`require_time` count at least one
#: evaluation per unit time (per step for fixed-step runs) at this cost; DOP853's stability
#: limit on the twisted state's spectrum alone asks for about three per unit time.
MIN_S_PER_OSC_EVAL = 4e-9
#: Most workers (processes of the embedded Dask cluster) or threads a run may ask for on one
#: machine.  They share the cores, so more than a large machine's cores buy nothing, and a
#: worker per point or member of a large grid (each a process or a thread with its own
#: stack) would be a runaway.
MAX_WORKERS = 256


def require_time(name: str, value: Any, least_s: float, what: str, allowed: str) -> None:
    """Refuse a request whose time is at least ``least_s`` seconds, if that exceeds
    :data:`RUNAWAY_S`: one :class:`ParameterError` line naming ``name``, ``allowed`` and
    the bound, before anything runs.

    Examples
    --------
    >>> require_time("dt", 0.01, 3600.0, "1e5 steps", "a larger dt")  # an hour: fine
    >>> require_time("dt", 1e-9, 4e6, "1e12 steps", "a larger dt"
    ...              )  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: dt = 1e-09 is too small: 1e12 steps would take at least 46.3 days ...
    """
    if least_s > RUNAWAY_S:
        raise ParameterError(name, value, allowed,
                             f"out of proportion: {what} would take at least "
                             f"{least_s / 86400:.1f} days (refused above "
                             f"{RUNAWAY_S / 86400:g} day)")


#: Largest phase ``|Omega_D| t`` of a run: the target ``theta + Omega_D t`` and the
#: observables computed from it modulo 2 pi keep about four digits below it (eps * 1e12).
MAX_PHASE = 1e12


def check_phase_range(omega: Any, rotation: float, t_end: float) -> None:
    """Refuse a run whose target rotates too far (``|Omega_D| t_end > MAX_PHASE``) to be
    resolved in double precision; ``omega`` is the value reported (the parameter given).

    Examples
    --------
    >>> check_phase_range(0.1, 0.1, 1000.0)
    >>> check_phase_range(1e308, 1e308, 5.0)  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: omega = 1e+308 is too large for t_end ...
    """
    if not abs(rotation) * t_end <= MAX_PHASE:
        raise ParameterError(
            "omega", omega, f"|Omega_D| t_end <= {MAX_PHASE:.0e} (the rotating target's phase "
            f"resolvable in double precision; Omega_D = {rotation:.3g}, t_end = {t_end:g})",
            "too large for t_end",
        )


# --------------------------------------------------------------------------- safe parser
_BINOPS: dict[type, Any] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}
_UNOPS: dict[type, Any] = {ast.UAdd: operator.pos, ast.USub: operator.neg}
_NAMES = {"pi": math.pi, "tau": math.tau, "e": math.e}
_FUNCS: dict[str, Any] = {
    "sqrt": math.sqrt,
    "sin": math.sin,
    "cos": math.cos,
    "tan": math.tan,
    "exp": math.exp,
    "log": math.log,
    "abs": abs,
}


_ARRAY_FUNCS = {
    "sqrt": "sqrt", "sin": "sin", "cos": "cos", "tan": "tan", "exp": "exp", "log": "log",
    "abs": "abs", "min": "minimum", "max": "maximum",
}


def parse_expr(text: str, name: str = "value", *, variables: dict | None = None):
    """Evaluate a small arithmetic expression such as ``pi/3``, ``-pi/6`` or ``2*0.2``.

    Only numbers, the constants ``pi``, ``tau`` and ``e``, the operators ``+ - * / **``,
    parentheses and the functions ``sqrt sin cos tan exp log abs`` are accepted.  The
    expression is parsed with :mod:`ast` and walked node by node; nothing is ever passed to
    ``eval``.

    With ``variables`` (e.g. ``{"x": array}``) those names are accepted too, every function
    acts elementwise on arrays (NumPy), ``min``/``max`` of two arguments are added, and the
    result is an array of the variables' broadcast shape (used for coupling kernels ``W(x)``,
    :mod:`twistkit.coupling_kernels`).  Any other name is rejected.

    Parameters
    ----------
    text : str
        The expression.
    name : str
        Parameter name used in the error message.
    variables : dict, optional
        Names and (array) values of the variables the expression may use.

    Returns
    -------
    float, or ndarray with ``variables``

    Examples
    --------
    >>> parse_expr("pi/2") == math.pi / 2
    True
    >>> import numpy as np
    >>> parse_expr("max(1 - x, 0)", "kernel", variables={"x": np.array([0.0, 2.0])}).tolist()
    [1.0, 0.0]

    Raises
    ------
    ParameterError
        If the text is not such an expression or does not evaluate to a finite number.
    """
    if variables is not None:
        return _parse_array_expr(text, name, variables)
    allowed = "a number or an expression such as pi/3, -pi/6, 0.4"
    if isinstance(text, int | float) and not isinstance(text, bool):
        return float(text)
    if not isinstance(text, str) or not text.strip() or len(text) > 200:
        raise ParameterError(name, text, allowed, "not a number")
    tree = _parse_tree(text, name, allowed)
    try:
        value = float(_evaluate(tree, {}, _FUNCS, math.fabs))
    except (KeyError, ValueError, ZeroDivisionError, OverflowError, TypeError):
        raise ParameterError(name, text, allowed, "not a valid expression") from None
    if not math.isfinite(value):
        raise ParameterError(name, text, "a finite number", "not finite")
    return value


def _parse_tree(text: str, name: str, allowed: str) -> ast.Expression:
    try:
        return ast.parse(text.strip(), mode="eval")
    except SyntaxError:
        raise ParameterError(name, text, allowed, "not a valid expression") from None


def _evaluate(tree: ast.AST, variables: dict[str, Any], funcs: dict[str, Any],
              magnitude: Any) -> Any:
    """Walk the expression tree: numbers, ``_NAMES``, ``variables``, ``+ - * / **`` and the
    ``funcs`` (one argument; ``min``/``max`` two).  ``magnitude`` bounds exponents (|p| <= 64).
    Unknown names raise ``KeyError``, anything else ``ValueError``; nothing reaches ``eval``."""

    def ev(node: ast.AST) -> Any:
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, int | float) and not (
            isinstance(node.value, bool)
        ):
            return float(node.value)
        if isinstance(node, ast.Name):
            if node.id in variables:
                return variables[node.id]
            if node.id in _NAMES:
                return _NAMES[node.id]
            raise KeyError(node.id)
        if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            left, right = ev(node.left), ev(node.right)
            if isinstance(node.op, ast.Pow) and magnitude(right) > 64:
                raise ValueError("exponent too large")
            return _BINOPS[type(node.op)](left, right)
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNOPS:
            return _UNOPS[type(node.op)](ev(node.operand))
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id in funcs
            and len(node.args) == (2 if node.func.id in ("min", "max") else 1)
            and not node.keywords
        ):
            return funcs[node.func.id](*(ev(a) for a in node.args))
        raise ValueError(f"unsupported element {type(node).__name__}")

    return ev(tree)


def _parse_array_expr(text: str, name: str, variables: dict) -> Any:
    """:func:`parse_expr` with array-valued ``variables`` (NumPy functions, no ``eval``)."""
    import numpy as np

    names = ", ".join(sorted(variables))
    allowed = f"an expression in {names}" + (
        " such as exp(-x/0.2) or 1 + 0.8*cos(2*pi*x)" if names == "x" else "")
    if not isinstance(text, str) or not text.strip() or len(text) > 500:
        raise ParameterError(name, text, allowed, "not an expression")
    tree = _parse_tree(text, name, allowed)
    shape = np.broadcast_shapes(*(np.shape(v) for v in variables.values()))
    arrays = {k: np.asarray(v, dtype=float) for k, v in variables.items()}
    funcs = {k: getattr(np, v) for k, v in _ARRAY_FUNCS.items()}
    try:
        with np.errstate(all="ignore"):
            value = np.broadcast_to(np.asarray(
                _evaluate(tree, arrays, funcs, lambda r: np.max(np.abs(r))), dtype=float),
                shape).copy()
    except KeyError as err:
        why = f"not an expression in {names} (unknown name {err.args[0]!r})"
        raise ParameterError(name, text, allowed, why) from None
    except (ValueError, ZeroDivisionError, OverflowError, TypeError):
        raise ParameterError(name, text, allowed, "not a valid expression") from None
    if not np.all(np.isfinite(value)):
        raise ParameterError(name, text, "an expression finite on its domain", "not finite")
    return value


def parse_number(text: Any, name: str) -> float:
    """Parse a float given as a number or an expression (see :func:`parse_expr`)."""
    return parse_expr(text, name)


def parse_int(text: Any, name: str, allowed: str) -> int:
    """An integer given as text: digits (``"1000"``) or exponent notation that is exactly an
    integer (``"1e6"``, ``"2.5e3"``), as the float options take it.

    Raises :class:`ParameterError` naming ``name`` and ``allowed`` for anything else (a
    fraction, ``inf``, ``nan``, an exponent form beyond 2**53, where floats skip integers).
    Range checks are the caller's.

    Examples
    --------
    >>> parse_int("1e6", "n", "an integer n >= 3"), parse_int(" 42 ", "seed", "an integer")
    (1000000, 42)
    >>> parse_int("2.5", "n", "an integer n >= 3")  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: n = '2.5' is not an integer; allowed: an integer n >= 3
    """
    s = str(text).strip()
    try:
        return int(s)
    except ValueError:
        pass
    try:
        x = float(s)
    except ValueError:
        raise ParameterError(name, text, allowed, "not an integer") from None
    if not (math.isfinite(x) and x.is_integer() and abs(x) <= 2.0**53):
        raise ParameterError(name, text, allowed, "not an integer")
    return int(x)


def _as_int(value: Any, name: str, allowed: str) -> int:
    if isinstance(value, bool):
        raise ParameterError(name, value, allowed, "not an integer")
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float) and value.is_integer():
        return int(value)
    if isinstance(value, str):
        return parse_int(value, name, allowed)
    try:
        import numpy as np

        if isinstance(value, np.integer):
            return int(value)
    except ImportError:  # pragma: no cover
        pass
    raise ParameterError(name, value, allowed, "not an integer")


def _as_float(value: Any, name: str) -> float:
    if isinstance(value, str):
        return parse_expr(value, name)
    if isinstance(value, bool):
        raise ParameterError(name, value, "a finite number", "not a number")
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "a finite number", "not a number") from None
    if not math.isfinite(out):
        raise ParameterError(name, value, "a finite number", "not finite")
    return out


# --------------------------------------------------------------------------- registries
# The names of the integrators and kernel backends, known here so options validate without
# importing the solvers; twistkit.solve registers the implementations under these names
# (and adds a name here with register_method_name / register_backend_name).
SCIPY_METHODS = ("DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA")


@functools.cache
def numba_available() -> bool:
    """Whether numba can be imported (checked without importing it; once per process)."""
    import importlib.util

    return importlib.util.find_spec("numba") is not None


_METHOD_NAMES: dict[str, Any] = {name: (lambda: True) for name in SCIPY_METHODS}
_METHOD_NAMES["dop853-numba"] = numba_available
_BACKEND_NAMES: dict[str, Any] = {"numpy": lambda: True, "numba": numba_available}


def register_method_name(name: str, available: Any = None) -> None:
    """Make ``name`` a valid :attr:`RunSettings.method` (``available() -> bool``)."""
    _METHOD_NAMES[name] = available or (lambda: True)


def register_backend_name(name: str, available: Any = None) -> None:
    """Make ``name`` a valid kernel backend (``available() -> bool``)."""
    _BACKEND_NAMES[name] = available or (lambda: True)


def method_names() -> list[str]:
    """Integrators that can run here."""
    return [k for k, ok in _METHOD_NAMES.items() if ok()]


def backend_names() -> list[str]:
    """Kernel backends that can run here."""
    return [k for k, ok in _BACKEND_NAMES.items() if ok()]


def check_method(name: Any) -> str:
    """Validate an integrator name (``None``: :func:`default_method`)."""
    if name is None:
        return default_method()
    if name not in _METHOD_NAMES or not _METHOD_NAMES[name]():
        raise ParameterError("method", name, "one of " + ", ".join(sorted(method_names())),
                             "unknown" if name not in _METHOD_NAMES else "not available here")
    return str(name)


def check_backend(name: Any) -> str:
    """Validate a kernel backend name (``None``: numba when it imports, else numpy)."""
    if name is None:
        return "numba" if numba_available() else "numpy"
    if name not in _BACKEND_NAMES:
        raise ParameterError("backend", name, "one of " + ", ".join(sorted(_BACKEND_NAMES)),
                             "unknown")
    if not _BACKEND_NAMES[name]():
        raise ParameterError("backend", name, "one of " + ", ".join(backend_names()),
                             "not available here")
    return str(name)


def default_method() -> str:
    """``"dop853-numba"`` (the compiled DOP853, same scheme and step control as SciPy's) when
    numba is installed, else ``"DOP853"`` (SciPy's ``solve_ivp``, the reference)."""
    return "dop853-numba" if numba_available() else "DOP853"


#: Choices of the target's rotation speed (see :class:`Params`).
TARGETS = ("network", "continuum")


def default_omega(q: int, kappa: float, sigma: float) -> float:
    """Natural frequency of eq. (omega): ``-sin(2 pi q kappa) sin(sigma) / (pi q)``.

    With it the CL twisted solution rotates with ``Omega = 0`` (eq. (eqn:Omega)).

    Parameters
    ----------
    q : int
        Twist of the target.
    kappa : float
        Neighbourhood size.
    sigma : float
        Phase lag.

    Returns
    -------
    float
        The natural frequency ``omega``.

    Examples
    --------
    >>> default_omega(1, 0.25, 0.0)
    -0.0
    >>> round(default_omega(1, 0.25, math.pi / 2), 6)   # -1/pi
    -0.31831
    """
    return -math.sin(2.0 * math.pi * q * kappa) * math.sin(sigma) / (math.pi * q)


@dataclass(frozen=True)
class Params:
    """Model parameters of eq. (eqn:dsys) and its continuum limit eq. (eqn:csys).

    Parameters
    ----------
    n : int
        Number of oscillators, ``n >= 3``.  Ignored by the continuum limit, whose resolution
        is its number of modes.
    q : int
        Twist of the target, ``1 <= q < n/2``.
    kappa : float
        Neighbourhood size, ``0 < kappa <= 1/2``; ``kappa = 1/2`` is the complete graph.
    sigma : float
        Phase lag.  The theory assumes ``|sigma| < pi/2``; other finite values are allowed
        with a warning.
    omega : float or None
        Natural frequency; ``None`` selects eq. (omega).
    b1, b3 : float
        Linear and cubic feedback gains, finite and ``>= 0`` (``0`` is the uncontrolled
        model).
    target : {"network", "continuum"}
        Rotation speed of the KM target orbit eq. (eqn:ts): ``"network"`` (default) uses
        ``Omega_D^n`` of the actual graph, so the target is an exact solution; ``"continuum"``
        uses the CL's ``Omega`` of eq. (eqn:Omega) (zero with the default ``omega``), which is
        what the paper's simulations appear to have used (``docs/errata.md``).

    Raises
    ------
    ParameterError
        If a value is malformed or out of range.

    Examples
    --------
    >>> p = Params(n=1000, q=2, kappa=0.4, sigma=0.0, b1=0.55, b3=0.5)
    >>> p.q, p.omega
    (2, 0.0)
    >>> p.replace(b1=0.6).b1
    0.6
    >>> Params(kappa=0.7)
    Traceback (most recent call last):
    ...
    twistkit.params.ParameterError: kappa = 0.7 is out of range; allowed: 0 < kappa <= 1/2
    """

    n: int = 1000
    q: int = 1
    kappa: float = 0.4
    sigma: float = 0.0
    omega: float = None  # type: ignore[assignment]  # None: eq. (omega), set in __post_init__
    b1: float = 0.0
    b3: float = 0.0
    target: str = "network"

    def __post_init__(self) -> None:
        n = _as_int(self.n, "n", "an integer n >= 3")
        if n < 3:
            raise ParameterError("n", self.n, "an integer n >= 3")
        q = _as_int(self.q, "q", "an integer 1 <= q < n/2")
        if q < 1 or 2 * q >= n:
            raise ParameterError("q", self.q, f"an integer 1 <= q < n/2 (n = {n})")
        kappa = _as_float(self.kappa, "kappa")
        if not (0.0 < kappa <= 0.5):
            raise ParameterError("kappa", self.kappa, "0 < kappa <= 1/2")
        sigma = _as_float(self.sigma, "sigma")
        if abs(sigma) >= math.pi / 2:
            warnings.warn(
                f"sigma = {sigma:g} is outside (-pi/2, pi/2), where the paper's theory holds",
                RuntimeWarning,
                stacklevel=3,
            )
        b1 = _as_float(self.b1, "b1")
        if b1 < 0:
            raise ParameterError("b1", self.b1, "a finite number b1 >= 0")
        b3 = _as_float(self.b3, "b3")
        if b3 < 0:
            raise ParameterError("b3", self.b3, "a finite number b3 >= 0")
        if self.target not in TARGETS:
            raise ParameterError("target", self.target, " or ".join(TARGETS), "unknown")
        omega = default_omega(q, kappa, sigma) if self.omega is None else _as_float(
            self.omega, "omega"
        )
        for k, v in dict(n=n, q=q, kappa=kappa, sigma=sigma, omega=omega, b1=b1, b3=b3).items():
            object.__setattr__(self, k, v)

    def replace(self, **changes: Any) -> Params:
        """Return a copy with some fields changed (``omega`` is re-derived unless given)."""
        if "omega" not in changes and any(k in changes for k in ("q", "kappa", "sigma")):
            if self.omega == default_omega(self.q, self.kappa, self.sigma):
                changes["omega"] = None
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Plain ``dict`` of the fields (all resolved, JSON-serialisable)."""
        return asdict(self)

    @property
    def Omega(self) -> float:  # noqa: N802 - the paper's symbol
        """Rotation speed of the CL twisted solution, eq. (eqn:Omega)."""
        return self.omega + math.sin(2 * math.pi * self.q * self.kappa) * math.sin(
            self.sigma
        ) / (math.pi * self.q)


#: Default step limit of one integration (:attr:`RunSettings.max_steps`); steady-state runs
#: are split into chunks, each its own integration with this limit.
DEFAULT_MAX_STEPS = 1_000_000


@dataclass(frozen=True)
class RunSettings:
    """Integration settings shared by the KM and CL simulators.

    Parameters
    ----------
    t_end : float
        Final time, ``> 0``.
    save_every : float
        Output interval, ``0 < save_every <= t_end``; outputs are at ``0, save_every, ...``
        and always include ``t_end``.
    save_from : float
        Keep only the outputs at ``t = 0`` and at ``t >= save_from`` of that grid
        (``0 <= save_from <= t_end``; default 0: all of them).  The integration is the same
        (the steps do not depend on the outputs), so the kept outputs and the final state
        have the same bits; a run that needs only its end (a bifurcation point) skips the
        dense output of the steps before ``save_from``.  Estimators over time see only the
        kept outputs (``rms_deviation`` averages those in ``[t_end/2, t_end]``).  Not with
        noise or delay.
    rtol, atol : float
        Relative and absolute tolerances of the integrator, ``> 0``.  The state integrated is
        the deviation from the target orbit, so ``atol`` bounds the resolvable deviation; the
        defaults resolve deviations of ``1e-10``.
    seed : int
        Seed of the paper's random initial condition, ``>= 0``.
    method : str
        Integrator name, a key of :data:`twistkit.solve.integrate.METHODS`.  Default: the compiled
        DOP853 ``"dop853-numba"`` when numba is installed (validated against SciPy's in the
        tests: same step counts within 3%, trajectories within the tolerances), else SciPy's
        ``"DOP853"``, the reference.
    max_step : float
        Largest step the integrator may take (``inf`` for no limit).
    max_steps : int, optional
        Most steps one integration may take (default :data:`DEFAULT_MAX_STEPS`); a run that
        needs more stops with status ``max_steps`` instead of running without bound.  A
        request needing more than ``max_steps`` steps by ``max_step`` alone
        (``t_end / max_step``) is refused at once.

    Raises
    ------
    ParameterError
        If a value is malformed or out of range.

    Examples
    --------
    >>> s = RunSettings(t_end=200, save_every=10, seed=3)
    >>> s.t_end, s.rtol, s.seed
    (200.0, 1e-10, 3)
    """

    t_end: float = 1000.0
    save_every: float = 1.0
    rtol: float = 1e-10
    atol: float = 1e-12
    seed: int = 0
    method: str = field(default_factory=lambda: default_method())
    max_step: float = math.inf
    max_steps: int | None = None
    save_from: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        t_end = _as_float(self.t_end, "t_end")
        if t_end <= 0:
            raise ParameterError("t_end", self.t_end, "a finite number t_end > 0")
        save_every = _as_float(self.save_every, "save_every")
        if not (0 < save_every <= t_end):
            raise ParameterError(
                "save_every", self.save_every, f"0 < save_every <= t_end (t_end = {t_end:g})"
            )
        if t_end / save_every > 5e7:
            raise ParameterError("save_every", self.save_every, "at most 5e7 output times")
        for name in ("rtol", "atol"):
            val = _as_float(getattr(self, name), name)
            if not (0 < val < 1):
                raise ParameterError(name, getattr(self, name), f"0 < {name} < 1")
            object.__setattr__(self, name, val)
        seed = _as_int(self.seed, "seed", "an integer seed >= 0")
        if seed < 0:
            raise ParameterError("seed", self.seed, "an integer seed >= 0")
        max_step = math.inf if self.max_step in (None, math.inf) else _as_float(
            self.max_step, "max_step"
        )
        if not max_step > 0:
            raise ParameterError("max_step", self.max_step, "max_step > 0")
        max_steps = None
        if self.max_steps is not None:
            max_steps = _as_int(self.max_steps, "max_steps", "an integer max_steps >= 1")
            if max_steps < 1:
                raise ParameterError("max_steps", self.max_steps, "an integer max_steps >= 1")
        limit = DEFAULT_MAX_STEPS if max_steps is None else max_steps
        if t_end / max_step > limit:
            raise ParameterError(
                "max_step", self.max_step, f"max_step >= t_end / max_steps = {t_end / limit:.3g}"
                f" (t_end = {t_end:g} needs {t_end / max_step:.3g} steps; max_steps = {limit})",
                "too small for the step limit",
            )
        save_from = _as_float(self.save_from, "save_from")
        if not (0 <= save_from <= t_end):
            raise ParameterError("save_from", self.save_from,
                                 f"0 <= save_from <= t_end (t_end = {t_end:g})")
        object.__setattr__(self, "save_from", save_from)
        object.__setattr__(self, "max_steps", max_steps)
        object.__setattr__(self, "method", check_method(self.method))
        object.__setattr__(self, "t_end", t_end)
        object.__setattr__(self, "save_every", save_every)
        object.__setattr__(self, "seed", seed)
        object.__setattr__(self, "max_step", max_step)

    @property
    def step_limit(self) -> int:
        """``max_steps``, or :data:`DEFAULT_MAX_STEPS` when not given."""
        return DEFAULT_MAX_STEPS if self.max_steps is None else int(self.max_steps)

    def t_eval(self):
        """Output times ``0, save_every, 2 save_every, ...`` and ``t_end`` (with
        ``save_from > 0``: ``0`` and those ``>= save_from``).

        Examples
        --------
        >>> RunSettings(t_end=10, save_every=2).t_eval().tolist()
        [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]
        >>> RunSettings(t_end=10, save_every=2, save_from=5).t_eval().tolist()
        [0.0, 6.0, 8.0, 10.0]
        """
        import numpy as np

        m = int(math.floor(self.t_end / self.save_every * (1 + 1e-12)))
        t = np.arange(m + 1, dtype=float) * self.save_every
        if self.t_end - t[-1] > 1e-9 * self.t_end:
            t = np.append(t, self.t_end)
        else:
            t[-1] = self.t_end
        if self.save_from > 0:
            t = np.concatenate([t[:1], t[1:][t[1:] >= self.save_from]])
        return t

    def replace(self, **changes: Any) -> RunSettings:
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        d = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "extra"}
        if math.isinf(d["max_step"]):
            d["max_step"] = "inf"
        if d["max_steps"] is None:  # the default: configurations of older stores unchanged
            del d["max_steps"]
        if d["save_from"] == 0.0:  # likewise
            del d["save_from"]
        d.update(self.extra)
        return d
