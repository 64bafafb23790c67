"""Tests of ``twistkit sweep`` (and the store's behaviour under SIGKILL)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import xarray as xr

from twistkit import open_sweep
from twistkit.cli import main

SRC = Path(__file__).resolve().parents[1] / "src"
COMMON = ["sweep", "--n", "64", "--q", "1", "--kappa", "0.4", "--b3", "1", "--t-end", "40",
          "--t-max", "200", "--threads", "--workers", "1"]


@pytest.mark.parametrize(
    "grid, needle",
    [("b1=0:1:0", "COUNT"), ("bogus=1,2", "unknown parameter"),
     ("kappa=0.3:0.7:3", "--kappa"), ("n=10.5", "integer"), ("b1=0.1:0.2", "malformed"),
     ("sigma=pi/", "not a valid expression")],
)
def test_malformed_grid_exits_2_before_any_work(tmp_path, capsys, grid, needle):
    out = tmp_path / "s"
    rc = main([*COMMON, "--grid", grid, "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and needle in err and len(err.strip().splitlines()) == 1
    assert err.startswith("twistkit sweep: error:")
    assert not out.exists()


def test_json_and_resume(tmp_path, capsys):
    args = [*COMMON, "--grid", "b1=0.05,0.3", "--grid", "sigma=0,pi/3", "--out",
            str(tmp_path / "s"), "--json"]
    assert main(args) == 0
    first = json.loads(capsys.readouterr().out)
    assert first["points"] == 4 and first["computed"] == 4 and first["reused"] == 0
    assert first["failed"] == 0 and first["path"] == str(tmp_path / "s")
    assert first["dims"] == {"b1": 2, "sigma": 2}
    assert main(args) == 0
    second = json.loads(capsys.readouterr().out)
    assert second["computed"] == 0 and second["reused"] == 4
    ds = open_sweep(tmp_path / "s")
    assert ds.r.dims == ("b1", "sigma")
    # a different configuration on the same store: refused, one line, exit 2
    rc = main([*COMMON, "--grid", "b1=0.05,0.2", "--out", str(tmp_path / "s")])
    err = capsys.readouterr().err
    assert rc == 2 and "different configuration" in err and len(err.strip().splitlines()) == 1


# Points that cost a fixed time: a noisy run (fixed-step SDE) never stops early, so
# each point takes t_end / dt steps (about 0.2 s here) and the kill lands midway however
# fast the deterministic solver gets (converging points took 3 ms and all 8 of them were
# written before the first poll saw 3 of them).
SLOW = ["sweep", "--n", "256", "--q", "1", "--kappa", "0.4", "--b3", "1", "--t-end", "200",
        "--t-max", "200", "--noise", "1e-6", "--dt", "0.01", "--seed", "3", "--threads",
        "--workers", "1"]
N_SLOW = 12


def test_sigkill_midway_then_rerun_computes_only_missing(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    grid = ["--grid", f"b1=0.04:0.3:{N_SLOW}"]
    cmd = [sys.executable, "-m", "twistkit", *SLOW, *grid, "--json"]
    store = tmp_path / "killed"
    proc = subprocess.Popen([*cmd, "--out", str(store)], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True)
    points = store / "points"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if points.exists() and len(list(points.glob("*.json"))) >= 3:
            break
        if proc.poll() is not None:
            break
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(10)
    assert proc.returncode == -signal.SIGKILL
    before = {p.name: p.stat().st_mtime_ns for p in points.glob("*.json")}
    assert 3 <= len(before) < N_SLOW
    assert not (store / "dataset.zarr").exists()
    rerun = subprocess.run([*cmd, "--out", str(store)], env=env, capture_output=True,
                           text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    stats = json.loads(rerun.stdout)
    assert stats["reused"] == len(before) and stats["computed"] == N_SLOW - len(before)
    after = {p.name: p.stat().st_mtime_ns for p in points.glob("*.json")}
    assert all(after[k] == v for k, v in before.items())  # finished points untouched
    assert main([*SLOW, *grid, "--out", str(tmp_path / "ref")]) == 0  # uninterrupted
    a, b = open_sweep(store), open_sweep(tmp_path / "ref")
    xr.testing.assert_equal(a.drop_vars("wall_s"), b.drop_vars("wall_s"))
    assert (a.status == "success").all()
