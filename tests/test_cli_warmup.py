"""``twistkit warmup``: compiles (or loads) the integrator's entry points and reports them."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("numba")

from twistkit.cli import main  # noqa: E402


def test_warmup_serial_json(capsys):
    assert main(["warmup", "--serial-only", "--no-native", "--json"]) == 0
    times = json.loads(capsys.readouterr().out)
    # the serial entry points only: no threaded twin, no native library was asked for
    assert sorted(times) == ["advance", "advance_lean"]
    assert all(v >= 0 for v in times.values())


def test_warmup_text(capsys):
    assert main(["warmup", "--serial-only", "--no-native"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("twistkit kernels ready in") and "advance_lean" in out


def test_warmup_rejects_unknown_option(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["warmup", "--threads", "3"])
    assert exc.value.code == 2
