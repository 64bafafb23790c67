"""Sweep grids: the sweepable names and the parsing of grid axes (``NAME=START:STOP:COUNT``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.expressions import parse_expr, parse_int
from twistkit.models.perturbations import PERTURBATION_NAMES

__all__ = ["PARAM_NAMES", "RUN_NAMES", "KERNEL_NAMES", "INT_NAMES", "MAX_POINTS",
           "PERTURBATION_NAMES", "ALL_NAMES",
           "parse_values", "parse_grid", "normalise_grid", "axis_values", "decimal_linspace",
           "grid_decimals"]

#: Sweepable model parameters (fields of :class:`~twistkit.params.Params`).
PARAM_NAMES = ("n", "q", "kappa", "sigma", "omega", "b1", "b3")
#: Sweepable run settings (fields of :class:`~twistkit.params.RunSettings`).
RUN_NAMES = ("seed", "t_end", "save_every", "rtol", "atol", "max_step")
INT_NAMES = ("n", "q", "seed")
#: Sweepable parameters of a preset coupling kernel (``ModelSpec.kernel``): the grid name
#: ``kernel.<name>`` sets the preset's value at every point.
KERNEL_NAMES = {"kernel.kappa": "box", "kernel.ell": "exp", "kernel.A": "cos",
                "kernel.alpha": "power"}
#: Every grid name: parameters, run settings, kernel parameters and the perturbations
#: ``delay``, ``noise``, ``omega_spread`` (:class:`~twistkit.models.perturbations.Perturbations`
#: fields of the model at each point).
ALL_NAMES = PARAM_NAMES + RUN_NAMES + tuple(KERNEL_NAMES) + PERTURBATION_NAMES
#: Largest number of grid points of one sweep.
MAX_POINTS = 1_000_000


#: Most decimals a ``START:STOP:COUNT`` grid is rounded to (beyond them the values are kept
#: as :func:`numpy.linspace` computes them).
MAX_DECIMALS = 12


def grid_decimals(start: float, stop: float, count: int) -> int | None:
    """The decimals of the grid ``START:STOP:COUNT``: the fewest ``k <= 12`` such that
    ``start``, ``stop`` and the step ``(stop - start) / (count - 1)`` are multiples of
    ``10**-k`` (to a millionth of ``10**-k``, while ``10**k`` times them stays below
    ``10**9``, where doubles resolve that), or ``None`` when there is none (e.g. ``0:1:4``,
    step 1/3, or ``0:pi:5``).

    Examples
    --------
    >>> grid_decimals(0, 1, 11), grid_decimals(0.45, 0.56, 12), grid_decimals(0, 1, 4)
    (1, 2, None)
    """
    step = (stop - start) / (count - 1) if count > 1 else 0.0
    values = (start, stop, step)
    for k in range(MAX_DECIMALS + 1):
        f = 10.0**k
        if max(abs(x) for x in values) * f >= 1e9:
            return None
        if all(abs(x * f - round(x * f)) <= 1e-6 for x in values):
            return k
    return None


def decimal_linspace(start: float, stop: float, count: int) -> np.ndarray:
    """``count`` values from ``start`` to ``stop``, both included, each rounded to the grid's
    own decimals (:func:`grid_decimals`): ``0:1:11`` gives ``0.3``, not
    ``0.30000000000000004``, so that a value typed by the user selects its point exactly.

    Examples
    --------
    >>> bool(decimal_linspace(0, 1, 11)[3] == 0.3), decimal_linspace(0.2, 0.28, 3).tolist()
    (True, [0.2, 0.24, 0.28])
    """
    values = np.linspace(start, stop, count)
    k = grid_decimals(start, stop, count)
    if k is None:
        return values
    return np.array([round(float(v), k) for v in values], dtype=float)


def parse_values(name: str, text: str) -> np.ndarray:
    """Values of one grid axis: ``START:STOP:COUNT`` (``COUNT`` values, both ends included,
    rounded to the grid's own decimals by :func:`decimal_linspace`) or ``V1,V2,...``.

    Every number may be an expression (``pi/3``, see :func:`twistkit.expressions.parse_expr`).
    ``n``, ``q`` and ``seed`` take integers.

    Raises
    ------
    ParameterError
        Malformed text, a count below 1, non-integral values of an integer parameter, or
        repeated values.
    """
    text = text.strip()
    if not text:
        raise ParameterError(f"grid {name}", text, "START:STOP:COUNT or V1,V2,...", "empty")
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise ParameterError(
                f"grid {name}", text, "START:STOP:COUNT (three fields)", "malformed"
            )
        start = parse_expr(parts[0], f"grid {name} START")
        stop = parse_expr(parts[1], f"grid {name} STOP")
        count = parse_int(parts[2], f"grid {name} COUNT", "an integer COUNT >= 1")
        if count < 1:
            raise ParameterError(f"grid {name} COUNT", count, "an integer COUNT >= 1")
        if count > MAX_POINTS:
            raise ParameterError(f"grid {name} COUNT", count, f"COUNT <= {MAX_POINTS}")
        if count == 1 and start != stop:
            raise ParameterError(f"grid {name}", text, "COUNT >= 2 when START != STOP")
        values = decimal_linspace(start, stop, count)
        if name in INT_NAMES:
            values = exact_ints(name, [start, stop], text)  # bounds checked exactly
            values = np.linspace(start, stop, count)
    else:
        tokens = text.split(",")
        if name in INT_NAMES:
            values = exact_ints(name, [_int_token(t, name) for t in tokens], text)
        else:
            values = np.array([parse_expr(v, f"grid {name}") for v in tokens], float)
    if name in INT_NAMES:
        values = exact_ints(name, list(values), text)
    if len(np.unique(values)) != len(values):
        raise ParameterError(f"grid {name}", text, "distinct values", "repeated")
    return values


#: Largest magnitude of an integer grid value: exactly representable as a float and an int64.
INT_LIMIT = 2**53


def _int_token(token: str, name: str) -> int | float:
    """An integer literal exactly (``9223372036854775807``), else an expression's value."""
    try:
        return int(token.strip())
    except ValueError:
        return parse_expr(token, f"grid {name}")


def exact_ints(name: str, values: list[Any], text: Any) -> np.ndarray:
    """Integer grid values as int64, refusing non-integral values and magnitudes beyond
    ``2**53`` (where floats stop being exact and int64 could overflow), so a stored value is
    always the value that was typed."""
    out = []
    for v in values:
        if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating):
            raise ParameterError(f"grid {name}", text, f"integer values of {name}", "not numeric")
        if isinstance(v, float | np.floating) and not float(v).is_integer():
            raise ParameterError(f"grid {name}", text, f"integer values of {name}", "not integral")
        iv = int(v)
        if abs(iv) > INT_LIMIT:
            raise ParameterError(f"grid {name}", text,
                                 f"integers of magnitude <= 2**53 = {INT_LIMIT}")
        out.append(iv)
    return np.array(out, dtype=np.int64)


