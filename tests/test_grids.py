"""Ranges ``START:STOP:COUNT`` (both ends included) everywhere: grid values are the decimals
typed, so a store selects them exactly; seeds, --vary and convergence sizes use the same
syntax."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twistkit import open_sweep
from twistkit.cli import main
from twistkit.cli.convergence import parse_ns
from twistkit.cli.ensemble import parse_seeds, parse_vary
from twistkit.errors import ParameterError
from twistkit.experiments.sweep.grid import decimal_linspace, grid_decimals, parse_values


def test_grid_values_are_the_decimals_typed():
    assert np.linspace(0, 1, 11)[3] != 0.3  # what rounding avoids
    values = parse_values("b1", "0:1:11")
    assert values[3] == 0.3 and values.tolist() == [i / 10 for i in range(11)]
    assert parse_values("b1", "0.45:0.56:12").tolist() == [round(0.45 + 0.01 * i, 2)
                                                          for i in range(12)]
    assert parse_values("delay", "0:2:21")[3] == 0.3
    assert parse_values("b1", "0.2:0.28:33")[1] == 0.2025


def test_grids_without_short_decimals_keep_their_exact_linspace():
    assert grid_decimals(0, 1, 4) is None
    assert parse_values("b1", "0:1:4").tolist() == np.linspace(0, 1, 4).tolist()
    sig = parse_values("sigma", "0:pi/3:3")
    assert sig[-1] == math.pi / 3 and sig[1] == pytest.approx(math.pi / 6, rel=1e-15)


def test_decimals_of_the_ends_count():
    assert grid_decimals(0.05, 0.3, 6) == 2 and decimal_linspace(0.05, 0.3, 6)[2] == 0.15
    assert grid_decimals(1e-4, 5e-4, 5) == 4


def test_basin_grid_uses_the_same_parser():
    from twistkit.experiments.basin.grid import GRID_NAMES
    from twistkit.experiments.sweep.grid import normalise_grid

    grid = normalise_grid(["b1=0.3:0.7:9"], names=GRID_NAMES)
    assert grid["b1"][:3].tolist() == [0.3, 0.35, 0.4]


def test_sweep_store_selects_the_typed_value(tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["sweep", "--n", "20", "--b3", "0.5", "--t-end", "10", "--threads",
                 "--workers", "1", "--grid", "b1=0:1:11", "--grid", "seed=0", "--out",
                 str(out), "--json"]) == 0
    capsys.readouterr()
    ds = open_sweep(out)
    assert float(ds.sel(b1=0.3)["b1"]) == 0.3  # no method="nearest"
    assert ds["b1"].values.tolist() == [i / 10 for i in range(11)]


def test_seeds_take_start_stop_count_with_both_ends():
    assert parse_seeds("0:4:5") == [0, 1, 2, 3, 4]
    assert parse_seeds("0:3:4") == [0, 1, 2, 3]
    assert parse_seeds("1,5") == [1, 5]
    assert parse_seeds(None) is None


@pytest.mark.parametrize("text, needle", [("0:4", "START:STOP:COUNT"),
                                          ("0:3:3", "integ"), ("0:1:2:3", "START:STOP")])
def test_ambiguous_or_bad_seed_ranges_exit_2_naming_seeds(capsys, text, needle):
    rc = main(["ensemble", "--n", "20", "--t-end", "2", "--seeds", text])
    err = capsys.readouterr().err
    assert rc == 2 and "--seeds" in err and needle in err
    assert len(err.strip().splitlines()) == 1


def test_vary_and_convergence_sizes_take_ranges():
    assert parse_vary(["b1=0:0.2:3"]) == {"b1": [0.0, 0.1, 0.2]}
    assert parse_vary(["b1=0.1,0.2"]) == {"b1": [0.1, 0.2]}
    assert parse_ns("100:400:4") == [100, 200, 300, 400]
    assert parse_ns("128,256") == [128, 256]
    with pytest.raises(ParameterError) as err:
        parse_ns("100:100:1")
    assert err.value.name == "n"
