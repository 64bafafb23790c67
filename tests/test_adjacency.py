"""Adjacency files (.npz, .mtx, edge lists): reading, validation, CLI errors."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.io
import scipy.sparse as sp

from twistkit.cli import main
from twistkit.errors import ParameterError
from twistkit.graphs import (
    DenseCoupling,
    SparseCoupling,
    adjacency_coupling,
    make_graph,
    read_adjacency,
    validate_adjacency,
)

SRC = Path(__file__).resolve().parents[1] / "src"


def _matrix(n=12, seed=0):
    rng = np.random.default_rng(seed)
    m = (rng.random((n, n)) < 0.3) * rng.uniform(0.5, 2.0, (n, n))
    return m


def test_npz_and_mtx_roundtrip(tmp_path):
    m = _matrix()
    sp.save_npz(tmp_path / "w.npz", sp.csr_matrix(m))
    scipy.io.mmwrite(str(tmp_path / "w.mtx"), sp.coo_matrix(m))
    for name in ("w.npz", "w.mtx"):
        w = read_adjacency(tmp_path / name, 12)
        np.testing.assert_allclose(w.toarray(), m, rtol=1e-15)
        g = make_graph("adjacency", 12, 0.4, adjacency=str(tmp_path / name))
        np.testing.assert_allclose(g.dense(), m, rtol=1e-15)
        assert g.describe()["source"].endswith(name)


def test_edge_list_formats(tmp_path):
    text = "# a comment\n0 1\n1 2 2.5   # weight\n\n3 3 0.5\n2, 4, 1.5\n4 0 {'weight': 3.0}\n1 0\n"
    f = tmp_path / "g.edgelist"
    f.write_text(text)
    w = read_adjacency(f, 6).toarray()
    ref = np.zeros((6, 6))
    for i, j, x in [(0, 1, 1), (1, 2, 2.5), (2, 4, 1.5), (4, 0, 3.0)]:
        ref[i, j] = ref[j, i] = x
    ref[3, 3] = 0.5
    np.testing.assert_array_equal(w, ref)
    wd = read_adjacency(f, 6, directed=True).toarray()
    assert wd[1, 0] == 1.0 and wd[0, 1] == 1.0  # "0 1" and "1 0" both listed
    assert wd[2, 1] == 2.5 and wd[1, 2] == 0.0  # "1 2" is the edge 1 -> 2, i.e. w_21
    # size inferred when n is not given
    assert read_adjacency(f).shape == (5, 5)


def test_operator_choice_by_structure():
    dense = np.ones((20, 20))
    assert isinstance(adjacency_coupling(dense, 20), DenseCoupling)
    sparse = np.eye(20)
    g = adjacency_coupling(sparse, 20)
    assert isinstance(g, SparseCoupling) and g.circulant
    z = np.exp(1j * np.arange(20.0))
    np.testing.assert_allclose(adjacency_coupling(dense, 20).apply(z), np.full(20, z.mean()),
                               atol=1e-14)


BAD_CASES = {
    "nonsquare.npz": ("npz", np.ones((3, 4)), "not square"),
    "negative.npz": ("npz", -np.eye(5), "negative"),
    "nan.mtx": ("mtx", np.where(np.eye(5) > 0, np.nan, 0.0) + np.diag(np.ones(4), 1), "finite"),
    "wrong_n.mtx": ("mtx", np.eye(7), "size 7"),
    "nonsquare.mtx": ("mtx", np.ones((2, 5)), "not square"),
    "garbage.npz": ("raw", b"this is not a zip file", "npz"),
    "garbage.mtx": ("raw", b"%%MatrixMarket nonsense\n1 2\n", "Matrix Market"),
    "garbage.txt": ("raw", b"hello world and more words\n", "line 1"),
    "binary.txt": ("raw", b"\xff\xfe\x00\x81\x90", "binary"),
    "labels.txt": ("raw", b"a b\n", "non-integer"),
    "float_labels.txt": ("raw", b"0 1\n1.5 2\n", "non-integer"),
    "too_big.txt": ("raw", b"0 1\n1 5\n", "node 5"),
    "neg_label.txt": ("raw", b"-1 2\n", "negative node"),
    "neg_weight.txt": ("raw", b"0 1 -2\n", "negative"),
    "nan_weight.txt": ("raw", b"0 1 nan\n", "finite"),
    "bad_weight.txt": ("raw", b"0 1 heavy\n", "non-numeric"),
    "empty.txt": ("raw", b"# only a comment\n\n", "empty"),
    "conflict.txt": ("raw", b"0 1 1\n1 0 2\n", "different weights"),
    "fields.txt": ("raw", b"0 1 2 3\n", "line 1"),
    "baddict.txt": ("raw", b"0 1 {'weight': \n", "malformed"),
}


@pytest.mark.parametrize("name", sorted(BAD_CASES))
def test_malformed_files(tmp_path, name):
    kind, data, msg = BAD_CASES[name]
    path = tmp_path / name
    if kind == "npz":
        sp.save_npz(path, sp.csr_matrix(data))
    elif kind == "mtx":
        scipy.io.mmwrite(str(path), data)
    else:
        path.write_bytes(data)
    with pytest.raises(ParameterError, match="adjacency") as err:
        read_adjacency(path, 5)
    assert msg in str(err.value)
    assert "\n" not in str(err.value)


def test_missing_file_and_matrix_validation(tmp_path):
    with pytest.raises(ParameterError, match="not found"):
        read_adjacency(tmp_path / "nope.npz", 5)
    with pytest.raises(ParameterError, match="negative"):
        validate_adjacency(-np.ones((3, 3)))
    with pytest.raises(ParameterError, match="size 3 but n = 4"):
        adjacency_coupling(np.ones((3, 3)), 4)
    with pytest.raises(ParameterError, match="finite"):
        validate_adjacency(np.array([[np.inf, 0], [0, 1.0]]))


def test_cli_adjacency(tmp_path, capsys):
    import json

    n = 30
    ring = make_graph("ring", n, 0.2).dense()
    sp.save_npz(tmp_path / "ring.npz", sp.csr_matrix(ring))
    argv = ["simulate", "--n", str(n), "--kappa", "0.2", "--b1", "0.3", "--t-end", "5",
            "--json"]
    assert main([*argv, "--adjacency", str(tmp_path / "ring.npz")]) == 0
    a = json.loads(capsys.readouterr().out)
    assert main(argv) == 0
    b = json.loads(capsys.readouterr().out)
    # the ring read back from a file is the same circulant graph: same exact target
    assert a["target_residual"] < 1e-14
    assert a["max_deviation"] == pytest.approx(b["max_deviation"], rel=1e-6, abs=1e-12)
    # size mismatch, conflicting flags: one line, exit 2
    for extra in (["--n", "31"], ["--graph", "ring"]):
        rc = main([*argv, "--adjacency", str(tmp_path / "ring.npz"), *extra])
        err = capsys.readouterr().err
        assert rc == 2 and err.count("\n") == 1 and "error" in err


def test_cli_bad_file_subprocess(tmp_path):
    bad = tmp_path / "bad.txt"
    bad.write_text("0 1\nthis is garbage\n")
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    proc = subprocess.run(
        [sys.executable, "-m", "twistkit", "simulate", "--adjacency", str(bad), "--n", "10",
         "--t-end", "1"], capture_output=True, text=True, env=env, timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "--adjacency" in proc.stderr and "line 2" in proc.stderr


def test_adjacency_too_strong_is_refused_naming_it(tmp_path):
    """Weights whose mean coupling (1/n) sum_j w_kj overflows or exceeds MAX_COUPLING."""
    from twistkit.graphs.couplings import MAX_COUPLING

    ring = make_graph("ring", 12, 1 / 12).dense()
    for scale in (1e308, 1e200, 10 * MAX_COUPLING):
        sp.save_npz(tmp_path / "w.npz", sp.csr_matrix(ring * scale))
        with pytest.raises(ParameterError, match="too strong") as err:
            read_adjacency(tmp_path / "w.npz", 12)
        assert err.value.name == "adjacency"
    assert validate_adjacency(ring * MAX_COUPLING).nnz == 36  # mean 3/12 of the bound