def parse_grid(spec: str, names: Sequence[str] = ALL_NAMES) -> tuple[str, np.ndarray]:
    """Parse ``NAME=START:STOP:COUNT`` or ``NAME=V1,V2,...`` (the CLI's ``--grid``) with
    ``NAME`` one of ``names``.

    Returns
    -------
    (name, values)
    """
    if "=" not in spec:
        raise ParameterError("grid", spec, "NAME=START:STOP:COUNT or NAME=V1,V2,...", "malformed")
    name, text = (s.strip() for s in spec.split("=", 1))
    if name not in names:
        raise ParameterError("grid", name, "one of " + ", ".join(names), "an unknown parameter")
    return name, parse_values(name, text)


def normalise_grid(grid: Mapping[str, Any] | Sequence[str],
                   names: Sequence[str] = ALL_NAMES) -> dict[str, np.ndarray]:
    if isinstance(grid, str):
        grid = [grid]
    out: dict[str, np.ndarray] = {}
    items = (
        [parse_grid(s, names) for s in grid]
        if not isinstance(grid, Mapping)
        else [(k, axis_values(k, v, names)) for k, v in grid.items()]
    )
    for name, values in items:
        if name in out:
            raise ParameterError("grid", name, "each parameter at most once", "repeated")
        out[name] = values
    if not out:
        raise ParameterError("grid", "{}", "at least one swept parameter", "empty")
    return out


def axis_values(name: str, values: Any, names: Sequence[str] = ALL_NAMES) -> np.ndarray:
    if name not in names:
        raise ParameterError("grid", name, "one of " + ", ".join(names), "an unknown parameter")
    if isinstance(values, str):
        return parse_values(name, values)
    arr = np.atleast_1d(np.asarray(values))
    if arr.ndim != 1 or arr.size == 0:
        raise ParameterError(f"grid {name}", values, "a non-empty list of numbers", "malformed")
    if name in INT_NAMES and arr.dtype.kind in "iuO":
        arr = exact_ints(name, arr.tolist(), values)
        if len(np.unique(arr)) != len(arr):
            raise ParameterError(f"grid {name}", values, "distinct values", "repeated")
        return arr
    try:
        arr = arr.astype(float)
    except (TypeError, ValueError):
        raise ParameterError(f"grid {name}", values, "numbers", "not numeric") from None
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"grid {name}", values, "finite numbers", "not finite")
    if name in INT_NAMES:
        if not np.all(arr == np.round(arr)):
            raise ParameterError(
                f"grid {name}", values, f"integer values of {name}", "not integral"
            )
        arr = np.round(arr).astype(np.int64)
    if len(np.unique(arr)) != len(arr):
        raise ParameterError(f"grid {name}", values, "distinct values", "repeated")
    return arr
