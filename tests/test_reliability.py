"""Reliability: one test per class of defect that docs/reliability.md lists."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from twistkit import Params, RunSettings
from twistkit.experiments.sweep import SweepStoreError, plan_sweep
from twistkit.experiments.sweep.store import open_store
from twistkit.graphs import GraphSpec
from twistkit.models.spec import ModelSpec


def _ring_npz(path: Path, n: int, complete: bool = False) -> Path:
    w = np.ones((n, n)) - np.eye(n) if complete else np.zeros((n, n))
    if not complete:
        for k in range(n):
            w[k, (k + 1) % n] = w[k, (k - 1) % n] = 1.0
    sp.save_npz(path, sp.csr_matrix(w))
    return path


# ---------------------------------------------------------------- inputs keyed by contents
def test_store_keys_adjacency_by_contents(tmp_path):
    adj = _ring_npz(tmp_path / "w.npz", 12)
    model = ModelSpec("km", GraphSpec("adjacency", adjacency=str(adj)))
    base = Params(n=12, q=1, kappa=0.25)
    plan = plan_sweep(base, RunSettings(t_end=20), {"b1": [0.1, 0.2]}, model)
    assert "sha256" in plan.config["inputs"]["adjacency"]
    store = tmp_path / "s"
    open_store(store, plan)
    again = plan_sweep(base, RunSettings(t_end=20), {"b1": [0.1, 0.2]}, model)
    assert again.config_hash == plan.config_hash
    open_store(store, again)  # the same contents: accepted
    _ring_npz(adj, 12, complete=True)  # overwritten under the same name
    changed = plan_sweep(base, RunSettings(t_end=20), {"b1": [0.1, 0.2]}, model)
    assert changed.config_hash != plan.config_hash
    with pytest.raises(SweepStoreError, match="inputs"):
        open_store(store, changed)


def test_store_keys_kernel_file_by_contents(tmp_path):
    kf = tmp_path / "k.txt"
    kf.write_text("1\n0.5\n0.2\n")
    model = ModelSpec("km", "ring", kernel=f"file:{kf}")
    base = Params(n=16, q=1, kappa=0.25)
    plan = plan_sweep(base, RunSettings(t_end=20), {"b1": [0.1]}, model)
    kf.write_text("1\n0.9\n0.2\n")
    changed = plan_sweep(base, RunSettings(t_end=20), {"b1": [0.1]}, model)
    assert changed.config["inputs"]["kernel_file"] != plan.config["inputs"]["kernel_file"]
    assert changed.config_hash != plan.config_hash


def test_store_without_input_files_keeps_its_hash():
    plan = plan_sweep(Params(n=12, q=1, kappa=0.25), RunSettings(t_end=20), {"b1": [0.1]})
    assert "inputs" not in plan.config


# ---------------------------------------------------------------- input files: one reader
def test_input_reader_refuses_what_is_not_a_regular_file_of_bounded_size(tmp_path):
    from twistkit.errors import ParameterError
    from twistkit.inputs import read_input_file

    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    big = tmp_path / "big.txt"
    with open(big, "wb") as fh:  # sparse: no disk is used
        fh.truncate(1025)
    for path, reason in [("/dev/zero", "character device"), (tmp_path, "a directory"),
                         (fifo, "a FIFO"), (tmp_path / "none.txt", "not found"),
                         (big, "larger than the 1024 bytes")]:
        with pytest.raises(ParameterError, match=reason) as err:
            read_input_file(path, "omegas", max_bytes=1024)
        assert err.value.name == "omegas"
    ok = tmp_path / "a.txt"
    ok.write_bytes(b"0.1 0.2")
    f = read_input_file(ok, "omegas")
    assert f.data == b"0.1 0.2" and read_input_file(ok, "omegas", sha256=f.sha256) == f
    ok.write_bytes(b"0.1 0.3")
    with pytest.raises(ParameterError, match="changed since it was read"):
        read_input_file(ok, "omegas", sha256=f.sha256)


def _parsers():
    import argparse

    from twistkit.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


def _input_file_options() -> dict[str, set[str]]:
    """Every option (of every subcommand) whose value is a path that is read, from the
    parsers: a FILE, PATH or DIR metavar, ``file:PATH`` in the help, or a positional file,
    less the declared outputs and the options that say they write."""
    found: dict[str, set[str]] = {}
    for cmd, p in _parsers().items():
        outputs = p.get_default("_outputs") or {}
        for act in p._actions:
            if act.dest in outputs or act.dest == "help":
                continue
            meta, text = str(act.metavar or act.dest).upper(), act.help or ""
            if not (any(w in meta for w in ("FILE", "PATH", "DIR")) or "file:PATH" in text):
                continue
            if text.startswith("write"):
                continue
            flag = act.option_strings[0] if act.option_strings else act.dest
            found.setdefault(flag, set()).add(cmd)
    return found


#: Options that give a model input files, and (value, old contents, new contents).  Each
#: enters the configuration by its contents.  ``--kernel file:PATH`` is the kernel-file
#: form of ``--kernel`` (the description a store keeps).
_RING = "ring"
CONFIG_INPUTS = {
    "--adjacency": ("{path}.npz", _RING, "complete"),
    "--kernel-file": ("{path}.txt", "1\n0.5\n0.2\n", "1\n0.9\n0.2\n"),
    "--kernel": ("file:{path}.txt", "1\n0.5\n0.2\n", "1\n0.9\n0.2\n"),
    "--omegas": ("{path}.txt", " ".join(["0.01"] * 12), " ".join(["0.02"] * 12)),
    "--controlled": ("file:{path}.txt", "1 3 5", "2 4"),
    "--init": ("file:{path}.txt", " ".join(["0.1"] * 12), " ".join(["0.2"] * 12)),
}
#: Options that read a path but give no model input: a figure's data (a trajectory, a
#: sweep store to overlay) and the address of a Dask scheduler.
OTHER_INPUTS = {"file", "--overlay-sweep", "--scheduler"}


def _write_input(path: Path, contents: str) -> None:
    if path.suffix == ".npz":
        _ring_npz(path, 12, complete=contents == "complete")
    else:
        path.write_text(contents)


def _sweep_plan(argv: list[str]):
    """The plan ``twistkit sweep ARGV`` would run (its configuration hash), without running."""
    from twistkit.cli.common import model_spec_from_args, params_from_args, settings_from_args
    from twistkit.cli.sweep import steady_from_args
    from twistkit.experiments.sweep import parse_grid

    args = _parsers()["sweep"].parse_args(argv)
    grid = dict(parse_grid(spec) for spec in args.grid)
    return plan_sweep(params_from_args(args), settings_from_args(args), grid,
                      model_spec_from_args(args), steady_from_args(args))


def test_every_input_file_option_is_known():
    found = _input_file_options()
    assert set(found) - OTHER_INPUTS <= set(CONFIG_INPUTS), found
    assert {"--adjacency", "--kernel-file", "--omegas", "--controlled"} <= set(found)


@pytest.mark.parametrize("flag", sorted(CONFIG_INPUTS))
def test_input_file_contents_key_the_sweep_configuration(flag, tmp_path):
    """Changing an input file's contents changes the configuration hash; the same contents
    give the same hash; a plan made before the change refuses the changed file."""
    form, old, new = CONFIG_INPUTS[flag]
    value = form.format(path=tmp_path / "input")
    path = Path(value.removeprefix("file:"))
    argv = ["--n", "12", "--kappa", "1/12", "--t-end", "20", "--grid", "b1=0.2,0.4",
            "--out", str(tmp_path / "s"), flag, value]
    _write_input(path, old)
    first = _sweep_plan(argv)
    assert _sweep_plan(argv).config_hash == first.config_hash
    _write_input(path, new)
    assert _sweep_plan(argv).config_hash != first.config_hash
    from twistkit.errors import ParameterError

    if flag in ("--adjacency", "--controlled"):  # read again at each build: checked
        with pytest.raises(ParameterError, match="changed since it was read"):
            first.models[0].build(first.params[0])


_REQUIRED = {"sweep": ["--grid", "b1=0.1,0.2"], "bifurcation": ["--b1", "0.1:0.2:2"],
             "continue": ["--to", "0.3"], "map": ["--x", "b1=0.1:0.5", "--y", "b3=0:1"],
             "design": ["--margin", "0.1", "--basin-min", "0.5"]}


def _cases():
    found = _input_file_options()
    for flag in sorted(CONFIG_INPUTS):
        for cmd in sorted(found.get(flag, found.get("--kernel-file", set()))
                          if flag == "--kernel" else found.get(flag, ())):
            yield cmd, flag


@pytest.mark.parametrize("cmd, flag", list(_cases()))
def test_input_file_options_refuse_devices_and_huge_files(cmd, flag, tmp_path, capsys):
    """Every input-file option of every subcommand: /dev/zero and a file over the bound are
    refused with one line naming the option, and nothing is written."""
    from twistkit.cli import main
    from twistkit.inputs import MAX_INPUT_BYTES

    form = CONFIG_INPUTS[flag][0]
    big = tmp_path / "big.txt"
    with open(big, "wb") as fh:  # sparse: no disk is used
        fh.truncate((1 << 34) + 1 if flag == "--adjacency" else MAX_INPUT_BYTES + 1)
    out = ["--out", str(tmp_path / "o")] if cmd in ("sweep", "bifurcation") else []
    for target, reason in (("/dev/zero", "not a regular file"), (str(big), "larger than")):
        value = form.replace("{path}.npz", target).replace("{path}.txt", target)
        rc = main([cmd, *_REQUIRED.get(cmd, []), *out, flag, value])
        err = capsys.readouterr().err.strip().splitlines()
        shown = "--kernel-file" if flag == "--kernel-file" else flag
        assert rc == 2 and len(err) == 1 and reason in err[0], (cmd, flag, err)
        assert f"error: {shown}:" in err[0] or f"error: {flag}:" in err[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.txt"]


# ---------------------------------------------------------------- damaged point files
def _small_sweep(out: Path, save_final: bool = False):
    from twistkit import run_sweep
    from twistkit.experiments.cluster import Execution

    return run_sweep(Params(n=24, q=1, kappa=0.3, b1=0.3, b3=0.5), RunSettings(t_end=20),
                     {"b1": [0.2, 0.3, 0.4, 0.5, 0.6, 0.7]}, out, save_final=save_final,
                     execution=Execution(processes=False, workers=1, progress=False))


DAMAGE = {
    1: b"\xff\xfe not utf-8",
    2: b'{"index": 2}',
    3: b"[1, 2]",
    4: b"null",
}


def test_damaged_points_are_recomputed_not_used(tmp_path):
    from twistkit import open_sweep

    out = tmp_path / "s"
    first = _small_sweep(out, save_final=True)
    good = first.dataset["max_deviation"].values.copy()
    pts = out / "points"
    for i, data in DAMAGE.items():
        (pts / f"p{i:07d}.json").write_bytes(data)
    rec = json.loads((pts / "p0000005.json").read_text())
    rec["r"] = "abc"
    (pts / "p0000005.json").write_text(json.dumps(rec))
    # a valid-looking but altered record: caught by its checksum
    rec0 = json.loads((pts / "p0000000.json").read_text())
    rec0["max_deviation"] = 0.579
    (pts / "p0000000.json").write_text(json.dumps(rec0))
    np.save(pts / "p0000000.npy", np.zeros(3))  # wrong shape
    (pts / "p0000006.json").mkdir()  # not a point of the grid, ignored
    with pytest.warns(UserWarning, match="damaged point record"):
        again = _small_sweep(out, save_final=True)
    assert again.stats["computed"] == 6
    np.testing.assert_allclose(again.dataset["max_deviation"].values, good, rtol=1e-6, atol=0)
    # a directory in a point's place, and a partial store, open without raising
    (pts / "p0000004.json").unlink()
    (pts / "p0000004.json").mkdir()
    (out / "dataset.zarr").rename(tmp_path / "old.zarr")
    with pytest.warns(UserWarning, match="damaged"):
        ds = open_sweep(out)
    assert list(ds["status"].values).count("missing") == 1
    assert ds.attrs["complete"] == 0


def test_truncated_final_state_is_recomputed(tmp_path):
    out = tmp_path / "s"
    _small_sweep(out, save_final=True)
    npy = out / "points" / "p0000002.npy"
    npy.write_bytes(npy.read_bytes()[:40])
    with pytest.warns(UserWarning, match="final state"):
        again = _small_sweep(out, save_final=True)
    assert again.stats["computed"] == 1
    assert np.all(np.isfinite(again.dataset["v_final"].values))


# ---------------------------------------------------------------- tiny kappa
@pytest.mark.parametrize("kappa", [1e-9, 1e-300])
def test_theory_refuses_unresolvable_kappa(kappa):
    from twistkit.errors import ParameterError
    from twistkit.theory import analyse

    with pytest.raises(ParameterError, match="kappa"):
        analyse(1, kappa, 0.0, 0.0)


def test_theory_kappa_threshold_keeps_digits():
    """Independent route: just above the threshold the Galerkin beta still agrees."""
    from twistkit.theory import analyse
    from twistkit.theory.normal_form import _KAPPA_RESOLVED

    out = analyse(1, 1.5 * _KAPPA_RESOLVED, 0.0, 0.0)
    assert out["beta_rel_diff"] < 1e-2


# ---------------------------------------------------------------- output locations
@pytest.mark.parametrize("kind, path, reason", [
    ("file", "/proc/x.nc", "not writable"),
    ("dir", "/proc/rep", "not writable"),
    ("dir", "/etc/hostname/s", "not a directory"),
    ("dir", "/etc/hostname", "not a directory"),
    ("file", "/tmp", "a directory"),
])
def test_output_path_refused_before_computing(kind, path, reason):
    from twistkit.io import output_path_problem

    assert reason in output_path_problem(path, kind)


def test_output_path_check_leaves_nothing(tmp_path):
    from twistkit.io import output_path_problem

    assert output_path_problem(tmp_path / "a" / "b" / "x.nc") is None
    assert output_path_problem(tmp_path, "dir") is None
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------- exact integer grids
@pytest.mark.parametrize("spec", ["seed=9223372036854775807,0", "seed=0:1e19:3",
                                  "n=50.7,60", "q=1.9"])
def test_integer_grid_values_exact_or_refused(spec):
    from twistkit.errors import ParameterError
    from twistkit.experiments.sweep import parse_grid

    with pytest.raises(ParameterError):
        parse_grid(spec)


def test_integer_grid_values_kept_exactly():
    from twistkit.experiments.sweep import parse_grid
    from twistkit.experiments.sweep.grid import INT_LIMIT, axis_values

    assert parse_grid(f"seed={INT_LIMIT},0")[1].tolist() == [INT_LIMIT, 0]
    assert axis_values("seed", [INT_LIMIT - 1, 3]).tolist() == [INT_LIMIT - 1, 3]


# ---------------------------------------------------------------- stale temporaries
def _dead_pid(start: int = 2**22 + 12345) -> int:
    """A process id with no process (above pid_max on default kernels)."""
    dead = start
    while True:
        try:
            os.kill(dead, 0)
            dead += 1
        except ProcessLookupError:
            return dead


def test_next_write_removes_temporaries_of_killed_writers(tmp_path):
    from twistkit.io import write_text_atomic

    dead = _dead_pid()
    stale = tmp_path / f".x.txt.{dead}-abcd.tmp"
    live = tmp_path / f".x.txt.{os.getpid()}-efgh.tmp"
    young = tmp_path / f".x.txt.{dead}-ijkl.tmp"
    other = tmp_path / f".y.txt.{dead}-mnop.tmp"
    for p in (stale, live, young, other):
        p.write_bytes(b"partial")
    old = os.stat(stale).st_mtime - 3600
    for p in (stale, live, other):
        os.utime(p, (old, old))
    write_text_atomic(tmp_path / "x.txt", "done")
    assert not stale.exists()  # writer gone, old: removed
    assert live.exists() and young.exists() and other.exists()
    assert (tmp_path / "x.txt").read_text() == "done"


# ---------------------------------------------------------------- runaway integrations
def _ring_problem(n, **kw):
    from twistkit.models.spec import ModelSpec

    p = Params(n=n, q=1, kappa=0.4, **kw)
    prob = ModelSpec("km", "ring").build(p)
    return prob, prob.initial_deviation(0)


@pytest.mark.parametrize("method", ["dop853-numba", "DOP853", "RK45"])
def test_stiff_problem_stops_with_advice(method):
    from twistkit.solve.integrate import integrate
    from twistkit.solve.solution import Status

    prob, y0 = _ring_problem(60, b1=1e12, b3=0.5)
    sol = integrate(prob, y0, np.array([0.0, 10.0]), RunSettings(t_end=10, method=method))
    assert sol.status is Status.STIFF
    assert "stiff" in sol.message and "Radau" in sol.message
    assert sol.nfev < 1e5  # stopped early, not after max_steps


@pytest.mark.parametrize("method", ["dop853-numba", "DOP853"])
def test_step_limit_gives_its_status(method):
    from twistkit.solve.integrate import integrate
    from twistkit.solve.solution import Status

    prob, y0 = _ring_problem(30, b1=0.3)
    # the transient is accuracy-limited (h ~ 0.4): 50 time units need > 100 steps
    settings = RunSettings(t_end=50, save_every=10, method=method, max_steps=30)
    sol = integrate(prob, y0, settings.t_eval(), settings)
    assert sol.status is Status.MAX_STEPS
    assert "max_steps = 30" in sol.message
    assert sol.nfev <= 30 * 13 + 20


@pytest.mark.parametrize("method", ["dop853-numba", "DOP853"])
def test_relaxing_run_is_not_called_stiff(method):
    """A run relaxing onto an attracting state is stability-limited but cheap: it goes on."""
    from twistkit.solve.integrate import integrate
    from twistkit.solve.solution import Status

    prob, y0 = _ring_problem(30, b1=0.3, b3=0.5)
    settings = RunSettings(t_end=3e4, save_every=1e4, method=method)
    sol = integrate(prob, y0, settings.t_eval(), settings)
    assert sol.status is Status.SUCCESS
    assert sol.t[-1] == 3e4


def test_step_size_bound_refused_up_front():
    from twistkit.errors import ParameterError

    with pytest.raises(ParameterError, match="max_step"):
        RunSettings(t_end=200, max_step=1e-7)
    assert "max_steps" not in RunSettings().to_dict()  # default: store hashes unchanged
    assert RunSettings(max_steps=10).to_dict()["max_steps"] == 10


# ---------------------------------------------------------------- memory estimates
def test_memory_refusal_names_need_and_availability():
    from twistkit.errors import ParameterError
    from twistkit.guards import available_memory, require_memory

    avail = available_memory()
    assert avail is not None and avail > 0
    require_memory("n", 10, 1e3, "x")  # fits: nothing happens
    with pytest.raises(ParameterError, match=r"needs about .*available"):
        require_memory("n", 10**12, 10.0 * avail, "the problem")


@pytest.mark.parametrize("model, size", [("km", "n"), ("cl", "modes")])
def test_huge_problem_refused_before_allocating(model, size):
    from twistkit.errors import ParameterError

    spec = ModelSpec(model, "ring", 10**12 if model == "cl" else 256)
    p = Params(n=10**12 if model == "km" else 1000, q=1, kappa=0.4)
    with pytest.raises(ParameterError, match="too large") as err:
        spec.build(p)
    assert err.value.name == size


def test_huge_spectrum_refused():
    from twistkit.errors import ParameterError
    from twistkit.theory.spectrum import finite_n_critical_b1

    with pytest.raises(ParameterError, match="too large"):
        finite_n_critical_b1(10**12, 1, 0.4, 0.0)


# ---------------------------------------------------------------- adjacency files
def test_adjacency_header_checked_before_reading(tmp_path):
    from twistkit.errors import ParameterError
    from twistkit.graphs.adjacency import read_adjacency

    huge = tmp_path / "huge.npz"
    np.savez(huge, format=b"csr", shape=np.array([10**9, 10**9]), data=np.ones(1),
             indices=np.zeros(1, np.int32), indptr=np.zeros(2, np.int32))
    with pytest.raises(ParameterError, match="of size 1000000000 but n = 5"):
        read_adjacency(huge, 5)
    mtx = tmp_path / "huge.mtx"
    mtx.write_text("%%MatrixMarket matrix coordinate real general\n"
                   "1000000000 1000000000 1\n1 2 1.0\n")
    with pytest.raises(ParameterError, match="of size 1000000000"):
        read_adjacency(mtx, 5)


def test_adjacency_complex_or_out_of_range_refused(tmp_path):
    import scipy.io

    from twistkit.errors import ParameterError
    from twistkit.graphs.adjacency import read_adjacency, validate_adjacency

    c = sp.csr_matrix(np.array([[0, 1 + 2j], [1 - 2j, 0]]))
    sp.save_npz(tmp_path / "c.npz", c)
    scipy.io.mmwrite(tmp_path / "c.mtx", c)
    for name in ("c.npz", "c.mtx"):
        with pytest.raises(ParameterError, match="complex"):
            read_adjacency(tmp_path / name, 2)
    m = sp.random(5, 5, density=0.5, format="csr", random_state=0)
    m.indices[0] = 7
    np.savez(tmp_path / "bad.npz", format=b"csr", shape=np.array([5, 5]), data=m.data,
             indices=m.indices, indptr=m.indptr)
    with pytest.raises(ParameterError, match="indices"):
        read_adjacency(tmp_path / "bad.npz", 5)
    # real values held in a complex array are fine
    assert validate_adjacency(np.array([[0, 1 + 0j], [1, 0]])).nnz == 2


def test_sweep_cli_refuses_an_overwritten_adjacency_file(tmp_path, capsys, monkeypatch):
    """End to end: the file is rewritten from a ring to a complete graph under the same name;
    resuming the sweep exits with 2."""
    from twistkit.cli import main

    monkeypatch.chdir(tmp_path)
    _ring_npz(tmp_path / "w.npz", 12)
    argv = ["sweep", "--adjacency", "w.npz", "--n", "12", "--kappa", "1/12", "--t-end", "20",
            "--grid", "b1=0.2,0.4", "--out", "s", "--threads", "--workers", "1"]
    assert main(argv) == 0
    _ring_npz(tmp_path / "w.npz", 12, complete=True)
    (tmp_path / "s" / "points" / "p0000001.json").unlink()
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "differs in: inputs" in err[0]


def test_writes_do_not_list_the_folder_each_time(tmp_path, monkeypatch):
    """A store of N files written one by one lists its folder O(1) times, not N times
    (listing it at every write would be O(N^2) entries in all)."""
    import twistkit.io as tio
    from twistkit.io import write_text_atomic

    calls = []
    real = os.scandir

    def counting(path):
        calls.append(str(path))
        return real(path)

    monkeypatch.setattr(tio.os, "scandir", counting)
    for i in range(200):
        write_text_atomic(tmp_path / f"point_{i:04d}.json", "{}")
    assert calls.count(str(tmp_path)) == 1
    assert len(list(tmp_path.iterdir())) == 200  # and no temporaries left behind


def test_a_temporary_left_later_is_removed_after_the_listing_refreshes(tmp_path, monkeypatch):
    """The listing is at most STALE_AFTER_S / 2 old: a temporary that appears after it
    (and becomes removable only STALE_AFTER_S after its last write) is still found."""
    import twistkit.io as tio
    from twistkit.io import write_text_atomic

    clock = [1000.0]
    monkeypatch.setattr(tio, "_DOT_LISTINGS", {})
    monkeypatch.setattr("time.monotonic", lambda: clock[0])
    write_text_atomic(tmp_path / "x.txt", "1")  # lists the folder (no temporaries yet)
    stale = tmp_path / f".x.txt.{_dead_pid()}-zzzz.tmp"
    stale.write_bytes(b"partial")
    old = os.stat(stale).st_mtime - 3600
    os.utime(stale, (old, old))
    clock[0] += tio.STALE_AFTER_S / 4  # listing still fresh: not seen yet
    write_text_atomic(tmp_path / "x.txt", "2")
    assert stale.exists()
    clock[0] += tio.STALE_AFTER_S / 2  # older than half the stale age: listed again
    write_text_atomic(tmp_path / "x.txt", "3")
    assert not stale.exists() and (tmp_path / "x.txt").read_text() == "3"
