"""Welch's test and Hedges' g as the claims tables report them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adrl.experiments.claims import format_test, paired_t, welch, welch_t


def test_welch_matches_the_textbook_formula():
    a, b = np.array([19.1, 20.3, 18.7, 21.0, 19.9]), np.array([22.4, 23.1, 21.8, 24.0])
    result = welch(a, b)
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    t = (a.mean() - b.mean()) / math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))
    assert result["t"] == pytest.approx(t) and result["df"] == pytest.approx(df)
    assert result["diff"] == pytest.approx(a.mean() - b.mean()) and result["significant"]
    assert result["p"] < 0.01 and result["hedges_g"] < -2


def test_welch_and_the_paired_test_are_scipys_to_the_bit():
    """welch_t spares a small run scipy.stats' import (issue #36) and must change no summary's bytes."""
    from scipy import stats

    rng = np.random.default_rng(7)
    for _ in range(2000):
        n, m = rng.integers(2, 30, size=2)
        scale = rng.choice([1e-6, 1.0, 1e4])
        a, b = rng.normal(100, 5, n) * scale, rng.normal(101, rng.uniform(0.1, 20), m) * scale
        if rng.random() < 0.1:
            b = np.full(m, 100.0 * scale)  # one side without spread
        expected = stats.ttest_ind(a, b, equal_var=False)
        t, p = welch_t(a, b)
        assert (t.hex(), p.hex()) == (float(expected.statistic).hex(), float(expected.pvalue).hex())
        va, vb = a.var(ddof=1) / n, b.var(ddof=1) / m
        df = (va + vb) ** 2 / (va ** 2 / (n - 1) + vb ** 2 / (m - 1))
        half = welch(a, b)["diff_ci95"]
        assert half == float(stats.t.ppf(0.975, df)) * math.sqrt(va + vb)
        if n == m:
            expected = stats.ttest_rel(a, b)
            assert tuple(x.hex() for x in paired_t(a, b)) == (float(expected.statistic).hex(),
                                                               float(expected.pvalue).hex())


def test_groups_from_one_distribution_are_rarely_significant():
    rng = np.random.default_rng(3)
    significant = sum(welch(rng.normal(0, 1, 20), rng.normal(0, 1, 20))["significant"] for _ in range(400))
    assert 5 <= significant <= 40, "about 5% false positives at p < 0.05"


def test_degenerate_groups_say_so():
    assert math.isnan(welch(np.array([1.0]), np.array([2.0, 3.0]))["p"])
    same = welch(np.array([2.0, 2.0]), np.array([2.0, 2.0]))
    assert same["p"] == 1.0 and not same["significant"]
    assert format_test(same) == "+0.00 (p = 1.000, g = n/a)"
