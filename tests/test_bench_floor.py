"""Item (i): the ring rhs in both designs against their traffic floors (bench/floor.py)."""

from __future__ import annotations

from twistkit.bench.floor import DESIGNS, bench_rhs_floor
from twistkit.bench.report import _floor_lines


def test_floor_item_takes_rounds_of_both_designs_and_names_the_faster():
    res = bench_rhs_floor(30_000, rounds=3, repeats=1, min_time=0.0)
    assert res["rounds"] == 3 and set(res["designs"]) == set(DESIGNS)
    for mode in ("one_core", "threads"):
        part = res[mode]
        for key in ("floor", "recompute_floor", "stored", "recompute"):
            runs = part[f"{key}_runs"]
            assert len(runs) == 3 and all(x > 0 for x in runs)
            assert min(runs) <= part[f"{key}_ns"] <= max(runs)
        # less traffic: the recompute design's floor lies below the stored design's
        assert part["recompute_floor_ns"] < part["floor_ns"]
        fast = "stored" if part["stored_ns"] <= part["recompute_ns"] else "recompute"
        assert part["faster"] == fast
    assert res["floor_ns_per_osc"]["one_core"] == res["one_core"]["floor_ns"]
    text = "\n".join(_floor_lines(res))
    assert "against its traffic floor" in text and "| one core | 1 |" in text
