"""Continuation against bad input and damaged files: the promises of docs/reliability.md,
section *Continuation*."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.integrate as sint
import xarray as xr

import twistkit as tk
from twistkit.cli import main
from twistkit.continuation import (
    Branch,
    Branches,
    BranchesFileError,
    ContinuationOptions,
    EventOptions,
    PseudoArclength,
    StepControl,
    continuation,
    open_branches,
)
from twistkit.continuation.branches import _checksums, check_branches_dataset
from twistkit.continuation.twisted import twisted_offset

PALC = PseudoArclength()


def _km(n=50, **kw):
    return tk.KuramotoProblem(tk.Params(n=n, **{"q": 1, "kappa": 0.4, "b3": 0.5, **kw}),
                              backend="numpy")


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A small continuation saved once: (its result, the file)."""
    res = continuation(_km(b1=0.3), PALC, ContinuationOptions(start=0.3, stop=0.1,
                                                              events=EventOptions(at=(0.2,))))
    path = res.save(tmp_path_factory.mktemp("branches"))
    return res, path


def _edited(path, out, edit, *, reseal=False):
    """A copy of the branches file ``path`` at ``out`` with ``edit(ds)`` applied (with its
    checksums recomputed if ``reseal``: a forged file, to reach the content checks)."""
    ds = tk.open_dataset(path)
    edit(ds)
    if reseal:
        ds.attrs["checksums"] = _checksums(ds)
    tk.write_netcdf(ds, out)
    return out


def _refused(path, *words):
    with pytest.raises(BranchesFileError) as err:
        open_branches(path)
    text = str(err.value)
    assert err.value.name == "path" and "\n" not in text
    for w in words:
        assert w in text, text
    return text


# ---------------------------------------------------------------- branches files
def test_saved_branches_read_back_exactly(saved):
    res, path = saved
    back = open_branches(path)
    assert back.to_dict() == res.to_dict()
    for a, b in zip(back.branches, res.branches, strict=True):
        assert np.array_equal(a.states, b.states) and a.status == b.status
    assert tk.open_dataset(path).attrs["format"] == "twistkit-branches/1"


def test_flipped_bytes_in_the_states_are_refused(saved, tmp_path):
    _, path = saved
    data = bytearray(path.read_bytes())
    state = tk.open_dataset(path)["state"].values
    needle = state[-1][np.argmax(np.abs(state[-1]))].tobytes()
    at = data.find(needle)
    assert at > 0
    data[at + 7] ^= 0x7F  # the exponent byte: a value of about 1e300
    bad = tmp_path / "flipped.nc"
    bad.write_bytes(bytes(data))
    _refused(bad, "damaged", "'state'")


@pytest.mark.parametrize("edit,words", [
    (lambda m: m[:1], ("damaged", "attributes")),               # a branch dropped
    (lambda m: m + [dict(m[-1])], ("damaged", "attributes")),   # a phantom branch
    (lambda m: [dict(m[0], status="bogus")] + m[1:], ("damaged",)),
])
def test_edited_branch_metadata_is_refused(saved, tmp_path, edit, words):
    _, path = saved

    def change(ds):
        ds.attrs["branches_meta"] = json.dumps(edit(json.loads(ds.attrs["branches_meta"])))

    _refused(_edited(path, tmp_path / "meta.nc", change), *words)


@pytest.mark.parametrize("change,words", [
    (lambda ds: ds.attrs.update(branches_meta=json.dumps(
        json.loads(ds.attrs["branches_meta"])[:1])), ("points of branch 1",)),
    (lambda ds: ds.attrs.update(branches_meta=json.dumps(
        json.loads(ds.attrs["branches_meta"]) * 2)), ("has no points",)),
    (lambda ds: ds["r"].values.__setitem__(3, -0.5), ("r is negative",)),
    (lambda ds: ds["r"].values.__setitem__(3, np.nan), ("r is not finite",)),
    (lambda ds: ds["state"].values.__setitem__((4, 2), np.inf), ("state is not finite",)),
    (lambda ds: ds.attrs.update(branches_meta=ds.attrs["branches_meta"].replace(
        '"success"', '"fine"', 1)), ("unknown status 'fine'",)),
    (lambda ds: ds.attrs.update(events="[{"), ("'events' is not JSON",)),
    (lambda ds: ds.attrs.update(parameter="omega"), ("parameter 'omega'",)),
])
def test_forged_contents_are_checked_after_the_checksums(saved, tmp_path, change, words):
    """With checksums recomputed after the edit (a forged file), the content checks catch
    what the checksums would have: the metadata against the arrays, r, statuses."""
    _, path = saved
    _refused(_edited(path, tmp_path / "forged.nc", change, reseal=True), "inconsistent",
             *words)


