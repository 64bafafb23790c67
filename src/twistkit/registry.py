"""The names of the integrators and kernel backends, and whether each can run here.

They are known here, at the bottom layer, so option objects validate a ``method`` or
``backend`` without importing the solvers; :mod:`twistkit.solve` registers the
implementations under these names (and adds names with :func:`register_method_name` and
:func:`register_backend_name`).
"""

from __future__ import annotations

import functools
from typing import Any

from twistkit.errors import ParameterError

__all__ = [
    "SCIPY_METHODS",
    "numba_available",
    "register_method_name",
    "register_backend_name",
    "method_names",
    "backend_names",
    "check_method",
    "check_backend",
    "default_method",
]

#: The integrators of SciPy's ``solve_ivp``, always available.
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
    """Integrators that can run here.

    Examples
    --------
    >>> "DOP853" in method_names()
    True
    """
    return [k for k, ok in _METHOD_NAMES.items() if ok()]


def backend_names() -> list[str]:
    """Kernel backends that can run here.

    Examples
    --------
    >>> "numpy" in backend_names()
    True
    """
    return [k for k, ok in _BACKEND_NAMES.items() if ok()]


def check_method(name: Any) -> str:
    """Validate an integrator name (``None``: :func:`default_method`).

    Examples
    --------
    >>> check_method("RK45")
    'RK45'
    >>> check_method("Euler")  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: method = 'Euler' is unknown; allowed: one of ...
    """
    if name is None:
        return default_method()
    if name not in _METHOD_NAMES or not _METHOD_NAMES[name]():
        raise ParameterError("method", name, "one of " + ", ".join(sorted(method_names())),
                             "unknown" if name not in _METHOD_NAMES else "not available here")
    return str(name)


def check_backend(name: Any) -> str:
    """Validate a kernel backend name (``None``: numba when it imports, else numpy).

    Examples
    --------
    >>> check_backend("numpy")
    'numpy'
    """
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
