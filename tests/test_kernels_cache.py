"""numba's cache entries of a module older than the files it depends on are dropped."""

from __future__ import annotations

import os

from twistkit.solve.kernels import _cache


def _touch(path, mtime):
    path.write_text("x")
    os.utime(path, (mtime, mtime))


def test_stale_indexes_of_the_module_are_dropped(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    src = tmp_path / "pkg"
    src.mkdir()
    _touch(src / "mod.py", 1000.0)
    _touch(src / "dep.py", 2000.0)
    (d,) = _cache.numba_cache_dirs(src)
    assert d.parent == tmp_path / "cache" and d.name.startswith("pkg_")
    d.mkdir(parents=True)
    _touch(d / "mod.f-10.py311.nbi", 1500.0)  # older than dep.py: stale
    _touch(d / "mod.g-20.py311.nbi", 2500.0)  # newer: kept
    _touch(d / "mod.f-10.py311.1.nbc", 1500.0)  # data files: numba overwrites them
    _touch(d / "other.f-10.py311.nbi", 1500.0)  # another module: kept
    assert _cache.drop_stale_indexes(src / "mod.py", ["dep.py"]) == 1
    assert sorted(p.name for p in d.iterdir()) == [
        "mod.f-10.py311.1.nbc", "mod.g-20.py311.nbi", "other.f-10.py311.nbi"]
    assert _cache.drop_stale_indexes(src / "mod.py", ["dep.py"]) == 0


def test_missing_dependency_or_folder_changes_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "none"))
    _touch(tmp_path / "mod.py", 1000.0)
    assert _cache.drop_stale_indexes(tmp_path / "mod.py", ["missing.py"]) == 0
    assert _cache.drop_stale_indexes(tmp_path / "mod.py", []) == 0

