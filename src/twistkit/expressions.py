"""Numbers from text: the safe expression parser and the integer and float conversions.

:func:`parse_expr` evaluates small arithmetic expressions (``pi/3``, ``2*0.2``, or an
expression in ``x`` for coupling kernels) by walking the :mod:`ast` tree node by node;
nothing is ever passed to ``eval``.  :func:`as_int` and :func:`as_float` turn a parameter
given as a number or as text into a validated ``int`` or finite ``float``.
"""

from __future__ import annotations

import ast
import math
import operator
from typing import Any

from twistkit.errors import ParameterError

__all__ = ["parse_expr", "parse_number", "parse_int", "as_int", "as_float"]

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
    :mod:`twistkit.graphs.coupling_kernels`).  Any other name is rejected.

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


def as_int(value: Any, name: str, allowed: str) -> int:
    """An integer parameter given as an ``int``, an integral ``float``, a NumPy integer or text
    (:func:`parse_int`); booleans and anything else raise :class:`ParameterError` naming
    ``name`` and ``allowed``.  Range checks are the caller's.

    Examples
    --------
    >>> as_int(3.0, "n", "an integer n >= 3"), as_int("1e3", "n", "an integer n >= 3")
    (3, 1000)
    >>> as_int(True, "n", "an integer n >= 3")  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: n = True is not an integer; allowed: an integer n >= 3
    """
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


def as_float(value: Any, name: str) -> float:
    """A finite float parameter given as a number or as text (an expression,
    :func:`parse_expr`); booleans, ``inf``, ``nan`` and anything else raise
    :class:`ParameterError` naming ``name``.  Range checks are the caller's.

    Examples
    --------
    >>> as_float("pi/4", "sigma") == math.pi / 4, as_float(2, "kappa")
    (True, 2.0)
    >>> as_float(float("nan"), "b1")  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: b1 = nan is not finite; allowed: a finite number
    """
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
