"""Tests of the paper's comparisons: Welch's t-test and Hedges' g over the runs' final-window values.

A claim such as "Sarsa-AD finds shorter paths than Sarsa" compares two groups of
independent runs (one final-window mean per run). Welch's test does not assume
equal variances (a larger action set often changes the spread); Hedges' g is the
standardised difference with the small-sample correction, so "how much" is
reported beside "how sure". "Significant" means p < ALPHA (two-sided).
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

from ..json_files import why_null
from ..text_table import number

ALPHA = 0.05


def welch(treatment: np.ndarray, baseline: np.ndarray) -> dict[str, Any]:
    """Treatment minus baseline: mean difference (and the half-width of its 95% Welch interval), Welch's t, its
    degrees of freedom, two-sided p, Hedges' g."""
    a, b = np.asarray(treatment, dtype=float), np.asarray(baseline, dtype=float)
    diff = float(a.mean() - b.mean()) if len(a) and len(b) else math.nan  # none: no run's rollout reached the goal
    if len(a) < 2 or len(b) < 2:
        why = "fewer than two runs with a value on a side"
        return {"diff": diff, "t": math.nan, "df": math.nan, "p": math.nan, "hedges_g": math.nan,
                "significant": False, **why_null("diff", "no run with a value on a side"),
                **{k: v for name in ("t", "df", "p", "hedges_g") for k, v in why_null(name, why).items()}}
    va, vb = a.var(ddof=1), b.var(ddof=1)
    if va == 0 and vb == 0:  # identical constants: no spread to test against
        p = 1.0 if diff == 0 else 0.0
        return {"diff": diff, "t": math.nan, "df": math.nan, "p": p, "hedges_g": math.nan,
                "significant": p < ALPHA, **why_null("t", "no spread"), **why_null("df", "no spread"),
                **why_null("hedges_g", "no spread")}
    from scipy import special  # here, not at import: ~0.2 s that every `adrl` command would pay

    t, p = welch_t(a, b)
    df = (va / len(a) + vb / len(b)) ** 2 / (
        (va / len(a)) ** 2 / (len(a) - 1) + (vb / len(b)) ** 2 / (len(b) - 1))
    pooled = math.sqrt(((len(a) - 1) * va + (len(b) - 1) * vb) / (len(a) + len(b) - 2))
    correction = 1 - 3 / (4 * (len(a) + len(b)) - 9)
    g = diff / pooled * correction if pooled > 0 else math.nan
    half = float(special.stdtrit(df, 0.975)) * math.sqrt(va / len(a) + vb / len(b))
    return {"diff": diff, "t": t, "df": float(df), "p": p, "hedges_g": float(g),
            "significant": bool(p < ALPHA), "diff_ci95": half}


def welch_t(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Welch's t and its two-sided p, as ``scipy.stats.ttest_ind(a, b, equal_var=False)`` computes them, to the
    bit (tests/core/test_claims.py), from scipy.special alone: scipy.stats takes ~1 s to import, half of a small
    run's time (docs/performance.md)."""
    from scipy import special

    v1, v2 = _sample_variance(a) / len(a), _sample_variance(b) / len(b)
    df = (v1 + v2) ** 2 / (v1 ** 2 / (len(a) - 1) + v2 ** 2 / (len(b) - 1))
    t = (np.mean(a) - np.mean(b)) / np.sqrt(v1 + v2)
    return float(t), float(2 * special.stdtr(df, -np.abs(t)))


def paired_t(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """The paired t of ``a - b`` and its two-sided p, as ``scipy.stats.ttest_rel(a, b)`` computes them, to the bit,
    from scipy.special alone (as welch_t)."""
    from scipy import special

    change = a - b
    t = np.mean(change) / np.sqrt(_sample_variance(change) / len(change))
    return float(t), float(2 * special.stdtr(float(len(change) - 1), -np.abs(t)))


def _sample_variance(x: np.ndarray) -> np.floating:
    """scipy.stats' variance with ddof 1: the mean square deviation times n / (n - 1)."""
    n = float(len(x))
    return np.mean((x - np.mean(x)) ** 2) * (n / (n - 1))


def format_test(test: dict[str, Any]) -> str:
    """'-1.23 (p = 0.004, g = -0.95)': the difference, its p-value and effect size."""
    p = test["p"]
    shown = "n/a" if math.isnan(p) else "< 0.001" if p < 0.001 else f"= {p:.3f}"
    return f"{number(test['diff'], '+.2f')} (p {shown}, g = {number(test['hedges_g'])})"


def window_change(per_run: np.ndarray, window: int, earlier_end: int | None = None) -> dict[str, Any] | None:
    """The plateau check: per run, the mean of the last ``window`` episodes minus that of the window
    before it (or of the window ending at episode ``earlier_end``); the mean change, relative to the last
    window's mean, and a paired t-test's two-sided p ("still moving" when p < ALPHA). NaN cells (the
    greedy path between rollouts) are left out of the means, and a run with no value in either window out
    of the test. None when the runs are shorter than two windows."""
    episodes = per_run.shape[1]
    end = episodes - window if earlier_end is None else earlier_end
    if episodes < 2 * window or not window <= end <= episodes - window:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # an all-NaN window: that run is left out below
        last = np.nanmean(per_run[:, -window:], axis=1)
        before = np.nanmean(per_run[:, end - window:end], axis=1)
    both = ~(np.isnan(last) | np.isnan(before))
    last, before = last[both], before[both]
    if not len(last):
        return None
    change = last - before
    if len(change) < 2 or change.var() == 0:
        p = 1.0 if not change.any() else 0.0 if len(change) >= 2 else math.nan
    else:
        p = paired_t(last, before)[1]
    scale = abs(float(last.mean()))
    return {"change": float(change.mean()), "relative": float(change.mean()) / scale if scale else math.nan,
            "p": p, "moving": bool(p < ALPHA), **why_null("relative", "the last window's mean is 0"),
            **why_null("p", "fewer than two runs with values in both windows")}
