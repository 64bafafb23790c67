"""The first ``twistkit simulate`` on an empty numba cache (``solve/kernels/coldstart.py``).

conftest sets ``TWISTKIT_COLD_START=compile`` for the suite, so that no other test depends
on the state of the cache; the tests here set it back where they need the default.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("numba")

from twistkit.solve.kernels import PARALLEL_MIN_N, _native, build, coldstart  # noqa: E402

ARGS = ["simulate", "--n", "200", "--q", "1", "--kappa", "0.4", "--b1", "0.4", "--b3", "0.5",
        "--t-end", "60", "--save-every", "2", "--json"]


@pytest.fixture
def empty_cache(tmp_path, monkeypatch):
    """An empty ``NUMBA_CACHE_DIR`` (what a fresh clone sees) and the default mode."""
    cache = tmp_path / "numba-cache"
    cache.mkdir()
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(cache))
    monkeypatch.delenv(coldstart.ENV, raising=False)
    return cache


def _cli(args, env_extra=None, timeout=120):
    env = {**os.environ, **(env_extra or {})}
    src = str(Path(__file__).resolve().parents[1] / "src")
    env["PYTHONPATH"] = src + os.pathsep + env.get("PYTHONPATH", "")
    proc = subprocess.run([sys.executable, "-m", "twistkit", *args], capture_output=True,
                          text=True, env=env, timeout=timeout)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout), proc.stderr


def test_mode_reads_the_environment(monkeypatch):
    monkeypatch.setenv(coldstart.ENV, "compile")
    assert coldstart.mode() == "compile"
    monkeypatch.setenv(coldstart.ENV, " Compile ")
    assert coldstart.mode() == "compile"
    monkeypatch.setenv(coldstart.ENV, "background")
    assert coldstart.mode() == "background"
    monkeypatch.delenv(coldstart.ENV)
    assert coldstart.mode() == "background"


def test_small_enough_bounds():
    assert coldstart.small_enough(1000, 1000.0)
    assert coldstart.small_enough(1000, coldstart.MAX_WORK / 1000)
    assert not coldstart.small_enough(1000, coldstart.MAX_WORK / 1000 * 1.01)
    assert not coldstart.small_enough(PARALLEL_MIN_N, 1.0)  # threaded size: compile
    assert coldstart.small_enough(PARALLEL_MIN_N - 1, 1.0)


def _fake_index(d: Path, prefix: str, mtime: float) -> None:
    f = d / f"{prefix}125.py311.nbi"
    f.write_bytes(b"")
    os.utime(f, (mtime, mtime))


def test_serial_ready_needs_both_entries_newer_than_the_sources(empty_cache, monkeypatch):
    monkeypatch.setenv("TWISTKIT_NATIVE", "0")  # numba's index only
    assert not coldstart.serial_ready()
    (d,) = build._numba_cache_dirs()
    assert d.parent == empty_cache and d.name.startswith("kernels_")
    d.mkdir()
    newest = _native.sources_mtime()
    _fake_index(d, "_dop853.advance-", newest + 10)
    assert not coldstart.serial_ready()  # advance_lean missing
    _fake_index(d, "_dop853.advance_lean-", newest - 10)
    assert not coldstart.serial_ready()  # stale: older than the sources
    _fake_index(d, "_dop853.advance_lean-", newest + 10)
    assert coldstart.serial_ready()


def test_serial_ready_with_the_native_library(empty_cache, monkeypatch):
    monkeypatch.delenv("TWISTKIT_NATIVE", raising=False)
    assert not coldstart.serial_ready()
    lib = empty_cache / _native.library_name()
    lib.write_bytes(b"")
    assert coldstart.serial_ready()
    monkeypatch.setenv("TWISTKIT_NATIVE", "0")  # switched off: the library does not count
    assert not coldstart.serial_ready()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="flock, Linux")
def test_a_held_lock_means_no_second_warmup(empty_cache):
    path = coldstart._lock_path()
    assert path is not None and path.parent == empty_cache
    assert not coldstart.warmup_running()
    fh = coldstart._try_lock(path)
    assert fh is not None
    try:
        assert coldstart.warmup_running()
        assert coldstart.start_background_warmup() is None
        assert coldstart.run_background() == 0  # a second warm-up exits at once
    finally:
        fh.close()
    assert not coldstart.warmup_running()


@pytest.mark.skipif(os.name != "posix", reason="flock")
def test_a_failed_background_warmup_is_recorded_and_not_retried(empty_cache, monkeypatch):
    from twistkit.models.spec import ModelSpec

    def broken(**kwargs):
        raise RuntimeError("no compiler today")

    monkeypatch.setattr(build, "warm_up", broken)
    assert coldstart.background_state() == "start"
    assert coldstart.run_background() == 1
    marker = coldstart._marker(coldstart._lock_path())
    assert marker.read_text().strip() == "RuntimeError: no compiler today"
    assert coldstart.background_state() == "failed"
    assert coldstart.start_background_warmup() is None
    # nothing would warm the cache: the run compiles in the foreground (where errors show)
    assert coldstart.plan_cold_start(1000, 100.0, ModelSpec("km")) is None


def test_no_writable_cache_folder_means_no_fallback(empty_cache, monkeypatch):
    from twistkit.models.spec import ModelSpec

    monkeypatch.setattr(coldstart, "_lock_path", lambda: None)
    assert coldstart.background_state() == "unavailable"
    assert coldstart.start_background_warmup() is None
    assert coldstart.plan_cold_start(1000, 100.0, ModelSpec("km")) is None


def test_explicit_choices_never_fall_back(empty_cache):
    """With --method or --backend, or TWISTKIT_COLD_START=compile, the run is what was asked
    (here: the numba-free reference, so nothing is compiled)."""
    for extra in (["--method", "DOP853", "--backend", "numpy"], ["--backend", "numpy",
                                                                 "--method", "RK45"]):
        out, err = _cli(ARGS + extra)
        assert "cold_start" not in out and err == ""
        assert out["method"] == extra[extra.index("--method") + 1]
        assert out["backend"] == "numpy"
    assert not any(empty_cache.iterdir())  # no warm-up was started


def test_cold_start_decision_in_process(empty_cache, monkeypatch):
    from twistkit.models.perturbations import Perturbations
    from twistkit.models.spec import ModelSpec

    started = []
    monkeypatch.setattr(coldstart, "start_background_warmup", lambda: started.append(1) or 7)
    monkeypatch.setattr(coldstart, "background_state", lambda: "start")
    plan = coldstart.plan_cold_start
    plain = ModelSpec("km")
    assert plan(1000, 1000.0, plain).report()["background_warmup_pid"] == 7
    assert plan(1000, 1e5, plain) is None  # long: compile
    noisy = ModelSpec("km", perturbations=Perturbations(noise=1e-4))
    assert plan(1000, 100.0, noisy) is None  # the SDE integrator, not DOP853
    assert plan(1000, 10.0, plain, method="dop853-numba") is None
    monkeypatch.setenv(coldstart.ENV, "compile")
    assert plan(1000, 10.0, plain) is None
    assert started == [1]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="flock, Linux")
def test_first_run_uses_the_reference_and_warms_the_cache(empty_cache):
    """Empty cache: the run takes SciPy's DOP853 on the NumPy rhs, says so, agrees with the
    compiled run within the integration tolerance, and leaves a background warm-up that
    makes the next run compiled."""
    out, err = _cli(ARGS)
    cold = out["cold_start"]
    assert out["method"] == "DOP853" and out["backend"] == "numpy"
    assert cold["used"] == {"method": "DOP853", "backend": "numpy"}
    assert isinstance(cold["background_warmup_pid"], int)
    assert "TWISTKIT_COLD_START=compile" in err and len(err.strip().splitlines()) == 1
    # a second run while the warm-up compiles: again the reference, no second warm-up
    deadline = time.monotonic() + 20
    while not coldstart.warmup_running() and time.monotonic() < deadline:
        time.sleep(0.05)
    if coldstart.warmup_running():
        again, _ = _cli(ARGS)
        assert again.get("cold_start", {}).get("background_warmup_pid") is None
    deadline = time.monotonic() + 300
    while coldstart.warmup_running() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not coldstart.warmup_running(), "background warm-up still running after 300 s"
    assert coldstart.serial_ready()
    warm, err2 = _cli(ARGS)
    assert "cold_start" not in warm and err2 == ""
    assert warm["method"] == "dop853-numba" and warm["backend"] == "numba"
    # same scheme and step control: same observables within the tolerance (rtol 1e-10,
    # atol 1e-12 over t = 60 of a contracting run: global errors of order 1e-9)
    for key in ("max_deviation", "r", "order_parameter"):
        assert abs(warm[key] - out[key]) <= 1e-7 * max(1.0, abs(out[key])), key
    assert abs(warm["nfev"] - out["nfev"]) <= 0.03 * out["nfev"]
    assert np.isfinite(warm["wall_s"])


@pytest.mark.skipif(os.name != "posix", reason="flock")
def test_wait_for_warmup_blocks_until_the_lock_is_released(empty_cache):
    import threading

    assert coldstart.wait_for_warmup() is False  # none running: returns at once
    fh = coldstart._try_lock(coldstart._lock_path())
    assert fh is not None
    released = []

    def release():
        time.sleep(0.3)
        released.append(time.monotonic())
        fh.close()

    threading.Thread(target=release).start()
    assert coldstart.wait_for_warmup() is True
    assert released and time.monotonic() >= released[0]
    assert not coldstart.warmup_running()
