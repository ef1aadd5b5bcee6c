"""Learning-curve statistics: the paper's 900-episode windows and 95% bands over runs."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..json_files import why_null
from ..worlds.environment import METRIC_FIELDS
from ..worlds.greedy import FAILED, REACHED
from .aggregates import iqm_of
from .claims import welch, window_change

if TYPE_CHECKING:
    from .config import ExperimentConfig
    from .jobs import JobResult

CURVE_METRICS = ("path_length", "sample_complexity", "new_actions", "decisions")
IQM_METRICS = ("path_length", "sample_complexity", "greedy_path_length")
"""The metrics whose entries carry an "iqm" (adrl/experiments/aggregates.py): those of the paper's claims."""
Z95 = 1.96


def moving_window(values: np.ndarray, window: int) -> np.ndarray:
    """Means over a moving window along the last axis: the first point is the mean of the
    first ``window`` episodes, each next point moves the window by one episode."""
    window = min(window, values.shape[-1])
    cumulative = np.cumsum(values, axis=-1, dtype=float)
    cumulative = np.concatenate([np.zeros((*values.shape[:-1], 1)), cumulative], axis=-1)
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
    return np.array([r.table[:, col] for r in rows], dtype=float).reshape(len(rows), -1)


def final_window(results: list[JobResult], config: ExperimentConfig, map_spec: str, variant: str,
                 metric: str) -> np.ndarray:
    """One value per run: the mean of the metric over the run's last ``window`` episodes."""
    return moving_window(metric_matrix(results, map_spec, variant, metric), config.window)[:, -1]


def greedy_matrix(results: list[JobResult], map_spec: str, variant: str) -> np.ndarray:
    """runs x episodes array of the greedy path length: NaN after an episode without a rollout, or after one
    that did not reach the goal (adrl/worlds/greedy.py)."""
    lengths = metric_matrix(results, map_spec, variant, "greedy_path_length")
    return np.where(metric_matrix(results, map_spec, variant, "greedy_reached") == REACHED, lengths, np.nan)


def greedy_final(results: list[JobResult], config: ExperimentConfig, map_spec: str,
                 variant: str) -> tuple[np.ndarray, int, int]:
    """Per run, the mean greedy path length of the rollouts in the final window (NaN for a run none of whose
    rollouts there reached the goal); and how many rollouts there were in those windows, and how many failed."""
    window = min(config.window, config.episodes)
    reached = metric_matrix(results, map_spec, variant, "greedy_reached")[:, -window:]
    lengths = greedy_matrix(results, map_spec, variant)[:, -window:]
    with np.errstate(invalid="ignore"):
        counts = (reached == REACHED).sum(axis=1)
        per_run = np.where(counts > 0, np.nansum(lengths, axis=1) / np.maximum(counts, 1), np.nan)
    return per_run, int((reached >= FAILED).sum()), int((reached == FAILED).sum())


def success_final(results: list[JobResult], config: ExperimentConfig, map_spec: str, variant: str) -> np.ndarray:
    """Per run, the mean success rate of the greedy evaluations in the final window (the fraction of their
    rollouts that reached the goal; NaN for a run with no evaluation there)."""
    window = min(config.window, config.episodes)
    rates = metric_matrix(results, map_spec, variant, "greedy_success")[:, -window:]
    evaluated = rates >= 0
    with np.errstate(invalid="ignore"):
        return np.where(evaluated.any(axis=1), np.where(evaluated, rates, 0.0).sum(axis=1)
                        / np.maximum(evaluated.sum(axis=1), 1), np.nan)


def greedy_entry(results: list[JobResult], config: ExperimentConfig, map_spec: str, variant: str,
                 baseline: str, window: int, aggregates: bool = True) -> dict[str, Any]:
    """The greedy path's line of the summary: as the other metrics', over the runs with a reaching rollout."""
    final, rollouts, failed = greedy_final(results, config, map_spec, variant)
    kept = final[~np.isnan(final)]
    mean, half = band(kept[:, None]) if len(kept) else (np.array([np.nan]), np.array([np.nan]))
    entry: dict[str, Any] = {"mean": float(mean[0]), "ci95": float(half[0]), "runs": len(kept),
                             **why_null("mean", "no run's greedy rollout reached the goal in the final window"),
                             **why_null("ci95", "fewer than two runs' greedy rollouts reached the goal"),
                             "rollouts": rollouts, "failed": failed,
                             "plateau": window_change(greedy_matrix(results, map_spec, variant), window)}
    if aggregates:
        entry["iqm"] = iqm_of(kept, config.seed, map_spec, variant, "greedy_path_length")
    if variant != baseline:
        base = greedy_final(results, config, map_spec, baseline)[0]
        entry[f"vs_{baseline}"] = welch(kept, base[~np.isnan(base)])
    return entry


def summarise(config: ExperimentConfig, results: list[JobResult], aggregates: bool = True) -> dict[str, Any]:
    """Final-window mean and 95% CI per map, variant and metric (the greedy path's over its rollouts in the
    window), each variant's Welch test against the first variant and the change from the window before
    (adrl.experiments.claims), plus truncation counts. With ``aggregates``, the IQM_METRICS' entries also get
    their interquartile mean over the same per-run values and its 95% stratified bootstrap interval
    (adrl/experiments/aggregates.py: ~0.3 s each, 6-7 s for 2 maps x 4 variants); the noise study, 30
    experiments of them, leaves it out (adrl/experiments/noise.py)."""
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
                if aggregates and metric in IQM_METRICS:
                    entry[metric]["iqm"] = iqm_of(final, config.seed, map_spec, variant, metric)
                if variant != baseline:  # the claim: this variant against the first (the paper's baseline)
                    entry[metric][f"vs_{baseline}"] = welch(final, final_window(results, config, map_spec,
                                                                                  baseline, metric))
            entry["greedy_path_length"] = greedy_entry(results, config, map_spec, variant, baseline,
                                                       table["window"], aggregates)
            success = success_final(results, config, map_spec, variant)
            success = success[~np.isnan(success)]
            if len(success):
                mean, half = band(success[:, None])
                entry["greedy_success"] = {"mean": float(mean[0]), "ci95": float(half[0])}
            truncated = metric_matrix(results, map_spec, variant, "truncated")
            entry["truncated_episodes"] = int(truncated.sum())
            per_variant[variant] = entry
        table["maps"][map_spec] = per_variant
    return table


FINAL_METRICS = ("greedy_path_length", "greedy_success", "path_length", "sample_complexity", "new_actions")
"""The final-window metrics of each run that studies and sweeps tabulate (run_finals)."""


def run_finals(config: ExperimentConfig, results: list[JobResult]) -> dict[str, Any]:
    """Per map, variant and metric, the final-window value of each run, in run order (None: no greedy rollout of
    that run reached the goal in the window, or no evaluation there)."""
    table: dict[str, Any] = {}
    for map_spec in config.maps:
        for variant in config.variants:
            entry = {metric: final_window(results, config, map_spec, variant, metric).tolist()
                     for metric in FINAL_METRICS if not metric.startswith("greedy")}
            entry["greedy_path_length"] = greedy_final(results, config, map_spec, variant)[0].tolist()
            entry["greedy_success"] = success_final(results, config, map_spec, variant).tolist()
            table.setdefault(map_spec, {})[variant] = {k: [None if math.isnan(v) else v for v in values]
                                                      for k, values in entry.items()}
    return table
