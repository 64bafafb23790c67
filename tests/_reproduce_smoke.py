"""Shared fixture: one smoke reproduction (n = 100, t = 50) through the CLI, per session."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"


def run_cli(args: list[str], timeout: float = 240) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    return subprocess.run([sys.executable, "-m", "twistkit", *args], capture_output=True,
                          text=True, timeout=timeout, env=env, check=False)


_CACHE: dict = {}


@pytest.fixture(scope="session")
def smoke_report(tmp_path_factory):
    """``(out_dir, first_run_stdout_json)`` of ``twistkit reproduce --smoke``.

    Imported by two test modules; the result is memoised here so the reproduction runs once
    per session.
    """
    if "report" not in _CACHE:
        out = tmp_path_factory.mktemp("reproduce") / "report"
        proc = run_cli(["reproduce", "--smoke", "--out", str(out), "--workers", "2", "--json"])
        assert proc.returncode == 0, proc.stderr[-3000:]
        _CACHE["report"] = (out, json.loads(proc.stdout))
    return _CACHE["report"]
