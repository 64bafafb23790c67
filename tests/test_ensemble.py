"""Batched ensembles equal the individual runs, whatever the number of workers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twistkit import Params, RunSettings, simulate
from twistkit.errors import ParameterError

pytest.importorskip("numba")

from twistkit.experiments.ensemble import run_member, simulate_ensemble  # noqa: E402

SETTINGS = RunSettings(t_end=60.0, save_every=1.0)
POINTS = [
    Params(n=120, q=2, kappa=0.4, b1=0.55, b3=0.5),
    Params(n=90, q=1, kappa=0.3, sigma=math.pi / 3, b1=0.255),
    Params(n=64, q=1, kappa=0.5, b1=0.1),
]


def test_ensemble_equals_individual_runs():
    seeds = [3, 1, 4]
    ens = simulate_ensemble(POINTS, SETTINGS, seeds=seeds, workers=2, keep="trajectory")
    assert len(ens) == 3 and ens.workers == 2
    for p, s, summ, res in zip(POINTS, seeds, ens.summaries, ens.results, strict=True):
        alone = simulate(p, SETTINGS.replace(seed=s, method="dop853-numba"))
        np.testing.assert_array_equal(res.v, alone.v)
        assert summ["seed"] == s and summ["method"] == "dop853-numba"
        ref = alone.summary()
        for key in ("max_deviation", "r", "psi", "Omega_t", "nfev", "nsteps"):
            assert summ[key] == ref[key]
    serial = simulate_ensemble(POINTS, SETTINGS, seeds=seeds, workers=1)
    for a, b in zip(serial.summaries, ens.summaries, strict=True):
        assert a["max_deviation"] == b["max_deviation"] and a["nfev"] == b["nfev"]


def test_seeds_broadcast_keep_and_dataset():
    p = POINTS[0]
    ens = simulate_ensemble(p, SETTINGS, seeds=[0, 1], keep="final")
    assert ens.seeds == [0, 1]
    assert ens.final_states().shape == (2, p.n)
    assert not np.array_equal(ens.final_states()[0], ens.final_states()[1])
    ds = ens.to_dataset()
    assert ds.sizes["member"] == 2 and "max_deviation" in ds and list(ds.seed.values) == [0, 1]
    assert np.all(ens.column("max_deviation") < 1.0)
    summ, res = run_member(p, SETTINGS, seed=1)
    assert res is None and summ["max_deviation"] == ens.summaries[1]["max_deviation"]


def test_bad_input():
    with pytest.raises(ParameterError, match="seeds"):
        simulate_ensemble(POINTS, SETTINGS, seeds=[1, 2])
    with pytest.raises(ParameterError, match="workers"):
        simulate_ensemble(POINTS, SETTINGS, workers=0)
    # a thread per member of a large ensemble would be a runaway: refused before any run
    with pytest.raises(ParameterError, match=r"workers.*1 <= workers <= 256"):
        simulate_ensemble(POINTS, SETTINGS, workers=1_000_000)
    with pytest.raises(ParameterError, match="keep"):
        simulate_ensemble(POINTS, SETTINGS, keep="all")
    with pytest.raises(ParameterError, match="params"):
        simulate_ensemble([], SETTINGS)


def test_cli_ensemble(tmp_path, capsys):
    import json

    import xarray as xr

    from twistkit.cli import main

    out = tmp_path / "ens.nc"
    rc = main(["ensemble", "--n", "80", "--q", "1", "--kappa", "0.3", "--b1", "0.3",
               "--t-end", "30", "--vary", "b1=0.2,0.4", "--seeds", "0:1:2", "--workers", "2",
               "--json", "--out", str(out)])
    assert rc == 0
    rows = json.loads(capsys.readouterr().out)["members"]
    assert [(r["b1"], r["seed"]) for r in rows] == [(0.2, 0), (0.2, 1), (0.4, 0), (0.4, 1)]
    alone = simulate(Params(n=80, q=1, kappa=0.3, b1=0.4),
                     RunSettings(t_end=30, seed=1, method="dop853-numba")).summary()
    assert rows[3]["max_deviation"] == alone["max_deviation"]
    with xr.open_dataset(out) as ds:
        assert ds.sizes["member"] == 4
    assert main(["ensemble", "--seeds=-1:0:2"]) == 2
    assert main(["ensemble", "--vary", "zeta=1"]) == 2
    assert main(["ensemble", "--vary", "b1"]) == 2
