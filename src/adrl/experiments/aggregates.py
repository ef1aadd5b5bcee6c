"""The field's aggregates over runs, by rliable: interquartile means with 95% stratified bootstrap intervals,
and performance profiles (docs/design.md, "Aggregates: IQM and stratified bootstrap").

Beside the mean, 95% CI and Welch test of adrl/experiments/summary.py: the IQM (the mean of the middle half
of the runs) is what the field reports for few runs (Agarwal et al. 2021, "Deep RL at the edge of the
statistical precipice"): less moved by one odd run than the mean, less wasteful of runs than the median.

Every number here is the same bytes on every run of the same experiment. rliable 1.2.0 draws its resamples
from numpy's global RNG (``StratifiedBootstrap.update_indices`` in rliable/library.py calls
``np.random.choice``; its ``random_state`` reaches arch alone, which draws nothing then), so each bootstrap
runs with the global RNG seeded from the entry's own seed (``seeded_global_rng``), and the caller's global
state is put back afterwards. Not thread-safe: nothing else may draw from numpy's global RNG meanwhile.
rliable (~2 s to import) is imported inside the functions, so only the commands that aggregate pay it.
"""

from __future__ import annotations

import hashlib
import math
import warnings
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ..json_files import why_null

__all__ = ["CONFIDENCE", "MIN_RUNS", "PROFILE_METRICS", "REPS", "TAUS", "TAU_MARGIN", "Profile", "entry_seed", "iqm_interval", "iqm_of",
           "performance_profiles", "plot_profiles", "profile", "profiles", "seeded_global_rng"]

REPS = 2000
"""Bootstrap resamples per interval. At 2000 the Monte Carlo error of a 2.5% or 97.5% percentile is about 3%
of the interval's half-width (sqrt(0.025 * 0.975 / 2000) / phi(1.96) = 0.06 bootstrap sd, of 1.96), small
beside the interval; one interval costs ~0.3 s (scipy's trim_mean, once per resample), so a
navigation summary's 24 (2 maps x 4 variants x 3 metrics, 20 runs) add 6-7 s; rliable's default, 50,000, minutes."""
CONFIDENCE = 0.95
MIN_RUNS = 4
"""Runs with a value below which an IQM gets no interval: the interquartile mean of fewer than four runs trims
none of them (it is their mean), and a bootstrap of two or three values is no interval worth printing (it
would also cost a test suite of tiny experiments ~0.3 s per entry)."""
TAUS = 101
"""Thresholds per performance profile, evenly spaced over the values of every variant on the map, and beyond
them by TAU_MARGIN of their range on either side."""
TAU_MARGIN = 0.02
PROFILE_METRICS = ("greedy_path_length", "path_length", "sample_complexity")
"""The claims' metrics (adrl/experiments/paper_claims.py); lower is better for each."""


@contextmanager
def seeded_global_rng(seed: int) -> Iterator[None]:
    """numpy's global RNG seeded with ``seed`` inside, its previous state restored on leaving (rliable draws
    from it whatever random_state it is given: module docstring)."""
    saved = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(saved)


def entry_seed(root_seed: int, *names: str) -> int:
    """A 32-bit seed from the experiment's root seed and an entry's names (map, variant, metric): stable
    across processes and orders of execution (sha256, not Python's salted ``hash``), independent of the
    runs' streams (another SeedSequence entropy than theirs, adrl/rng.py)."""
    digest = hashlib.sha256("\0".join(names).encode()).digest()
    words = [int.from_bytes(digest[i:i + 4], "little") for i in range(0, 16, 4)]
    return int(np.random.SeedSequence([root_seed, *words]).generate_state(1)[0])


def _finite_runs(scores: np.ndarray) -> np.ndarray:
    """runs x tasks, without the runs that have a NaN (a run none of whose greedy rollouts reached the goal)."""
    matrix = np.asarray(scores, dtype=float)
    matrix = matrix.reshape(-1, 1) if matrix.ndim == 1 else matrix
    return np.asarray(matrix[~np.isnan(matrix).any(axis=1)])


