"""Input files: the one reader of every file an option names, and its content digest.

Every option whose value is a file to read (an adjacency matrix, kernel samples, frequency
offsets, a control set) goes through :func:`read_input_file`.  It

* refuses what is not a regular file (a directory, ``/dev/zero``, a FIFO: opened without
  blocking, checked on the open descriptor),
* refuses a file larger than its bound (:data:`MAX_INPUT_BYTES`, or the caller's) before
  reading a byte, and one whose bytes would not fit in memory,
* reads the bytes once and returns them with their SHA-256 (:class:`InputFile`), and
* optionally checks that the bytes still have the SHA-256 a configuration recorded
  (``sha256=``), so a file overwritten between planning and running is refused instead of
  silently mixed in.

Every failure is one :class:`~twistkit.errors.ParameterError` naming the option.  Readers
parse :attr:`InputFile.data` (never the path again), so what is hashed is exactly what is
used; configurations and provenance carry :attr:`InputFile.sha256`.
"""

from __future__ import annotations

import hashlib
import io
import os
import stat
from dataclasses import dataclass, field
from typing import Any

from twistkit.errors import ParameterError
from twistkit.guards import require_memory

__all__ = ["MAX_INPUT_BYTES", "InputFile", "read_input_file", "split_pinned", "pinned"]

#: Largest input file read (bytes): far above any real input (a text file of 10^7 node
#: values is about 250 MB); above it the file is refused before anything is read.
MAX_INPUT_BYTES = 1 << 30

_PIN = "#sha256="

_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISSOCK, "a socket"),
)


@dataclass(frozen=True)
class InputFile:
    """The bytes of one input file and their SHA-256 (:func:`read_input_file`).

    Attributes
    ----------
    name : str
        The option that named the file (the ``ParameterError`` name of every fault).
    path : str
        The path as given.
    data : bytes
        The contents, read once.
    sha256 : str
        SHA-256 (hex) of ``data``.
    """

    name: str
    path: str
    data: bytes = field(repr=False)
    sha256: str

    def text(self, allowed: str) -> str:
        """The contents as UTF-8 text (a ``ParameterError`` for binary data)."""
        try:
            return self.data.decode("utf-8")
        except UnicodeDecodeError:
            raise ParameterError(self.name, self.path, allowed,
                                 "not a text file (binary data)") from None

    def buffer(self) -> io.BytesIO:
        """The contents as a binary file object (for ``numpy.load``, ``zipfile``, ...)."""
        return io.BytesIO(self.data)

    @property
    def digest(self) -> dict[str, str]:
        """``{"sha256": ...}``: the entry a configuration or provenance records."""
        return {"sha256": self.sha256}


def _kind(mode: int) -> str | None:
    """Why a file of this mode is not a regular file (``None`` for a regular file)."""
    if stat.S_ISREG(mode):
        return None
    for test, what in _KINDS:
        if test(mode):
            return what
    return "not a regular file"


def read_input_file(path: Any, name: str, *, allowed: str = "a readable regular file",
                    max_bytes: int = MAX_INPUT_BYTES, sha256: str | None = None) -> InputFile:
    """Read an input file once, with every check of the module docstring.

    Parameters
    ----------
    path : str or path
        The file.
    name : str
        The option naming it (``"omegas"``, ``"adjacency"``, ...).
    allowed : str
        What the option accepts (the ``allowed`` part of the error line).
    max_bytes : int
        Size bound; a larger file is refused before it is read.
    sha256 : str, optional
        The SHA-256 the contents must have (recorded by a configuration).

    Returns
    -------
    InputFile

    Raises
    ------
    ParameterError
        Naming ``name``: missing, not a regular file, too large, unreadable, or changed.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "a.txt"
    >>> _ = p.write_text("abc")
    >>> f = read_input_file(p, "omegas")
    >>> f.data, f.sha256[:16]
    (b'abc', 'ba7816bf8f01cfea')
    >>> read_input_file("/dev/zero", "omegas")  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ParameterError: omegas = '/dev/zero' is not a regular file (a character device) ...
    """
    text = os.fspath(path) if isinstance(path, str | os.PathLike) else None
    if not text or not str(text).strip():
        raise ParameterError(name, path, allowed, "not a file name")
    shown = str(text)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(text, flags)
    except FileNotFoundError:
        raise ParameterError(name, shown, allowed, "not found") from None
    except OSError as err:
        raise ParameterError(name, shown, allowed,
                             f"not readable ({err.strerror or type(err).__name__})") from None
    try:
        info = os.fstat(fd)
        kind = _kind(info.st_mode)
        if kind is not None:
            raise ParameterError(name, shown, allowed, f"not a regular file ({kind})")
        size = int(info.st_size)
        if size > max_bytes:
            raise ParameterError(name, shown, allowed,
                                 f"{size} bytes, larger than the {max_bytes} bytes an input "
                                 "file may have")
        require_memory(name, shown, 2.0 * size, f"reading the {size} bytes of the file")
        chunks = []
        got = 0
        while got <= max_bytes:
            block = os.read(fd, min(1 << 24, max_bytes + 1 - got))
            if not block:
                break
            chunks.append(block)
            got += len(block)
    except OSError as err:
        raise ParameterError(name, shown, allowed,
                             f"not readable ({err.strerror or type(err).__name__})") from None
    finally:
        os.close(fd)
    if got > max_bytes:  # grew while read
        raise ParameterError(name, shown, allowed,
                             f"larger than the {max_bytes} bytes an input file may have")
    data = b"".join(chunks)
    digest = hashlib.sha256(data).hexdigest()
    if sha256 is not None and digest != sha256:
        raise ParameterError(name, shown, f"the contents the configuration recorded "
                             f"(SHA-256 {sha256[:16]}...)", "changed since it was read")
    return InputFile(name, shown, data, digest)


def pinned(path: str, sha256: str) -> str:
    """``PATH#sha256=HEX``: a path with the SHA-256 its contents must have
    (:func:`split_pinned`).

    Examples
    --------
    >>> split_pinned(pinned("ctl.txt", "ab" * 32)) == ("ctl.txt", "ab" * 32)
    True
    """
    return f"{path}{_PIN}{sha256}"


def split_pinned(text: str) -> tuple[str, str | None]:
    """``(PATH, SHA256)`` of a pinned path (:func:`pinned`), ``(text, None)`` otherwise.

    Examples
    --------
    >>> split_pinned("ctl.txt")
    ('ctl.txt', None)
    """
    head, sep, tail = text.rpartition(_PIN)
    if sep and len(tail) == 64 and all(c in "0123456789abcdef" for c in tail):
        return head, tail
    return text, None
