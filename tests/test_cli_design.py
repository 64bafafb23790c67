"""``twistkit design``: the report, ``--json`` against its schema, the infeasible exit status
with the conflict, one-line bad-input errors and the figure."""

from __future__ import annotations

import json

import jsonschema
import pytest

from twistkit.cli import main
from twistkit.cli.schemas import load_schema

BASE = ["design", "--n", "40", "--q", "2", "--kappa", "0.4"]


def _json(capsys, argv, rc=0):
    assert main(argv + ["--json"]) == rc
    doc = json.loads(capsys.readouterr().out)
    jsonschema.Draft202012Validator(load_schema("design")).validate(doc)
    return doc


def test_feasible_json_validates_and_holds_the_optimum(capsys):
    doc = _json(capsys, BASE + ["--margin", "0.1", "--delay-max", "1.5", "--b3-max", "1"])
    assert doc["feasible"] and doc["gains"]["b1"] == pytest.approx(0.622167513, abs=1e-8)
    assert doc["gains"]["b3"] == 0.0 and doc["controlled"] == "all"
    names = [r["name"] for r in doc["requirements"]]
    assert names == ["margin", "delay_max", "b3_max"]
    assert all(r["slack"] >= 0 for r in doc["requirements"])
    assert doc["certificate"]["critical_delay"] > 1.5 and doc["verify"] is None
    assert doc["evaluations"] > 0


def test_infeasible_exits_1_with_the_conflict(capsys):
    doc = _json(capsys, BASE + ["--margin", "0.1", "--delay-max", "1.75"], rc=1)
    assert doc["feasible"] is False and doc["gains"] is None
    err = capsys.readouterr().err
    assert main(BASE + ["--margin", "0.1", "--delay-max", "1.75"]) == 1
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "margin 0.1 needs b1 >= 0.6222" in lines[0]
    assert "delay-max 1.75 needs" in lines[0] and "infeasible" in out


def test_text_report(capsys):
    assert main(BASE + ["--noise", "1e-3", "--rms-max", "0.03"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("optimum: b1 = 1.28886") and "rms_max" in out
    assert "evaluations:" in out


@pytest.mark.parametrize("argv, flag", [
    (["--margin", "-1"], "--margin"),
    (["--margin", "0.1", "--objective", "b2"], "--objective"),
    (["--noise", "1e-3"], "--noise"),
    (["--margin", "0.1", "--controlled", "every:x"], "--controlled"),
    (["--basin-min", "1.5"], "--basin-min"),
    (["--margin", "0.1", "--plot", "out.txt"], "--plot"),
    (["--margin", "0.1", "--init", "uniform"], "--init"),
])
def test_bad_input_exits_2_with_one_line(capsys, argv, flag):
    assert main(BASE + argv) == 2
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and flag in lines[0] and out == ""


def test_objective_weight_parses(capsys):
    doc = _json(capsys, BASE + ["--r-max", "0.2", "--b3-max", "2", "--objective",
                                "b1+0.02*b3"])
    assert doc["state"] == "modulated" and doc["gains"]["b3"] == pytest.approx(2.0)
    assert doc["certificate"]["r"] <= 0.2


def test_plot_writes_the_feasible_region(tmp_path, capsys):
    path = tmp_path / "region.png"
    assert main(BASE + ["--margin", "0.1", "--plot", str(path)]) == 0
    assert path.stat().st_size > 1000
