"""Initial conditions: one spec (--init) with the same meaning in every command."""

from __future__ import annotations

import json

import numpy as np
import pytest

import twistkit as tk
from twistkit.cli import main
from twistkit.errors import ParameterError
from twistkit.experiments.basin import BasinOptions, initial_deviation
from twistkit.experiments.simulate import initial_state
from twistkit.models.initial import InitialCondition, from_description, parse_initial

P = tk.Params(n=40, q=2, kappa=0.4, b1=0.6, b3=0.5)
SMALL = ["--n", "40", "--q", "2", "--kappa", "0.4", "--b1", "0.6", "--b3", "0.5"]


def _start(init, seed=3):
    prob = tk.KuramotoProblem(P)
    return prob, initial_state(prob, tk.RunSettings(seed=seed), init=parse_initial(init))


def test_paper_is_todays_random_start():
    prob, v = _start("paper")
    assert np.array_equal(v, prob.initial_deviation(3))
    assert np.all(np.abs(v) <= np.pi)


def test_uniform_phases_on_the_circle_as_deviations_in_minus_pi_pi():
    prob, v = _start("uniform")
    assert np.all((v >= -np.pi) & (v < np.pi))
    assert not np.array_equal(v, prob.initial_deviation(3))  # drawn as phases


def test_gaussian_is_the_target_plus_small_normal_deviations():
    _, v = _start("gaussian:1e-3")
    assert 3e-4 < np.std(v) < 3e-3
    _, w = _start("gaussian:1e-3", seed=4)
    assert not np.array_equal(v, w)  # seeded


def test_twisted_is_the_exact_q_twisted_state():
    prob, v = _start("twisted:3")
    u = prob.to_phase(0.0, v)
    assert np.allclose(u, 2 * np.pi * 3 * np.arange(1, 41) / 40)
    _, zero = _start("twisted:2")
    assert np.allclose(zero, 0.0)


def test_file_phases_are_read_hashed_and_checked(tmp_path):
    u0 = np.linspace(0.0, 1.0, 40)
    path = tmp_path / "u0.npy"
    np.save(path, u0)
    ic = parse_initial(f"file:{path}")
    assert len(ic.sha256) == 64
    prob, v = _start(ic)
    assert np.allclose(prob.to_phase(0.0, v), u0)
    again = from_description(ic.describe())
    assert again.sha256 == ic.sha256
    np.save(path, u0 + 1)  # overwritten: the recorded digest refuses it
    with pytest.raises(ParameterError, match="init"):
        from_description(ic.describe())
    txt = tmp_path / "short.txt"
    txt.write_text("0 1 2")
    with pytest.raises(ParameterError, match="exactly n = 40"):
        _start(parse_initial(f"file:{txt}"))


@pytest.mark.parametrize("text", ["gaussian:-1", "gaussian:0", "gaussian:x", "twisted:1.5",
                                  "bogus", "paper:1", "file:/nonexistent/u0.npy"])
def test_bad_specs_are_refused_naming_init(text):
    with pytest.raises(ParameterError, match="init"):
        parse_initial(text)


def test_twisted_beyond_half_n_is_refused():
    with pytest.raises(ParameterError, match=r"\|Q\| < n/2"):
        _start("twisted:20")


def test_same_meaning_in_simulate_and_basin():
    """basin's sample 0 with --init gaussian:EPS is EPS times a standard normal, as simulate's."""
    prob = tk.KuramotoProblem(P)
    v = initial_deviation(BasinOptions(samples=1, init="gaussian:0.01"), prob.theta, 0)
    ref = 0.01 * np.random.default_rng([0, 0]).standard_normal(40)
    assert np.allclose(v, ref)
    tw = initial_deviation(BasinOptions(samples=1, init="twisted:3"), prob.theta, 0)
    assert np.allclose(tw, InitialCondition("twisted", q=3).deviation(prob, 0))


@pytest.mark.parametrize("args", [
    ["simulate", "--t-end", "5", "--json"],
    ["ensemble", "--t-end", "5", "--seeds", "0,1", "--json"],
])
def test_cli_records_init_in_json(args, capsys):
    code = main([*args[:1], *SMALL, *args[1:], "--init", "gaussian:1e-3"])
    out = capsys.readouterr().out
    assert code == 0
    obj = json.loads(out)
    rec = obj if "members" not in obj else obj["members"][0]
    assert rec["init"]["text"] == "gaussian:0.001"
    assert rec["max_deviation"] < 1e-2


def test_simulate_netcdf_attrs_hold_the_file_hash(tmp_path, capsys):
    u0 = tmp_path / "u0.txt"
    u0.write_text(" ".join(str(4 * np.pi * k / 40 + 0.01) for k in range(1, 41)))
    out = tmp_path / "run.nc"
    assert main(["simulate", *SMALL, "--t-end", "2", "--init", f"file:{u0}",
                 "--out", str(out)]) == 0
    import xarray as xr

    with xr.open_dataset(out) as ds:
        assert ds.attrs["init"] == f"file:{u0}"
        assert len(ds.attrs["init_sha256"]) == 64


def test_sweep_configuration_holds_init_and_resume_refuses_another(tmp_path, capsys):
    store = tmp_path / "s.sweep"
    base = ["sweep", *SMALL, "--t-end", "10", "--t-max", "20", "--grid", "b1=0.5,0.6",
            "--out", str(store), "--workers", "1"]
    assert main([*base, "--init", "gaussian:1e-3"]) == 0
    assert '"gaussian:0.001"' in (store / "sweep.json").read_text()
    capsys.readouterr()
    assert main([*base, "--init", "gaussian:1e-2"]) == 2
    assert "init" not in capsys.readouterr().out


@pytest.mark.parametrize("bad", ["gaussian:-1", "file:missing.npy", "twisted:99"])
@pytest.mark.parametrize("cmd", ["simulate", "sweep"])
def test_bad_init_exits_2_with_one_line(cmd, bad, tmp_path, capsys):
    extra = ["--grid", "b1=0.5,0.6", "--out", str(tmp_path / "s.sweep")] if cmd == "sweep" \
        else []
    assert main([cmd, *SMALL, "--t-end", "10", *extra, "--init", bad]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--init" in err[0]
    assert not (tmp_path / "s.sweep").exists()


def test_convergence_takes_profiles_and_refuses_per_node_starts(capsys):
    assert main(["convergence", "--n", "16,32", "--t-end", "1", "--modes", "64",
                 "--init", "gaussian:1e-3"]) == 2
    assert "profile:EXPR" in capsys.readouterr().err
    assert main(["convergence", "--n", "16,32", "--t-end", "1", "--modes", "64",
                 "--init", "profile:0.1*sin(2*pi*x)", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["initial"]["name"] == "0.1*sin(2*pi*x)"
