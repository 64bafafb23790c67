"""``twistkit theory`` and ``twistkit table1``."""

from __future__ import annotations

import csv
import io
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from twistkit.cli import main
from twistkit.theory import PUBLISHED_TABLE1, analyse

SRC = Path(__file__).resolve().parents[1] / "src"

KEYS = ["zeta0", "kappa_q", "b1q", "critical_b1", "critical_mode", "beta1", "beta2", "delta1",
        "delta2", "rho1", "rho2", "mu2q", "nuq", "nu2q", "c1", "c2", "beta1bar", "beta1sigma",
        "beta", "beta_numerical", "bifurcation", "supercritical", "hypotheses_hold"]


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "twistkit", *args],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(SRC)},
        timeout=120,
    )


def test_theory_json_keys_and_values():
    out = cli("theory", "--q", "2", "--kappa", "2/5", "--sigma", "pi/3", "--b3", "0.5",
              "--b1", "0.25", "--n", "1000", "--json")
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    for k in KEYS + ["stable", "predicted_r", "hopf_period", "finite_n_critical_b1",
                     "finite_n_critical_mode", "predicted_r_finite_n"]:
        assert k in d, k
    assert d["bifurcation"] == "hopf" and d["supercritical"] and d["hypotheses_hold"]
    assert d["beta"] == pytest.approx(d["beta_numerical"], rel=1e-10)
    assert d["kappa"] == 0.4 and d["sigma"] == pytest.approx(math.pi / 3)
    assert d["stable"] is False  # 0.25 < b1q = 0.264
    assert d["predicted_r"] == pytest.approx(math.sqrt((d["b1q"] - 0.25) / d["beta"]))
    assert d["predicted_r_finite_n"] == pytest.approx(
        math.sqrt((d["finite_n_critical_b1"] - 0.25) / d["beta"]))
    assert d["hopf_period"] == pytest.approx(2 * math.pi / d["nuq"])
    assert d == json.loads(json.dumps(analyse(2, 0.4, math.pi / 3, 0.5, b1=0.25, n=1000)))


def test_theory_pitchfork_text(capsys):
    assert main(["theory", "--q", "1", "--kappa", "0.5", "--b3", "0.5"]) == 0
    text = capsys.readouterr().out
    assert "pitchfork" in text and "beta_numerical" in text
    assert "predicted_r" not in text


@pytest.mark.parametrize(
    "args,name",
    [(["--kappa", "0.7"], "--kappa"), (["--sigma", "2"], "--sigma"), (["--q", "0"], "--q"),
     (["--q", "x"], "--q"), (["--b3", "-1"], "--b3"), (["--b1", "-0.1"], "--b1"),
     (["--n", "3", "--q", "2"], "--n"), (["--kappa", "__import__('os')"], "--kappa"),
     # refused before any work of size q (1e9 used to run out of memory first, exit 1)
     (["--q", "1e9"], "--q"), (["--q", "1e9", "--kernel", "exp:0.1"], "--q")],
)
def test_theory_bad_input(args, name, capsys):
    assert main(["theory", *args]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and name in lines[0] and "Traceback" not in err


def test_theory_bad_input_subprocess():
    out = cli("theory", "--kappa", "0.7")
    assert out.returncode == 2 and "--kappa" in out.stderr and "Traceback" not in out.stderr


def test_table1_text_shows_every_published_entry():
    out = cli("table1")
    assert out.returncode == 0, out.stderr
    n_entries = 0
    for quantity, entries in PUBLISHED_TABLE1.items():
        for (_kappa, _q), text in entries.items():
            assert text in out.stdout, (quantity, text)
            n_entries += 1
    assert n_entries == 45
    assert "DIFFERS" in out.stdout and "rho2" in out.stdout


def test_table1_json_and_csv(capsys):
    assert main(["table1", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == 9 * 4 + 9 * 4  # kappa = 0.5 column expanded to q = 1..4
    flagged = {(r["quantity"], r["kappa"], r["q"]) for r in rows if r["flagged"]}
    assert all(f[0] == "rho2" for f in flagged) and len(flagged) == 8
    assert main(["table1", "--csv"]) == 0
    data = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert len(data) == len(rows) and "published_text" in data[0]
    assert main(["table1", "--precision", "x"]) == 2
