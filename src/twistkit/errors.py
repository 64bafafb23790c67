"""The errors of bad input: :class:`InputError` and its :class:`ParameterError`.

Every option object, model and algorithm refuses a malformed or out-of-range value with one
``ParameterError(name, value, allowed, reason)``; input that is well formed but cannot be
used (a store of another configuration, a scheduler that cannot be reached) raises another
:class:`InputError` of the module that finds it.  The CLI prints the single line of either
and exits with status 2.
"""

from __future__ import annotations

from typing import Any

__all__ = ["InputError", "ParameterError"]


class InputError(Exception):
    """Input the caller gave that cannot be used; ``str(err)`` is one line saying why.

    The base class of :class:`ParameterError` and of the errors that refuse a given file,
    store or address (:class:`twistkit.experiments.sweep.SweepStoreError`,
    :class:`twistkit.experiments.cluster.ClusterError`): the CLI maps every one to exit
    status 2, whatever module raised it.

    Examples
    --------
    >>> issubclass(ParameterError, InputError)
    True
    >>> str(InputError("out: 'store' holds a sweep of another configuration"))
    "out: 'store' holds a sweep of another configuration"
    """


class ParameterError(InputError, ValueError):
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
