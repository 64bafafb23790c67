"""What a command imports: each subcommand loads only the libraries its run uses.

The property is checked on the modules ``python -X importtime`` lists, not on times.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest

#: Never needed by a run that writes no file and draws no figure.
NEVER = ("matplotlib", "dask", "distributed", "xarray", "pandas", "zarr", "h5py", "h5netcdf",
         "jinja2", "tqdm")
#: Not needed by the compiled ODE path (the ahead-of-time library, which loads no numba; the
#: numba path itself reads DOP853's tableau from scipy.integrate).
NOT_COMPILED = ("scipy.integrate", "scipy.optimize", "scipy.sparse.linalg", "scipy.fft",
                "scipy.special")


def _imported(*args: str) -> tuple[set[str], str]:
    proc = subprocess.run([sys.executable, "-X", "importtime", "-m", "twistkit", *args],
                          capture_output=True, text=True, timeout=600,
                          env={**os.environ, "TWISTKIT_COLD_START": "compile"})
    assert proc.returncode == 0, proc.stderr[-2000:]
    return set(re.findall(r"^import time:.*\|\s+([\w.]+)\s*$", proc.stderr, re.M)), proc.stdout


def test_a_tiny_simulate_loads_no_plotting_tables_cluster_or_solver_library():
    args = ("simulate", "--n", "10", "--t-end", "1", "--json")
    mods, out = _imported(*args)
    if "numba" in mods:  # the kernels were compiled by this call: the next one loads them
        mods, out = _imported(*args)
    assert '"dop853-numba"' in out
    assert "twistkit.experiments.simulate" in mods and "numpy" in mods  # the list is read
    assert not [m for m in NEVER if m in mods]
    if "numba" not in mods:  # the ahead-of-time library ran
        assert not [m for m in NOT_COMPILED if m in mods]


@pytest.mark.parametrize("args", [("--help",), ("simulate", "--help"), ("benchmark", "--help")])
def test_help_loads_no_numerical_library(args):
    mods, out = _imported(*args)
    assert "usage" in out
    assert not [m for m in ("numpy", "scipy", "numba", *NEVER) if m in mods]


def test_a_noisy_tiny_simulate_loads_no_scipy_solver():
    mods, out = _imported("simulate", "--n", "10", "--t-end", "1", "--noise", "1e-4",
                          "--dt", "0.01", "--json")
    assert '"sde-sra1"' in out
    assert not [m for m in (*NEVER, "scipy.integrate", "scipy.optimize", "scipy.sparse.linalg")
                if m in mods]
