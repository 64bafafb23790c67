"""A progress bar on stderr (tqdm), silent when stderr is not a terminal, and the one way
long functions report their progress.

Every long function of the library (:func:`~twistkit.experiments.simulate.simulate`,
:func:`~twistkit.experiments.sweep.run_sweep`, the basins, the ensembles, the convergence
studies, the continuation, :func:`~twistkit.reproduce.reproduce`, the benchmarks and the
kernels' warm-up) takes one ``progress`` argument (or the ``progress`` field of its
:class:`~twistkit.experiments.cluster.Execution`): ``None`` (or ``False``) for none, a
callable ``progress(done, total)``, or an object with a method
``update(done, total=None, extra="")`` such as :class:`Progress` (it also receives a short
text, e.g. ``"2 failed"``).  The functions never print: :func:`report` passes the counts on,
and the command line draws them with :class:`Progress`.
"""

from __future__ import annotations

import io
import os
import sys
from collections.abc import Callable
from typing import Any, Protocol, TextIO, runtime_checkable

from twistkit.errors import ParameterError

__all__ = ["Progress", "ProgressLike", "ProgressArg", "report", "check_progress",
           "time_reporter", "count_text"]

#: Bar layout: label, bar (``WIDTH`` characters), percentage, the counts, the time left and
#: the caller's extra text (``update(..., extra=...)``; tqdm puts ", " before it).
BAR_FORMAT = ("{{desc}} [{{bar:{width}}}] {{percentage:3.0f}}% {{count}} "
              "eta {{remaining}}{{postfix}}")


@runtime_checkable
class ProgressLike(Protocol):
    """What receives progress with a text: ``update(done, total=None, extra="")``."""

    def update(self, done: float, total: float | None = None, extra: str = "") -> Any:
        ...


#: The ``progress`` argument of a long function: nothing, a callable ``(done, total)`` or a
#: :class:`ProgressLike` object.
ProgressArg = Callable[[float, float], Any] | ProgressLike | bool | None


def check_progress(progress: Any, name: str = "progress") -> Any:
    """``progress`` if it is a valid ``progress`` argument (``False`` becomes ``None``);
    :class:`~twistkit.errors.ParameterError` otherwise.

    Examples
    --------
    >>> check_progress(False) is None, check_progress(print) is print
    (True, True)
    >>> check_progress(True)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    twistkit.errors.ParameterError: progress = True is out of range; allowed: None, ...
    """
    if progress is None or progress is False:
        return None
    if progress is not True and not isinstance(progress, (dict, set)) and (
            isinstance(progress, ProgressLike) or callable(progress)):
        return progress
    raise ParameterError(name, progress, "None, False, a callable progress(done, total) or "
                         "an object with update(done, total, extra)")


def report(progress: Any, done: float, total: float, extra: str = "") -> None:
    """Tell ``progress`` that ``done`` of ``total`` units are finished (nothing for
    ``None``): ``progress.update(done, total, extra)`` for a :class:`ProgressLike` object,
    else ``progress(done, total)``.

    Examples
    --------
    >>> seen = []
    >>> report(lambda d, t: seen.append((d, t)), 3, 10, extra="ignored by a callable")
    >>> report(None, 4, 10)
    >>> seen
    [(3, 10)]
    """
    if progress is None or progress is False:
        return
    if isinstance(progress, ProgressLike):
        progress.update(done, total=total, extra=extra)
    else:
        progress(done, total)


def time_reporter(progress: Any, t_end: float) -> Callable[[float], None] | None:
    """The integrators' time callback (``tick(t)``) that reports ``(t, t_end)`` to
    ``progress``; ``None`` without one.

    Examples
    --------
    >>> seen = []
    >>> tick = time_reporter(lambda d, t: seen.append((d, t)), 100.0)
    >>> tick(25.0); seen, time_reporter(None, 1.0)
    ([(25.0, 100.0)], None)
    """
    if progress is None or progress is False:
        return None

    def tick(t: float) -> None:
        report(progress, t, t_end)

    return tick


def count_text(done: float, total: float, unit: str = "") -> str:
    """The counts of a bar: ``"3/10 points"`` (whole numbers), ``"t = 250/1000"`` (unit
    ``"t"``: time reached of the final time) or ``"0.25/1 units"``.

    Examples
    --------
    >>> count_text(3, 10, "points"), count_text(250.0, 1000.0, "t"), count_text(0.25, 1)
    ('3/10 points', 't = 250/1000', '0.25/1')
    """
    if unit == "t":
        return f"t = {done:.4g}/{total:.4g}"
    whole = float(done).is_integer() and float(total).is_integer()
    text = f"{int(done)}/{int(total)}" if whole else f"{done:.4g}/{total:.4g}"
    return f"{text} {unit}" if unit else text


