"""What every figure shares: one style (font sizes readable at the saved size), titles
naming the parameters, markers at critical values, and one way to write a figure
(atomically, with provenance)."""

from __future__ import annotations

import contextlib
import functools
import math
import os
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any, TypeVar

from twistkit.io import atomic_path, provenance, to_json

__all__ = ["save_figure", "pyplot", "STYLE", "LEGEND_FONTSIZE", "style", "styled",
           "param_title", "mark_critical", "CRITICAL_GID"]

#: Legend font size of every figure, in points (at least 9 at the saved size).
LEGEND_FONTSIZE = 9
#: The matplotlib settings every figure of twistkit is drawn with (:func:`style`).
STYLE: dict[str, Any] = {
    "font.size": 10, "axes.titlesize": 10, "axes.labelsize": 10,
    "xtick.labelsize": 9, "ytick.labelsize": 9, "legend.fontsize": LEGEND_FONTSIZE,
    "legend.title_fontsize": LEGEND_FONTSIZE, "figure.titlesize": 11,
}
#: The ``gid`` of the lines drawn by :func:`mark_critical` (followed by ``:`` and the
#: critical value's name), so that a figure's critical markers can be found again.
CRITICAL_GID = "critical"

_F = TypeVar("_F", bound=Callable[..., Any])


@contextlib.contextmanager
def style() -> Iterator[None]:
    """Draw (and save) figures with :data:`STYLE` inside the ``with`` block.

    Examples
    --------
    >>> import matplotlib
    >>> with style():
    ...     matplotlib.rcParams["legend.fontsize"] >= 9
    True
    """
    import matplotlib

    settings: Any = STYLE
    with matplotlib.rc_context(settings):
        yield


def styled(fn: _F) -> _F:
    """``fn`` run inside :func:`style` (the decorator of every figure function).

    Examples
    --------
    >>> import matplotlib
    >>> styled(lambda: matplotlib.rcParams["legend.fontsize"])()
    9.0
    """
    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with style():
            return fn(*args, **kwargs)

    return wrapper  # type: ignore[return-value]


def _fmt(value: Any) -> str:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return str(value)
    if isinstance(value, float) and abs(value - math.pi / 3) < 1e-12:
        return "π/3"
    return f"{value:.4g}"


#: Parameters named in figure titles, in this order.
_TITLE_KEYS = ("n", "q", "kappa", "sigma", "b1", "b3")


def param_title(params: Mapping[str, Any], *, keys: tuple[str, ...] = _TITLE_KEYS,
                skip: tuple[str, ...] = (), prefix: str = "", extra: str = "") -> str:
    """A title naming the parameters: ``prefix`` then ``n=50, q=1, kappa=0.3, ...`` (those
    of ``keys`` present in ``params`` and not in ``skip``, e.g. the swept ones) then ``extra``.

    Examples
    --------
    >>> param_title({"n": 50, "q": 1, "kappa": 0.3, "sigma": 0.0, "b3": 0.5},
    ...             prefix="KM: ", extra="; 3 points")
    'KM: n=50, q=1, kappa=0.3, sigma=0, b3=0.5; 3 points'
    """
    parts = [f"{k}={_fmt(params[k])}" for k in keys
             if k not in skip and params.get(k) is not None]
    return f"{prefix}{', '.join(parts)}{extra}"


def mark_critical(ax: Any, value: float | None, name: str, *, label: str | None = None,
                  color: str = "0.35") -> Any:
    """A vertical dash-dotted line at the critical value ``value`` of the x axis (e.g. the
    critical gain ``b1c`` or delay ``tau_c``), in the legend as ``label`` (default
    ``"name = value"``); ``gid`` ``critical:name``.  Nothing for ``None`` or a value that
    is not finite.  Returns the line (or ``None``).

    Examples
    --------
    >>> plt = pyplot()
    >>> fig, ax = plt.subplots()
    >>> mark_critical(ax, 0.25, "b1c").get_gid()
    'critical:b1c'
    """
    if value is None or not math.isfinite(float(value)):
        return None
    return ax.axvline(float(value), color=color, ls="-.", lw=1.0,
                      label=label or f"{name} = {float(value):.5g}",
                      gid=f"{CRITICAL_GID}:{name}")


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend unless a backend was chosen already.

    A backend counts as chosen when pyplot is imported already or ``MPLBACKEND`` is set (as
    Jupyter kernels do), so figures still show inline in notebooks.
    """
    import sys

    import matplotlib

    if "matplotlib.pyplot" not in sys.modules and not os.environ.get("MPLBACKEND"):
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: str | os.PathLike[str], *, dpi: int = 120, **meta: Any) -> Path:
    """Write ``fig`` to ``path`` atomically; the format is the suffix (default png).

    PNG and PDF files carry the provenance of :func:`twistkit.io.provenance` (plus ``meta``)
    in their metadata.
    """
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower() or "png"
    src = provenance(**meta)
    if fmt == "png":
        md: dict[str, str] | None = {"Software": "twistkit", "Description": to_json(src)}
    elif fmt == "pdf":
        md = {"Creator": "twistkit", "Subject": to_json(src)}
    else:
        md = None
    with atomic_path(path, suffix="." + fmt) as tmp, style():
        fig.savefig(tmp, format=fmt, dpi=dpi, metadata=md)
    return path
