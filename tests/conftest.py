"""Shared fixtures for the twistkit test suite."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"

# A cold numba cache must not change what a CLI call runs (twistkit.solve.kernels.coldstart):
# every test, and every CLI subprocess it starts, compiles what it needs.
# tests/test_coldstart.py tests the default behaviour itself.
os.environ.setdefault("TWISTKIT_COLD_START", "compile")


@pytest.fixture
def subprocess_env() -> dict[str, str]:
    """Environment for CLI subprocesses: the checkout's ``src`` first on PYTHONPATH."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(SRC) + os.pathsep + env.get("PYTHONPATH", "")
    env.setdefault("MPLBACKEND", "Agg")
    return env


@pytest.fixture
def python() -> str:
    return sys.executable


def pytest_collection_modifyitems(config, items):
    """Group tests for ``pytest -n`` (pytest-xdist, ``--dist loadgroup``): the tests of one
    module share a worker, so module-scoped fixtures are built once, and every test that uses
    the smoke reproduction shares one worker, so the reproduction runs once."""
    for item in items:
        if "smoke_report" in getattr(item, "fixturenames", ()):
            group = "smoke-reproduction"
        else:
            group = item.nodeid.split("::", 1)[0]
        item.add_marker(pytest.mark.xdist_group(group))
