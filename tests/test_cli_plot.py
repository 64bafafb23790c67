"""``twistkit plot`` on each kind of file it recognises (trajectory, sweep store, basin store,
branches file) and on files of none of these kinds (exit 2, one line, nothing written)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import twistkit as tk
from test_viz_figures import _basin_result, _branches, _trajectory
from twistkit.cli import main
from twistkit.experiments.basin import STORE_FORMAT as BASIN_FORMAT
from twistkit.experiments.basin import BasinOptions
from twistkit.experiments.sweep import plan_sweep
from twistkit.experiments.sweep.store import open_store, write_point
from twistkit.io import write_netcdf
from twistkit.viz.files import file_kind

PNG = b"\x89PNG\r\n\x1a\n"


def _plot(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(["plot", *argv])
    got = capsys.readouterr()
    return code, got.out, got.err


def _sweep_store(path: Path, grid: dict, **params) -> Path:
    """A finished sweep store (records written as the sweep writes them, no integration)."""
    base = tk.Params(**{"n": 40, "q": 2, "kappa": 0.4, "b3": 0.5, **params})
    plan = plan_sweep(base, tk.RunSettings(t_end=10), grid)
    open_store(path, plan)
    npts = int(np.prod([len(v) for v in grid.values()]))
    for i in range(npts):
        write_point(path, {"r": 0.1 * i, "psi": 0.1, "Omega_t": 0.0, "max_deviation": 0.5,
                           "rms_deviation": 0.3, "oscillating": False, "rotation_rate": 0.0,
                           "rotation_period": float("nan"), "converged": True,
                           "t_reached": 10.0, "nfev": 100, "wall_s": 0.1, "status": "success",
                           "message": "stationary", "index": i, **plan.identity(i)}, None)
    return path


def _basin_store(path: Path) -> Path:
    base = tk.Params(n=40, q=2, kappa=0.4, b3=0.5)
    options = BasinOptions(samples=10)
    b1 = [0.3, 0.5, 0.7]
    config = json.loads(json.dumps({"format": BASIN_FORMAT, "base_params": base.to_dict(),
                                    "options": options.to_dict(), "grid": {"b1": b1},
                                    "graph": "ring"}, default=str))
    digest = hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()
    open_store(path, SimpleNamespace(config=config, config_hash=digest))
    for i, (b, f) in enumerate(zip(b1, (0.0, 0.5, 1.0), strict=True)):
        res = _basin_result(base.replace(b1=b), f)
        write_point(path, {**res.to_record(), "index": i}, None)
    return path


def test_trajectory_file(tmp_path, capsys):
    path = write_netcdf(_trajectory(), tmp_path / "run.nc")
    assert file_kind(path) == "trajectory"
    code, out, err = _plot(capsys, str(path), "--out", str(tmp_path / "f"))
    assert code == 0, err
    assert {Path(p).name for p in out.split()} == {"time_history.png", "space_time.png",
                                                   "final_state.png", "deviation.png"}


def test_sweep_store_along_b1_is_a_bifurcation_diagram(tmp_path, capsys):
    store = _sweep_store(tmp_path / "s", {"b1": [0.3, 0.5, 0.7]})
    assert file_kind(store) == "sweep"
    code, out, err = _plot(capsys, str(store), "--out", str(tmp_path / "f"))
    assert code == 0, err
    png = tmp_path / "f" / "bifurcation.png"
    assert out.split() == [str(png)] and png.read_bytes()[:8] == PNG


def test_sweep_store_over_two_parameters_is_a_heat_map(tmp_path, capsys):
    store = _sweep_store(tmp_path / "s", {"b1": [0.3, 0.5], "b3": [0.2, 0.5]})
    code, out, err = _plot(capsys, str(store), "--out", str(tmp_path / "f"), "--format", "svg")
    assert code == 0, err
    assert (tmp_path / "f" / "sweep.svg").read_text().lstrip().startswith("<?xml")


def test_basin_store(tmp_path, capsys):
    store = _basin_store(tmp_path / "b")
    assert file_kind(store) == "basin"
    code, out, err = _plot(capsys, str(store), "--out", str(tmp_path / "f"))
    assert code == 0, err
    assert (tmp_path / "f" / "basin.png").read_bytes()[:8] == PNG


@pytest.mark.parametrize("as_folder", [False, True])
def test_branches_file_or_its_folder(tmp_path, capsys, as_folder):
    path = _branches().save(tmp_path / "br")
    given = path.parent if as_folder else path
    assert file_kind(given) == "branches"
    code, out, err = _plot(capsys, str(given), "--out", str(tmp_path / "f"))
    assert code == 0, err
    assert (tmp_path / "f" / "bifurcation.png").read_bytes()[:8] == PNG


def _refused(capsys, tmp_path, path, *contains):
    out_dir = tmp_path / "never"
    code, out, err = _plot(capsys, str(path), "--out", str(out_dir))
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    for text in contains:
        assert text in lines[0]
    assert not out_dir.exists()


def test_a_file_of_none_of_these_kinds_is_refused(tmp_path, capsys):
    text = tmp_path / "notes.nc"
    text.write_text("not NetCDF")
    _refused(capsys, tmp_path, text, "file:", "not a twistkit NetCDF")
    import xarray as xr

    other = write_netcdf(xr.Dataset({"x": ("i", [1.0])}), tmp_path / "other.nc")
    _refused(capsys, tmp_path, other, "file:", "cannot be plotted")
    empty = tmp_path / "empty"
    empty.mkdir()
    _refused(capsys, tmp_path, empty, "file:", "not a sweep store, a basin store")
    (tmp_path / "odd").mkdir()
    (tmp_path / "odd" / "sweep.json").write_text(json.dumps({"config": {"format": "x/1"}}))
    _refused(capsys, tmp_path, tmp_path / "odd", "names the format 'x/1'")
    _refused(capsys, tmp_path, tmp_path / "missing.nc", "does not exist")


def test_a_store_is_recognised_by_its_format_not_its_name(tmp_path):
    store = _sweep_store(tmp_path / "looks_like.basin", {"b1": [0.3, 0.5]})
    assert file_kind(store) == "sweep"
    assert file_kind(_basin_store(tmp_path / "looks_like.sweep")) == "basin"