def quarter_trimmed_mean(scores: np.ndarray) -> float:
    """The IQM of ``scores`` (every run and task), computed as rliable's ``aggregate_iqm`` (scipy's ``trim_mean``,
    axis None) computes it, to the bit, without importing rliable and scipy.stats (~2 s, most of a small run's
    time: docs/performance.md); the IQM of fewer than MIN_RUNS runs needs nothing else."""
    flat = np.asarray(scores, dtype=float).ravel()
    cut = int(0.25 * flat.size)
    return float(np.mean(np.partition(flat, (cut, flat.size - cut - 1))[cut:flat.size - cut]))


def iqm_interval(scores: np.ndarray, seed: int, reps: int = REPS) -> dict[str, Any]:
    """The IQM over runs and tasks of ``scores`` (runs x tasks; 1-D: one task) and its 95% stratified bootstrap
    percentile interval (rliable), NaN runs left out first. NaN low and high with fewer than MIN_RUNS runs (NaN
    iqm with none); written as null with the reason beside (adrl/json_files.py)."""
    finite = _finite_runs(scores)
    out: dict[str, Any] = {"iqm": math.nan, "low": math.nan, "high": math.nan,
                             **why_null("iqm", "no run with a value"),
                             **{k: v for end in ("low", "high")
                                for k, v in why_null(end, f"fewer than {MIN_RUNS} runs with a value").items()}}
    if len(finite) == 0:
        return out
    if len(finite) < MIN_RUNS:
        out["iqm"] = quarter_trimmed_mean(finite)
        return out
    from rliable import library, metrics

    def aggregate(x: np.ndarray) -> np.ndarray:
        return np.array([metrics.aggregate_iqm(x)])

    with seeded_global_rng(seed), warnings.catch_warnings():
        # arch deprecates random_state; passed all the same, should a later rliable draw from it
        warnings.filterwarnings("ignore", message="random_state is deprecated", category=FutureWarning)
        point, interval = library.get_interval_estimates({"scores": finite}, aggregate, reps=reps,
                                                         confidence_interval_size=CONFIDENCE,
                                                         random_state=np.random.RandomState(seed))
    low, high = interval["scores"][:, 0]
    out.update(iqm=float(point["scores"][0]), low=float(low), high=float(high))
    return out


def iqm_of(values: np.ndarray, root_seed: int, *names: str, reps: int = REPS) -> dict[str, Any]:
    """A summary's "iqm" field: iqm_interval of one final-window value per run, seeded from the entry's names,
    and the resamples it took."""
    return {**iqm_interval(values, entry_seed(root_seed, *names), reps), "reps": reps}


# ---------------------------------------------------------------- performance profiles

class Profile(NamedTuple):
    """One variant's performance profile on one map and metric."""

    taus: np.ndarray
    """The thresholds (the metric's units)."""
    fraction: np.ndarray
    """Per threshold, the fraction of runs whose final-window value is at most it."""
    low: np.ndarray
    high: np.ndarray
    """The 95% stratified bootstrap band of ``fraction``."""


def _at_most(scores: np.ndarray, taus: np.ndarray) -> np.ndarray:
    """The fraction of ``scores`` (runs x tasks) at most each tau. rliable's default profile counts score > tau
    (higher is better); for lower-is-better metrics negating both would count value < tau, so this, given to
    rliable as its custom profile function, counts value <= tau itself. A NaN counts as above every tau."""
    return np.asarray((scores[..., None] <= taus).reshape(-1, len(taus)).mean(axis=0), dtype=float)


