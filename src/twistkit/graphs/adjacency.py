"""Weight matrices and adjacency files as couplings.

:func:`read_adjacency` reads a SciPy sparse ``.npz`` (:func:`scipy.sparse.save_npz`), a
Matrix Market ``.mtx`` file, or an edge list in the format of NetworkX's
``write_edgelist``: one edge per line ``i j [w]`` (or ``i j {'weight': w}``), ``#``
comments, 0-based integer node labels, undirected unless ``directed=True`` (then ``i j``
is the edge ``i -> j``, i.e. ``w_ji``).  Matrices are read as ``W[k, j] = w_kj``.  Every
reader validates: square, size ``n``, finite, real, non-negative, indices in range, mean
coupling ``(1/n) sum_j w_kj`` at most :data:`~twistkit.graphs.couplings.MAX_COUPLING`; the size
an ``.npz`` or ``.mtx`` header declares is checked before the matrix is read.  Files are
read once, by :func:`twistkit.inputs.read_input_file` (a regular file, at most
:data:`MAX_ADJACENCY_BYTES`), and parsed from those bytes; the couplings of files record the
bytes' SHA-256.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path
from typing import Any

import numpy as np

from twistkit.errors import ParameterError
from twistkit.graphs.couplings import MAX_COUPLING, Coupling, DenseCoupling, SparseCoupling
from twistkit.guards import require_memory
from twistkit.inputs import read_input_file

__all__ = ["read_adjacency", "read_adjacency_file", "adjacency_file_digest",
           "validate_adjacency", "adjacency_coupling", "coupling_from_matrix",
           "MAX_ADJACENCY_BYTES"]

#: Largest adjacency file read (bytes); larger files are refused before they are read.  An
#: edge list of 10^8 edges is a few GB; the matrix must also fit in memory (checked).
MAX_ADJACENCY_BYTES = 1 << 34


# --------------------------------------------------------------------------- adjacency
def _bad(path: Any, reason: str) -> ParameterError:
    return ParameterError(
        "adjacency", str(path), "a square, finite, non-negative n x n weight matrix in a .npz, "
        ".mtx or edge-list file", reason.replace(";", ","),
    )


def validate_adjacency(w: Any, n: int | None = None, source: Any = "matrix"):
    """Check a weight matrix (square, size ``n``, finite, ``>= 0``); return it as CSR."""
    import scipy.sparse as sp

    data = w.data if sp.issparse(w) else np.asarray(w)
    if np.iscomplexobj(data):
        if np.any(np.imag(data) != 0):
            raise _bad(source, "complex (weights must be real)")
        w = w.real if sp.issparse(w) else np.real(data)
    if not sp.issparse(w) and np.asarray(w).dtype.kind not in "biuf":
        raise _bad(source, f"not a numeric matrix (dtype {np.asarray(w).dtype})")
    try:
        m = sp.csr_matrix(w, dtype=float) if not sp.issparse(w) else w.tocsr().astype(float)
        m.check_format(full_check=True)  # column indices in range, consistent row pointers
    except (TypeError, ValueError) as err:
        raise _bad(source, f"not a valid matrix ({str(err)[:80]})") from None
    if m.ndim != 2 or m.shape[0] != m.shape[1]:
        raise _bad(source, f"not square (shape {m.shape[0]} x {m.shape[1]})")
    if n is not None and m.shape[0] != n:
        raise _bad(source, f"of size {m.shape[0]} but n = {n}")
    if not np.all(np.isfinite(m.data)):
        raise _bad(source, "not finite (NaN or inf weights)")
    if m.data.size and m.data.min() < 0:
        raise _bad(source, f"negative (min weight {m.data.min():g})")
    if m.shape[0]:
        with np.errstate(over="ignore", invalid="ignore"):
            mean = np.asarray(m.sum(axis=1), dtype=float).ravel() / m.shape[0]
        top = float(np.max(mean))
        if not top <= MAX_COUPLING:
            raise _bad(source, f"too strong (largest mean coupling (1/n) sum_j w_kj = {top:.3g}"
                       f", above {MAX_COUPLING:.0e}: the phases would turn faster than double "
                       "precision resolves)")
    m.sum_duplicates()
    m.eliminate_zeros()
    return m


_SPLIT = re.compile(r"[\s,]+")

#: What ``adjacency`` accepts (the ``allowed`` part of its errors).
_ALLOWED = "an existing .npz, .mtx or edge-list file"


def _read_edge_list(text: str, path: Any, n: int | None, directed: bool):
    import scipy.sparse as sp

    rows, cols, vals = [], [], []
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        weight: Any = 1.0
        if "{" in line:
            head, _, data = line.partition("{")
            try:
                attrs = ast.literal_eval("{" + data)
            except (ValueError, SyntaxError):
                raise _bad(path, f"malformed edge data on line {lineno}") from None
            if not isinstance(attrs, dict):
                raise _bad(path, f"malformed edge data on line {lineno}")
            weight = attrs.get("weight", 1.0)
            tokens = _SPLIT.split(head.strip())
            if len(tokens) != 2:
                raise _bad(path, f"line {lineno} is not 'i j [w]'")
        else:
            tokens = _SPLIT.split(line)
            if len(tokens) not in (2, 3):
                raise _bad(path, f"line {lineno} is not 'i j [w]'")
            if len(tokens) == 3:
                weight = tokens[2]
        try:
            i, j = int(tokens[0]), int(tokens[1])
        except ValueError:
            raise _bad(path, f"line {lineno} has non-integer node labels") from None
        try:
            weight = float(weight)
        except (TypeError, ValueError):
            raise _bad(path, f"line {lineno} has a non-numeric weight") from None
        if i < 0 or j < 0:
            raise _bad(path, f"line {lineno} has a negative node label (labels are 0-based)")
        if n is not None and max(i, j) >= n:
            raise _bad(path, f"line {lineno} has node {max(i, j)} >= n = {n} (labels 0..n-1)")
        # "i j" is the edge i -> j, i.e. the weight w_ji (row j receives from column i).
        rows.append(j)
        cols.append(i)
        vals.append(weight)
        if not directed and i != j:
            rows.append(i)
            cols.append(j)
            vals.append(weight)
    if not rows:
        raise _bad(path, "an empty edge list")
    size = n if n is not None else max(max(rows), max(cols)) + 1
    r, c, v = np.array(rows), np.array(cols), np.array(vals, dtype=float)
    # A repeated edge (e.g. both directions of an undirected edge) must agree on its weight.
    key = r * size + c
    order = np.lexsort((v, key))
    k_s, v_s = key[order], v[order]
    same = k_s[1:] == k_s[:-1]
    if np.any(same & (v_s[1:] != v_s[:-1]) & ~(np.isnan(v_s[1:]) & np.isnan(v_s[:-1]))):
        raise _bad(path, "listing an edge twice with different weights")
    keep = np.concatenate([[True], ~same])
    r, c, v = r[order][keep], c[order][keep], v_s[keep]
    return sp.csr_matrix((v, (r, c)), shape=(size, size))


def _npz_headers(source: Any) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """Shapes and dtypes of the arrays of an ``.npz`` file (a path or a binary file object),
    read from the headers only."""
    import zipfile

    out = {}
    with zipfile.ZipFile(source) as zf:
        for name in zf.namelist():
            with zf.open(name) as fh:
                version = np.lib.format.read_magic(fh)
                if version == (1, 0):
                    shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
                else:
                    shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
            out[name.removesuffix(".npy")] = (shape, dtype)
    return out


def check_header(source: Any, suffix: str, n: int | None, path: Any = None) -> None:
    """Check the size a ``.npz`` / ``.mtx`` file declares before anything is allocated.

    ``source`` is the file (a path or a binary file object of its bytes; ``path`` names it
    in messages).  The declared size must be ``n`` (when given) and the arrays must fit in
    memory (:func:`twistkit.guards.require_memory`): a header claiming 10^9 nodes is refused
    without reading the matrix.  Edge lists are sized by their contents, read line by line.
    """
    import scipy.io

    path = source if path is None else path
    if suffix == ".npz":
        try:
            heads = _npz_headers(source)
            if hasattr(source, "seek"):
                source.seek(0)
            with np.load(source, allow_pickle=False) as z:
                shape = tuple(int(v) for v in z["shape"]) if "shape" in heads else None
        except Exception:  # noqa: BLE001 - any reader failure means a bad file
            raise _bad(path, "not a SciPy sparse .npz file (scipy.sparse.save_npz)") from None
        if shape is None or len(shape) != 2:
            raise _bad(path, "not a SciPy sparse .npz file (no 2-d shape)")
        nbytes = float(sum(int(np.prod(sh)) * dt.itemsize for sh, dt in heads.values()))
        for name in ("data",):
            if name in heads and heads[name][1].kind == "c":
                raise _bad(path, "complex (weights must be real)")
    elif suffix == ".mtx":
        try:
            rows, cols, entries, _fmt, field, _sym = scipy.io.mminfo(source)
        except Exception:  # noqa: BLE001
            raise _bad(path, "not a valid Matrix Market file") from None
        if field == "complex":
            raise _bad(path, "complex (weights must be real)")
        shape = (int(rows), int(cols))
        nbytes = 24.0 * (int(entries) if _fmt == "coordinate" else rows * cols)
    else:
        return
    if hasattr(source, "seek"):
        source.seek(0)
    if shape[0] != shape[1]:
        raise _bad(path, f"not square (shape {shape[0]} x {shape[1]})")
    if n is not None and shape[0] != n:
        raise _bad(path, f"of size {shape[0]} but n = {n}")
    # the CSR form: row pointers and, per entry, value and column index (twice while built)
    require_memory("adjacency", str(path), 2.0 * nbytes + 16.0 * (shape[0] + 1),
                   f"the {shape[0]} x {shape[0]} matrix of {Path(str(path)).name}")


def adjacency_file_digest(path: Any) -> str:
    """SHA-256 of an adjacency file's contents, read by :func:`twistkit.inputs.read_input_file`
    (what :class:`~twistkit.graphs.GraphSpec` records and its builds check)."""
    return read_input_file(path, "adjacency", allowed=_ALLOWED,
                           max_bytes=MAX_ADJACENCY_BYTES).sha256


def read_adjacency_file(path: Any, n: int | None = None, *, directed: bool = False,
                        sha256: str | None = None):
    """:func:`read_adjacency` and the SHA-256 of the bytes it parsed: ``(matrix, sha256)``.

    ``sha256``: the digest the contents must have (a configuration's), else refused.
    """
    import scipy.io
    import scipy.sparse as sp

    f = read_input_file(path, "adjacency", allowed=_ALLOWED, max_bytes=MAX_ADJACENCY_BYTES,
                        sha256=sha256)
    suffix = Path(f.path).suffix.lower()
    buf = f.buffer()
    check_header(buf, suffix, n, f.path)
    if suffix == ".npz":
        try:
            w = sp.load_npz(buf)
        except Exception:  # noqa: BLE001 - any reader failure means a bad file
            raise _bad(f.path, "not a SciPy sparse .npz file (scipy.sparse.save_npz)") from None
    elif suffix == ".mtx":
        try:
            w = scipy.io.mmread(buf)
        except Exception:  # noqa: BLE001
            raise _bad(f.path, "not a valid Matrix Market file") from None
    else:
        try:
            text = f.data.decode("utf-8")
        except UnicodeDecodeError:
            raise _bad(f.path, "not a text edge list (binary data)") from None
        w = _read_edge_list(text, f.path, n, directed)
    return validate_adjacency(w, n, f.path), f.sha256


def read_adjacency(path: Any, n: int | None = None, *, directed: bool = False):
    """Read and validate a weight matrix from ``path`` (see the module docstring).

    The file is read once by :func:`twistkit.inputs.read_input_file` (a regular file of at
    most :data:`MAX_ADJACENCY_BYTES`).

    Parameters
    ----------
    path : str or path
        A SciPy sparse ``.npz``, a Matrix Market ``.mtx`` or an edge list (any other suffix).
    n : int, optional
        Expected number of nodes (required for edge lists whose last nodes have no edge).
    directed : bool
        Edge lists only: ``i j`` is the edge ``i -> j`` (``w_ji``) instead of undirected.

    Returns
    -------
    scipy.sparse.csr_matrix
        ``W[k, j] = w_kj``, validated by :func:`validate_adjacency`.

    Raises
    ------
    ParameterError
        If the file is missing, not a regular file, too large, unreadable, not square, not
        of size ``n``, or has non-finite or negative weights.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "triangle.txt"
    ...     _ = path.write_text("0 1\\n1 2 2.5\\n# a comment\\n2 0\\n")
    ...     w = read_adjacency(path, 3)
    >>> w.toarray().tolist()
    [[0.0, 1.0, 1.0], [1.0, 0.0, 2.5], [1.0, 2.5, 0.0]]
    """
    return read_adjacency_file(path, n, directed=directed)[0]


def coupling_from_matrix(w: Any, *, kind: str = "adjacency", info: dict | None = None) -> Coupling:
    """The operator for a weight matrix, chosen by structure.

    Dense (more than a quarter of the entries non-zero, ``n <= 8192``): BLAS products
    (:class:`~twistkit.graphs.DenseCoupling`); otherwise O(nnz) CSR products
    (:class:`~twistkit.graphs.SparseCoupling`).
    """
    m = validate_adjacency(w)
    n = m.shape[0]
    if m.nnz > n * n / 4 and n <= 8192:
        dense = DenseCoupling(m.toarray())
        dense.kind = kind
        dense.info = dict(info or {})
        return dense
    return SparseCoupling(m, kind=kind, info=info)


def adjacency_coupling(adjacency: Any, n: int, *, sha256: str | None = None) -> Coupling:
    """Coupling for ``--adjacency``: a file path, an array or a SciPy sparse matrix.

    A file's ``describe()`` holds its path and the SHA-256 of the bytes read; ``sha256``: the
    digest its contents must have (:class:`~twistkit.graphs.GraphSpec` records it).
    """
    if isinstance(adjacency, str | Path):
        m, digest = read_adjacency_file(adjacency, n, sha256=sha256)
        info = {"source": str(adjacency), "sha256": digest}
    else:
        m = validate_adjacency(adjacency, n)
        info = {"source": "matrix"}
    return coupling_from_matrix(m, kind="adjacency", info=info)
