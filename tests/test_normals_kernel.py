"""The compiled normal generator (solve/kernels/_normals.py): its law and its stream."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from twistkit.solve.kernels._normals import ZIG_R, fill_normals, normal_state


def _draw(seed: int, m: int) -> np.ndarray:
    out = np.empty(m)
    fill_normals(normal_state(seed), out)
    return out


def test_stream_is_fixed_by_the_seed_and_not_by_the_cuts():
    ref = _draw(3, 1000)
    s = normal_state(3)
    parts = [np.empty(k) for k in (1, 332, 600, 67)]
    for part in parts:
        fill_normals(s, part)
    assert np.array_equal(np.concatenate(parts), ref)
    assert not np.allclose(_draw(4, 1000), ref)


def test_moments_and_distribution_are_standard_normal():
    """2e6 draws: mean, variance and kurtosis within 5 standard errors; Kolmogorov-Smirnov
    and a 200-bin chi-square (equal-probability bins) do not reject at 1e-4."""
    x = _draw(11, 2_000_000)
    m = x.size
    assert abs(x.mean()) < 5 / np.sqrt(m)
    assert abs(x.var() - 1) < 5 * np.sqrt(2 / m)
    assert abs(stats.kurtosis(x)) < 5 * np.sqrt(24 / m)
    assert stats.kstest(x, "norm").pvalue > 1e-4
    edges = stats.norm.ppf(np.linspace(0, 1, 201))
    counts, _ = np.histogram(x, edges)
    assert stats.chisquare(counts).pvalue > 1e-4


@pytest.mark.parametrize("a", [1.0, 2.5, ZIG_R, 4.0])
def test_tails_have_their_normal_weight(a):
    """The wedges and the tail beyond the base strip (x > ZIG_R) are drawn with their weight:
    P(|x| > a) within 5 binomial standard errors."""
    x = _draw(5, 4_000_000)
    p = 2 * stats.norm.sf(a)
    assert abs(np.mean(np.abs(x) > a) - p) < 5 * np.sqrt(p * (1 - p) / x.size)
    assert np.all(np.isfinite(x))