def test_foreign_missing_and_old_files_are_refused_with_one_line(saved, tmp_path):
    _, path = saved
    xr.Dataset({"u": ("t", [1.0])}).to_netcdf(tmp_path / "foreign.nc", engine="h5netcdf")
    (tmp_path / "text.nc").write_text("not a netcdf file\n")
    _refused(tmp_path / "foreign.nc", "not a branches file")
    _refused(tmp_path / "text.nc", "not a NetCDF file")
    _refused(tmp_path / "nothing.nc", "missing")
    _refused(tmp_path, "a directory without branches.nc")

    def old(ds):
        for k in ("checksums", "format"):
            del ds.attrs[k]

    _refused(_edited(path, tmp_path / "old.nc", old), "without checksums", "re-run")


def test_in_memory_datasets_are_checked_too(saved):
    res, _ = saved
    ds = res.to_xarray()
    check_branches_dataset(ds)
    assert Branches.from_xarray(ds).to_dict() == res.to_dict()
    ds["r"].values[0] = -1.0
    with pytest.raises(ValueError, match="SHA-256 of variable 'r'"):
        check_branches_dataset(ds)
    with pytest.raises(BranchesFileError):
        Branches.from_xarray(ds)


def test_plot_draws_a_sound_branches_file_and_refuses_a_damaged_one(saved, tmp_path,
                                                                     capsys):
    _, path = saved
    assert main(["plot", str(path), "--out", str(tmp_path / "figs")]) == 0
    assert (tmp_path / "figs" / "bifurcation.png").stat().st_size > 0
    capsys.readouterr()
    bad = _edited(path, tmp_path / "neg.nc", lambda ds: ds["r"].values.__setitem__(0, -1.0))
    assert main(["plot", str(bad), "--out", str(tmp_path / "figs2")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "damaged" in err and "file:" in err
    assert not (tmp_path / "figs2").exists()


# ---------------------------------------------------------------- the twisted branch
def test_twisted_branch_solves_the_equations_of_the_continuum_target():
    """With target="continuum" the KM's twisted state lags the target by a constant: branch
    0 is that state (what a simulation settles on), with the spectrum of its Jacobian, and
    its Hopf point is not the network target's."""
    params = dict(sigma=0.5, b1=0.3)
    cont = _km(n=60, target="continuum", **params)
    opts = ContinuationOptions(start=0.3, stop=0.1, events=EventOptions(at=(0.3, 0.2)))
    res = continuation(cont, PALC, opts)
    tw = res.branches[0]
    i = int(np.flatnonzero(tw.values == 0.3)[0])
    v = tw.states[i]
    assert np.ptp(v) == 0 and abs(v[0]) > 1e-3        # a uniform lag, not v = 0
    assert np.max(np.abs(cont.rhs(0.0, v))) < 1e-12
    sol = sint.solve_ivp(cont.rhs, (0, 300), np.zeros(cont.n), method="DOP853", rtol=1e-11,
                         atol=1e-13)
    assert np.max(np.abs(sol.y[:, -1] - v)) < 1e-9
    # the stability of that state: the dense Jacobian's largest real part
    dense = np.linalg.eigvals(cont.jacobian(v)).real.max()
    assert abs(tw.max_re[i] - dense) < 1e-9
    # the Hopf point: a pair of the dense Jacobian on the imaginary axis there
    hopf = res.events[0]
    assert hopf.kind == "hopf" and hopf.branch == 0
    at = cont.with_params(cont.params.replace(b1=hopf.value))
    lag = twisted_offset(cont, "b1", hopf.value)
    assert abs(np.linalg.eigvals(at.jacobian(np.full(cont.n, lag))).real.max()) < 1e-7
    net = continuation(_km(n=60, **params), PALC, opts)
    assert not np.any(net.branches[0].states)          # the network target: v = 0 exactly
    assert abs(net.events[0].value - hopf.value) > 1e-5


def test_a_range_where_the_twisted_state_drifts_is_refused():
    cont = _km(n=40, target="continuum", sigma=0.5, b3=0.0, b1=0.2)
    with pytest.raises(tk.ParameterError) as err:
        continuation(cont, PALC, ContinuationOptions(start=0.2, stop=0.0))
    assert err.value.name == "stop" and "drifts" in str(err.value)
    with pytest.raises(tk.ParameterError) as err:
        continuation(cont.with_params(cont.params.replace(b1=0.0)), PALC,
                     ContinuationOptions(param="sigma", start=0.5, stop=0.6))
    assert err.value.name == "target"


# ---------------------------------------------------------------- steps and r_max
@pytest.mark.parametrize("build,name", [
    (lambda: ContinuationOptions(start=0.6, stop=0.3, step=StepControl(ds=1e300)), "ds"),
    (lambda: ContinuationOptions(start=0.6, stop=0.3, step=StepControl(ds=0.31)), "ds"),
    (lambda: ContinuationOptions(start=0.6, stop=0.3, step=StepControl(ds_max=1e300)),
     "ds_max"),
    (lambda: StepControl(ds=1e-300), "ds"),
    (lambda: StepControl(ds=0.01, ds_min=1e-300), "ds_min"),
    (lambda: ContinuationOptions(start=0.3, stop=1e300), "stop"),
    (lambda: ContinuationOptions(param="b3", start=2e4, stop=0.3), "start"),
])
def test_steps_and_ranges_beyond_the_parameter_scale_are_refused(build, name):
    with pytest.raises(tk.ParameterError) as err:
        build()
    assert err.value.name == name and "\n" not in str(err.value)


def test_default_steps_fit_short_ranges():
    opts = ContinuationOptions(start=0.6, stop=0.599)
    assert (opts.step.ds, opts.step.ds_max) == (0.01, 0.05)
    assert ContinuationOptions(start=0.6, stop=0.3, step=StepControl(ds=0.3)).step.ds == 0.3


def test_a_step_limit_whose_points_cannot_fit_is_refused():
    with pytest.raises(tk.ParameterError) as err:
        continuation(_km(b1=0.3), PALC, ContinuationOptions(
            start=0.3, stop=0.1, step=StepControl(max_steps=10**12)))
    assert err.value.name == "max_steps" and "memory" in str(err.value)


def test_the_r_max_stop_reports_the_r_reached():
    res = continuation(_km(b1=0.3), PALC, ContinuationOptions(start=0.3, stop=0.1, r_max=0.3))
    br = res.branches[1]
    assert br.message.startswith(f"r = {br.r[-1]:.4g} > r_max = 0.3 at b1 = ")
    assert br.r[-1] > 0.3 and br.r[:-1].max() <= 0.3


# ---------------------------------------------------------------- the CLI
def _cli(argv, capsys):
    rc = main(["continue", "--n", "50", "--q", "1", "--b1", "0.3", "--to", "0.1", *argv])
    out = capsys.readouterr()
    return rc, out.out, out.err.strip()


@pytest.mark.parametrize("argv,flag,word", [
    (["--ds", "1e300"], "--ds", "too large"),
    (["--ds", "1e-300"], "--ds", "too small"),
    (["--to", "1e300"], "--to", "10000"),
    (["--max-steps", "1000000000000"], "--max-steps", "memory"),
    (["--r-max", "0.01"], "--r-max", "first point"),
    (["--out", "X.nc"], "--out", "not a directory"),
    (["--kappa", "0.01"], "--kappa", "at least one neighbour"),
])
def test_cli_names_the_flag_at_fault(argv, flag, word, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, out, err = _cli(argv, capsys)
    assert rc == 2 and not out and len(err.splitlines()) == 1
    assert err.startswith(f"twistkit continue: error: {flag}:") and word in err, err
    assert "amplitude0" not in err and not list(tmp_path.iterdir())


def test_cli_out_is_always_a_directory_and_a_rerun_overwrites(capsys, tmp_path):
    out = tmp_path / "run"
    for _ in range(2):
        rc, text, _ = _cli(["--out", str(out)], capsys)
        assert rc == 0 and f"saved: {out / 'branches.nc'}" in text
    assert [p.name for p in out.iterdir()] == ["branches.nc"]
    open_branches(out)


def _sweep_store(path, grid, model="km", **params):
    """A sweep store as ``twistkit sweep --out`` begins it: configuration, no points yet."""
    from twistkit.experiments.sweep import plan_sweep

    base = tk.Params(**{"n": 50, "q": 1, "kappa": 0.4, "b3": 0.5, **params})
    plan = plan_sweep(base, tk.RunSettings(t_end=20), grid, tk.ModelSpec(model))
    (path / "points").mkdir(parents=True)
    (path / "sweep.json").write_text(json.dumps({"config_hash": plan.config_hash,
                                                 "config": plan.config}))
    return path


@pytest.mark.parametrize("make,word", [
    (lambda p: _sweep_store(p, {"b1": [0.1, 0.2]}, q=2), "at q = 2"),
    (lambda p: _sweep_store(p, {"b1": [0.1, 0.2]}, b3=0.7), "at b3 = 0.7"),
    (lambda p: _sweep_store(p, {"b1": [0.1, 0.2]}, n=60), "at n = 60"),
    (lambda p: _sweep_store(p, {"b1": [0.1, 0.2]}, kappa=0.3), "at kappa = 0.3"),
    (lambda p: _sweep_store(p, {"b3": [0.1, 0.2]}), "not along the continuation"),
    (lambda p: _sweep_store(p, {"b1": [0.1, 0.2], "q": [1, 2]}), "also varies q"),
])
def test_overlay_sweep_must_be_of_the_same_model_along_the_parameter(make, word, capsys,
                                                                    tmp_path):
    store = make(tmp_path / "sweep")
    plot = tmp_path / "d.png"
    rc, out, err = _cli(["--plot", str(plot), "--overlay-sweep", str(store)], capsys)
    assert rc == 2 and not out and len(err.splitlines()) == 1
    assert "--overlay-sweep:" in err and word in err, err
    assert not plot.exists()


def test_overlay_sweep_refuses_other_stores(capsys, tmp_path):
    basin = tmp_path / "basin"
    basin.mkdir()
    (basin / "sweep.json").write_text(json.dumps({"config": {"format": "twistkit-basin/1"}}))
    empty = tmp_path / "empty"
    empty.mkdir()
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "sweep.json").write_text('{"config_hash": "x", "config": {}}')
    for store, word in ((basin, "basin store"), (empty, "not a sweep store"),
                        (broken, "not a sweep store"), (tmp_path / "nothing", "missing")):
        rc, out, err = _cli(["--plot", str(tmp_path / "d.png"), "--overlay-sweep",
                             str(store)], capsys)
        assert rc == 2 and len(err.splitlines()) == 1 and word in err, err


def test_overlay_sweep_of_the_same_model_is_drawn(capsys, tmp_path):
    store = _sweep_store(tmp_path / "sweep", {"b1": [0.1, 0.2], "seed": [0, 1]}, b1=0.3)
    plot = tmp_path / "d.png"
    rc, _, err = _cli(["--plot", str(plot), "--overlay-sweep", str(store)], capsys)
    assert rc == 0 and plot.stat().st_size > 0, err


def test_plot_branches_checks_an_overlaid_sweep(saved, tmp_path):
    from twistkit.viz.continuation import plot_branches

    res, _ = saved
    ds = tk.open_sweep(_sweep_store(tmp_path / "s", {"b1": [0.1, 0.2]}, q=2))
    with pytest.raises(tk.ParameterError) as err:
        plot_branches(res, sweep=ds, theory=False)
    assert err.value.name == "sweep" and "at q = 2" in str(err.value)


def test_a_twisted_only_branch_file_round_trips(tmp_path):
    b = Branch("twisted", None, np.array([0.6, 0.5]), np.zeros((2, 4)), np.zeros(2),
               np.array([True, True]), np.array([-0.1, -0.05]))
    res = Branches("b1", "cl", [b])
    assert open_branches(res.save(tmp_path)).to_dict() == res.to_dict()
