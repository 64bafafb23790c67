"""theory_report under partial control: critical_b1, stabilisable and stable agree."""

from __future__ import annotations

import pytest

from twistkit.theory.report import FULL_CONTROL_KEYS, TheoryPoint, theory_report


def _report(b1, controlled, n=40):
    return theory_report(TheoryPoint(q=1, kappa=0.4, b3=0.5, b1=b1, n=n),
                         perturbations={"controlled": controlled})


@pytest.mark.parametrize("b1, controlled, n", [(0.3, "every:2", 40), (5.0, "every:3", 24)])
def test_unstabilisable_partial_control_is_unstable_with_no_critical_gain(b1, controlled, n):
    d = _report(b1, controlled, n)
    assert d["stabilisable"] is False and d["critical_b1"] is None
    assert d["stable"] is False and d["partial_abscissa"] > 0
    # the full-control values stay, under their own names
    assert d["stable_full_control"] is True and d["critical_b1_full_control"] > 0
    assert not any(k in d for k in FULL_CONTROL_KEYS if k not in ("critical_b1", "stable"))


@pytest.mark.parametrize("controlled", ["every:2", "fraction:0.8"])
def test_stable_exactly_above_the_partial_critical_gain(controlled):
    d = _report(None, controlled, n=24)
    assert d["stabilisable"] is True and "stable" not in d  # no --b1: no stability
    b1c = d["critical_b1"]
    above, below = _report(1.01 * b1c, controlled, n=24), _report(0.99 * b1c, controlled, n=24)
    assert above["stable"] and above["stabilisable"] and above["partial_abscissa"] < 0
    assert not below["stable"] and below["partial_abscissa"] > 0


def test_every_node_controlled_keeps_the_plain_keys():
    d = _report(0.3, "all")
    assert "critical_b1_full_control" not in d and "partial_abscissa" not in d
    assert d["n_controlled"] == 40 and isinstance(d["stable"], bool)
