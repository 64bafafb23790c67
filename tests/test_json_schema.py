"""Every subcommand's ``--json`` against its JSON Schema (twistkit.cli.schemas), on one fast
real run each; the schemas themselves; the one writer that turns non-finite numbers into
null."""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import jsonschema
import pytest

from _reproduce_smoke import smoke_report  # noqa: F401  (fixture)
from twistkit.cli import build_parser, main
from twistkit.cli.common import json_ready, json_text
from twistkit.cli.schemas import SCHEMA_NAMES, load_schema

ROOT = Path(__file__).resolve().parents[1]
SCHEMAS = ROOT / "src" / "twistkit" / "cli" / "schemas"
SMALL = ["--n", "20", "--b1", "0.6", "--b3", "0.5"]


def _validate(name: str, out: str) -> object:
    assert '"inf"' not in out and '"nan"' not in out and "Infinity" not in out
    assert "NaN" not in out
    doc = json.loads(out)
    jsonschema.Draft202012Validator(load_schema(name)).validate(doc)
    return doc


def _run(capsys, argv: list[str]) -> str:
    assert main(argv) == 0
    return capsys.readouterr().out


def _subcommands_with_json() -> set[str]:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return {name for name, p in sub.choices.items()
            if any("--json" in a.option_strings for a in p._actions)}


def test_every_subcommand_with_json_has_a_schema_and_nothing_else_has_one():
    assert _subcommands_with_json() == set(SCHEMA_NAMES)
    assert {p.name.removesuffix(".schema.json") for p in SCHEMAS.glob("*.schema.json")} == \
        set(SCHEMA_NAMES)


@pytest.mark.parametrize("name", SCHEMA_NAMES)
def test_schema_is_valid_draft_2020_12_and_describes_every_field(name):
    schema = load_schema(name)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    jsonschema.Draft202012Validator.check_schema(schema)
    assert schema["description"]

    def walk(node, where):
        for key, sub in (node.get("properties") or {}).items():
            assert sub.get("description"), f"{name}: {where}{key} has no description"
            walk(sub, f"{where}{key}.")
        if isinstance(node.get("items"), dict):
            walk(node["items"], where)
        for alt in node.get("oneOf", []):
            walk(alt, where)

    walk(schema, "")


def test_schemas_are_package_data():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    data = meta["tool"]["setuptools"]["package-data"]
    assert data["twistkit.cli.schemas"] == ["*.schema.json"]
    assert "jsonschema" in " ".join(meta["project"]["optional-dependencies"]["test"])


def test_json_writer_turns_non_finite_numbers_into_null():
    obj = {"a": math.inf, "b": [-math.inf, math.nan, 1.5], "c": {"d": float("nan")}, "e": 2}
    assert json_ready(obj) == {"a": None, "b": [None, None, 1.5], "c": {"d": None}, "e": 2}
    text = json_text(obj)
    assert json.loads(text) == json_ready(obj) and "Infinity" not in text


def test_simulate(capsys):
    doc = _validate("simulate", _run(capsys, ["simulate", *SMALL, "--t-end", "5", "--json"]))
    assert doc["nsteps"] > 0 and doc["nfev"] > doc["nsteps"]


def test_simulate_sde_names_its_scheme_and_noise_drift_does_not_oscillate(capsys):
    out = _run(capsys, ["simulate", *SMALL, "--t-end", "20", "--noise", "1e-3", "--json"])
    doc = _validate("simulate", out)
    assert doc["method"].startswith("sde-") and doc["nsteps"] == 2000
    assert doc["oscillating"] is False and doc["rotation_period"] is None


def test_theory_hopf_period_is_null_without_hopf(capsys):
    doc = _validate("theory", _run(capsys, ["theory", "--q", "1", "--json"]))
    assert doc["bifurcation"] == "pitchfork" and doc["hopf_period"] is None
    doc = _validate("theory", _run(capsys, ["theory", "--q", "2", "--sigma", "pi/3", "--b1",
                                            "0.255", "--b3", "0.5", "--n", "100", "--json"]))
    assert doc["hopf_period"] > 0


def test_theory_robustness_keys(capsys):
    _validate("theory", _run(capsys, ["theory", "--q", "1", "--b1", "0.3", "--b3", "0.5",
                                      "--n", "40", "--delay", "1", "--noise", "1e-4",
                                      "--omega-spread", "0.01", "--controlled", "every:2",
                                      "--json"]))


def test_theory_kernel(capsys):
    _validate("theory", _run(capsys, ["theory", "--q", "1", "--kernel", "exp:0.2", "--b1",
                                      "0.3", "--n", "50", "--json"]))


def test_table1(capsys):
    doc = _validate("table1", _run(capsys, ["table1", "--json"]))
    assert len(doc) > 0


def test_sweep_and_bifurcation(capsys, tmp_path):
    fast = ["--n", "20", "--t-end", "10", "--threads", "--workers", "1", "--json"]
    doc = _validate("sweep", _run(capsys, ["sweep", *fast, "--b3", "0.5", "--grid",
                                           "b1=0.2:0.3:2", "--out", str(tmp_path / "s")]))
    assert doc["dims"] == {"b1": 2}
    doc = _validate("bifurcation", _run(capsys, ["bifurcation", *fast, "--b1", "0.1:0.3:3",
                                                 "--out", str(tmp_path / "b")]))
    assert doc["b1"] == [0.1, 0.2, 0.3]


def test_continue(capsys):
    _validate("continue", _run(capsys, ["continue", "--n", "20", "--to", "0.1", "--max-steps",
                                        "20", "--at", "0.3", "--json"]))


def test_ensemble(capsys):
    doc = _validate("ensemble", _run(capsys, ["ensemble", *SMALL, "--t-end", "5", "--vary",
                                              "b1=0.5,0.6", "--seeds", "0:1:2", "--workers",
                                              "1", "--json"]))
    assert [m["seed"] for m in doc["members"]] == [0, 1, 0, 1]


def test_basin_single_and_grid(capsys, tmp_path):
    fast = ["--n", "20", "--t-max", "100", "--t-segment", "50", "--workers", "1", "--json"]
    _validate("basin", _run(capsys, ["basin", *fast, "--samples", "4"]))
    doc = _validate("basin", _run(capsys, ["basin", *fast, "--samples", "3", "--grid",
                                           "b1=0.2:0.3:2", "--out", str(tmp_path / "g")]))
    assert [p["b1"] for p in doc["grid"]] == [0.2, 0.3]
    on_disk = (tmp_path / "g" / "basin-summary.json").read_text()
    assert "NaN" not in on_disk and "Infinity" not in on_disk


def test_convergence(capsys):
    _validate("convergence", _run(capsys, ["convergence", "--n", "16,32", "--t-end", "2",
                                           "--json"]))


def test_warmup(capsys):
    _validate("warmup", _run(capsys, ["warmup", "--serial-only", "--no-native", "--json"]))


@pytest.mark.slow
def test_benchmark(capsys):
    _validate("benchmark", _run(capsys, ["benchmark", "--quick", "--no-kuramoto",
                                         "--no-cold-start", "--rhs-max-n", "10000",
                                         "--scale-n", "1000", "--scale-t", "1", "--json"]))


@pytest.mark.slow
def test_reproduce(smoke_report):  # noqa: F811  (the session's smoke reproduction)
    _, first = smoke_report
    doc = _validate("reproduce", json.dumps(first))
    assert doc["mode"] == "smoke"
