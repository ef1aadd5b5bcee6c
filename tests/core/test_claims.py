"""Welch's test and Hedges' g as the claims tables report them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adrl.experiments.claims import format_test, welch


def test_welch_matches_the_textbook_formula():
    a, b = np.array([19.1, 20.3, 18.7, 21.0, 19.9]), np.array([22.4, 23.1, 21.8, 24.0])
    result = welch(a, b)
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    t = (a.mean() - b.mean()) / math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))
    assert result["t"] == pytest.approx(t) and result["df"] == pytest.approx(df)
    assert result["diff"] == pytest.approx(a.mean() - b.mean()) and result["significant"]
    assert result["p"] < 0.01 and result["hedges_g"] < -2


def test_groups_from_one_distribution_are_rarely_significant():
    rng = np.random.default_rng(3)
    significant = sum(welch(rng.normal(0, 1, 20), rng.normal(0, 1, 20))["significant"] for _ in range(400))
    assert 5 <= significant <= 40, "about 5% false positives at p < 0.05"


def test_degenerate_groups_say_so():
    assert math.isnan(welch(np.array([1.0]), np.array([2.0, 3.0]))["p"])
    same = welch(np.array([2.0, 2.0]), np.array([2.0, 2.0]))
    assert same["p"] == 1.0 and not same["significant"]
    assert format_test(same) == "+0.00 (p = 1.000, g = n/a)"