def profile(values: np.ndarray, taus: np.ndarray, seed: int, reps: int = REPS) -> tuple[np.ndarray, np.ndarray,
                                                                                         np.ndarray]:
    """The fraction of runs (a 1-D array of one value per run, NaN: no value) at most each of ``taus``, and
    the low and high ends of its 95% stratified bootstrap band (rliable's create_performance_profile; NaN
    with fewer than MIN_RUNS runs with a value)."""
    from rliable import library

    scores = np.asarray(values, dtype=float).reshape(-1, 1)
    if np.isfinite(scores).sum() < MIN_RUNS:  # as iqm_interval: too few runs for a band (none is drawn)
        nothing = np.full(len(taus), math.nan)
        return _at_most(scores, taus), nothing, nothing.copy()
    with seeded_global_rng(seed):
        fraction, band = library.create_performance_profile({"v": scores}, taus, custom_profile_func=_at_most,
                                                            reps=reps, confidence_interval_size=CONFIDENCE)
    return np.asarray(fraction["v"], dtype=float), band["v"][0], band["v"][1]


def profiles(finals: Mapping[str, Mapping[str, Mapping[str, np.ndarray]]], root_seed: int,
             reps: int = REPS) -> dict[str, dict[str, dict[str, Profile]]]:
    """``finals[metric][map][variant]``: one final-window value per run (NaN: a run with no value, which the
    profile counts as never at most tau: a greedy path that never reached the goal is no short path). One
    profile per metric, map and variant, over TAUS thresholds spanning the map's values (maps do not share a
    scale, so each map is its own profile, not a task of a pooled one)."""
    out: dict[str, dict[str, dict[str, Profile]]] = {}
    for metric, per_map in finals.items():
        for map_spec, per_variant in per_map.items():
            pooled = np.concatenate([np.asarray(v, dtype=float).ravel() for v in per_variant.values()])
            pooled = pooled[np.isfinite(pooled)]
            if not len(pooled):
                continue
            margin = TAU_MARGIN * (pooled.max() - pooled.min())  # so that each curve is seen to start and end
            taus = np.linspace(pooled.min() - margin, pooled.max() + margin, TAUS)
            out.setdefault(metric, {})[map_spec] = {
                variant: Profile(taus, *profile(v, taus, entry_seed(root_seed, "profile", map_spec, variant, metric),
                                                reps))
                for variant, v in per_variant.items()}
    return out


def plot_profiles(table: Mapping[str, Mapping[str, Mapping[str, Profile]]], out_dir: Path,
                  runs_label: str = "runs") -> list[Path]:
    """``profile-METRIC.png`` in ``out_dir`` per metric: a panel per map, a curve and band per variant."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    out_dir.mkdir(parents=True, exist_ok=True)
    for metric, per_map in table.items():
        fig, axes = plt.subplots(1, len(per_map), figsize=(5.2 * len(per_map), 4.0), squeeze=False)
        for ax, (map_spec, per_variant) in zip(axes[0], per_map.items(), strict=True):
            for variant, p in per_variant.items():
                (line,) = ax.plot(p.taus, p.fraction, label=variant, linewidth=1.4, drawstyle="steps-post")
                ax.fill_between(p.taus, p.low, p.high, color=line.get_color(), alpha=0.2, linewidth=0, step="post")
            ax.set_title(map_spec, fontsize=10)
            ax.set_xlabel(f"tau ({metric.replace('_', ' ')}, final-window value of a run)")
            ax.set_ylim(-0.02, 1.02)
            ax.grid(alpha=0.3)
        axes[0][0].set_ylabel(f"fraction of {runs_label} with value <= tau")
        axes[0][0].legend(fontsize=7)
        fig.suptitle(f"performance profiles: {metric} (lower is better; 95% stratified bootstrap bands)")
        fig.tight_layout()
        path = out_dir / f"profile-{metric}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def performance_profiles(finals: Mapping[str, Mapping[str, Mapping[str, np.ndarray]]], root_seed: int,
                         out_dir: Path, reps: int = REPS) -> list[Path]:
    """The profiles of ``finals`` (see ``profiles``) drawn into ``out_dir``; returns the PNGs written."""
    return plot_profiles(profiles(finals, root_seed, reps), out_dir)