class Progress:
    """Progress of ``total`` units of work with counts and an ETA, drawn by :class:`tqdm.tqdm`
    on stderr.

    The amount done is given as an absolute value (``update(done)``, ``bar(done)`` or
    ``bar(done, total)``), so a :class:`Progress` is itself a valid ``progress`` argument of
    every long function (:func:`report`).  The tqdm bar is created on the first draw, so
    ``enabled`` may be switched off after construction, and a disabled bar writes nothing.

    Parameters
    ----------
    total : float, optional
        Amount of work (time units of a simulation, points of a sweep); may be given later,
        by the first ``update(done, total)``.
    desc : str
        Label printed before the bar.
    enabled : bool or None
        ``None`` (default): on only when the stream is a terminal.
    stream : file, optional
        Defaults to ``sys.stderr`` (never stdout, which carries the command's output).
    width : int
        Width of the bar in characters.
    unit : str
        What is counted (``"points"``; ``"t"`` for the time of a simulation,
        :func:`count_text`).
    delay : float
        Seconds before the bar first appears (a shorter job draws nothing).

    Examples
    --------
    >>> import io
    >>> with Progress(10, desc="demo", stream=io.StringIO()) as bar:  # not a terminal: silent
    ...     bar(5)
    ...     bar.update(10, extra="all done")
    >>> bar.done, bar.enabled
    (10.0, False)
    """

    def __init__(
        self,
        total: float | None = None,
        desc: str = "",
        enabled: bool | None = None,
        stream: TextIO | None = None,
        width: int = 30,
        unit: str = "",
        delay: float = 0.0,
    ):
        self.stream = stream or sys.stderr
        self.enabled = _isatty(self.stream) if enabled is None else bool(enabled)
        self.total = float(total) if total else 1.0
        self.desc = desc
        self.width = width
        self.unit = unit
        self.delay = float(delay)
        self.done = 0.0
        self.extra = ""
        self._bar: Any = None

    def _tqdm(self) -> Any:
        if self._bar is None:
            self._bar = _bar_class()(
                count_text(self.done, self.total, self.unit), total=self.total,
                initial=self.done, desc=self.desc, file=self.stream, postfix=self.extra or None,
                bar_format=BAR_FORMAT.format(width=self.width), mininterval=0.1,
                ascii=" #", leave=True, delay=self.delay, **_screen(self.stream))
        return self._bar

    def __call__(self, done: float, total: float | None = None) -> None:
        self.update(done, total)

    def update(self, done: float, total: float | None = None, extra: str = "",
               force: bool = False) -> None:
        """Set the amount done (absolute) and, if given, the total; the bar redraws at most
        ten times a second (``force``: now)."""
        if total is not None and float(total) > 0:
            self.total = float(total)
        self.done = min(float(done), self.total)
        self.extra = extra or self.extra
        if not self.enabled:
            return
        bar = self._tqdm()
        if bar.total != self.total:
            bar.total = self.total
        bar.count = count_text(self.done, self.total, self.unit)
        if self.extra:
            bar.set_postfix_str(self.extra, refresh=False)
        bar.update(self.done - bar.n)
        if force:
            bar.refresh()

    def close(self) -> None:
        """End the bar's line at the amount reached (nothing when disabled or never shown)."""
        if self.enabled and self._bar is not None:
            self._bar.close()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def _isatty(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False


def _screen(stream: Any) -> dict[str, int]:
    """tqdm's ``ncols`` and ``nrows``: the terminal's (a line is cut to its width), or no
    limit where it has none: a file, or a pseudo-terminal of size 0 x 0, on which tqdm's own
    guess would draw nothing."""
    try:
        size = os.get_terminal_size(stream.fileno())
        columns, lines = size.columns, size.lines
    except (AttributeError, OSError, ValueError, io.UnsupportedOperation):
        columns = lines = 0
    return {"ncols": columns if columns > 0 else 10_000, "nrows": lines if lines > 0 else 24}


_BAR: Any = None


def _bar_class() -> Any:
    """A :class:`tqdm.tqdm` whose ``bar_format`` may use ``{count}`` (:func:`count_text`)."""
    global _BAR
    if _BAR is None:
        from tqdm import tqdm

        class _CountedBar(tqdm):
            def __init__(self, count: str, **kwargs: Any) -> None:
                self.count = count  # before tqdm's first draw
                super().__init__(**kwargs)

            @property
            def format_dict(self) -> dict[str, Any]:
                return {**super().format_dict, "count": self.count}

        _BAR = _CountedBar
    return _BAR
