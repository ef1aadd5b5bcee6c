"""Learning-curve statistics: the paper's 900-episode windows and 95% bands over runs."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..worlds.environment import METRIC_FIELDS
from .claims import welch, window_change

if TYPE_CHECKING:
    from .config import ExperimentConfig
    from .runner import JobResult

CURVE_METRICS = ("path_length", "sample_complexity", "new_actions", "decisions")
Z95 = 1.96


def moving_window(values: np.ndarray, window: int) -> np.ndarray:
    """Means over a moving window along the last axis: the first point is the mean of the
    first ``window`` episodes, each next point moves the window by one episode."""
    window = min(window, values.shape[-1])
    cumulative = np.cumsum(values, axis=-1, dtype=float)
    cumulative = np.concatenate([np.zeros(values.shape[:-1] + (1,)), cumulative], axis=-1)
    return (cumulative[..., window:] - cumulative[..., :-window]) / window


def band(per_run: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean over runs (axis 0) and the 95% half-width 1.96 sd / sqrt(runs)."""
    runs = per_run.shape[0]
    mean = per_run.mean(axis=0)
    sd = per_run.std(axis=0, ddof=1) if runs > 1 else np.zeros_like(mean)
    return mean, Z95 * sd / np.sqrt(runs)


def metric_matrix(results: list[JobResult], map_spec: str, variant: str, metric: str) -> np.ndarray:
    """runs x episodes array of one metric."""
    col = METRIC_FIELDS.index(metric)
    rows = [r for r in results if r.job.map_spec == map_spec and r.job.variant == variant]
    rows.sort(key=lambda r: r.job.run)
    return np.array([[row[col] for row in r.rows] for r in rows], dtype=float)


def final_window(results: list[JobResult], config: ExperimentConfig, map_spec: str, variant: str,
                 metric: str) -> np.ndarray:
    """One value per run: the mean of the metric over the run's last ``window`` episodes."""
    return moving_window(metric_matrix(results, map_spec, variant, metric), config.window)[:, -1]


def summarise(config: ExperimentConfig, results: list[JobResult]) -> dict[str, Any]:
    """Final-window mean and 95% CI per map, variant and metric, each variant's Welch test against the
    first variant and the change from the window before (adrl.experiments.claims), plus truncation counts."""
    table: dict[str, Any] = {"window": min(config.window, config.episodes), "runs": config.runs,
                             "episodes": config.episodes, "maps": {}}
    baseline = config.variants[0]
    for map_spec in config.maps:
        per_variant: dict[str, Any] = {}
        for variant in config.variants:
            entry: dict[str, Any] = {}
            for metric in CURVE_METRICS:
                final = final_window(results, config, map_spec, variant, metric)
                mean, half = band(final[:, None])
                entry[metric] = {"mean": float(mean[0]), "ci95": float(half[0]),
                                 "plateau": window_change(metric_matrix(results, map_spec, variant, metric),
                                                          table["window"])}
                if variant != baseline:  # the claim: this variant against the first (the paper's baseline)
                    entry[metric][f"vs_{baseline}"] = welch(final, final_window(results, config, map_spec,
                                                                                  baseline, metric))
            truncated = metric_matrix(results, map_spec, variant, "truncated")
            entry["truncated_episodes"] = int(truncated.sum())
            per_variant[variant] = entry
        table["maps"][map_spec] = per_variant
    return table
