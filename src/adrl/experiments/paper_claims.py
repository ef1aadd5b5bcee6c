"""The paper's claims, each tested on every map of a reproduction: what `adrl reproduce` judges.

A claim names a metric, the variant it is about and the one it is compared with, and what
the paper says ("lower", "same": no significant difference, or "grows": still rising at the
end). Each comparison is Welch's t-test over the runs' final-window values (adrl.experiments.claims),
the greedy path's over the runs with a rollout that reached the goal there; "grows" is the plateau
check of the last window against the middle of the run (the window just before it shows too little
change to test "over time"). The verdict is "yes" only when the test says what the paper says at p < 0.05.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..json_files import write_json
from ..names import EPISODES_FILE
from ..text_table import number
from ..worlds.environment import METRIC_FIELDS, METRIC_TYPES
from .aggregates import PROFILE_METRICS, performance_profiles
from .claims import ALPHA, welch, window_change
from .summary import final_window, greedy_final, metric_matrix

if TYPE_CHECKING:
    from .config import ExperimentConfig
    from .jobs import JobResult

PATHS = ("greedy_path_length", "path_length")
"""A claim about paths is judged on the learned (greedy) path and on the exploratory one."""


@dataclass(frozen=True)
class Claim:
    text: str
    """The paper's sentence, shortened (with its section)."""
    metrics: tuple[str, ...]
    treatment: str
    baseline: str
    expect: str
    """'lower' (treatment below baseline), 'same' (no significant difference) or 'grows' (the treatment's last
    window above the window that ends at the run's middle episode: paired t-test)."""
    maps: tuple[str, ...] = ()
    """The maps the claim is about (empty: every map of the run)."""


NAVIGATION = tuple(
    [Claim("4.1: Sarsa-AD learns shorter paths than Sarsa", PATHS, f"sarsa-ad@{d}", "sarsa", "lower") for d in (0, 1)]
    + [Claim("4.1: Sarsa-AD has lower sample complexity than Sarsa and All-actions", ("sample_complexity",),
             f"sarsa-ad@{d}", base, "lower") for d in (0, 1) for base in ("sarsa", "all-actions")]
    + [Claim("4.1: the potential test slows the growth of new actions (vs All-actions)", ("new_actions",),
             f"sarsa-ad@{d}", "all-actions", "lower") for d in (0, 1)]
    + [Claim("4.1: on G1, delta = 0 gives a significantly better path than delta = 1", PATHS, "sarsa-ad@0",
             "sarsa-ad@1", "lower", ("g1",)),
       Claim("4.1: on G2, no significant difference between delta = 0 and delta = 1", PATHS, "sarsa-ad@0",
             "sarsa-ad@1", "same", ("g2",)),
       Claim("4.1: All-actions' sample complexity grows over time", ("sample_complexity",), "all-actions", "",
             "grows")])
BOX_PUSHING = (
    Claim("4.3: JAL-AD learns a shorter box path than JAL", PATHS, "jal-ad@0.1", "jal", "lower"),
    Claim("4.3: JAL-AD has a lower summed sample complexity than JAL", ("sample_complexity",), "jal-ad@0.1", "jal",
          "lower"),
)
CLAIMS = {"navigation": NAVIGATION, "box-pushing": BOX_PUSHING}
"""The claims of each task's reproduction (the paper's section 6 question: adrl/experiments/scaling.py)."""


def values(results: list[JobResult], config: ExperimentConfig, map_spec: str, variant: str,
           metric: str) -> np.ndarray:
    """One final-window value per run (the greedy path's: runs with a rollout there that reached the goal)."""
    if metric == "greedy_path_length":
        per_run = greedy_final(results, config, map_spec, variant)[0]
        return per_run[~np.isnan(per_run)]
    return final_window(results, config, map_spec, variant, metric)


def verdict(claim: Claim, test: dict[str, Any]) -> str:
    if claim.expect == "grows":
        return "yes" if test["moving"] and test["change"] > 0 else "no: not significantly higher than mid-run"
    significant = test["p"] < ALPHA
    if claim.expect == "same":
        return "yes" if not significant else f"no: differs ({'lower' if test['diff'] < 0 else 'higher'})"
    if significant:
        return "yes" if test["diff"] < 0 else "no: significantly higher"
    return "no: not significant"


def judge(config: ExperimentConfig, results: list[JobResult]) -> list[dict[str, Any]]:
    """One row per claim, map and metric (the claims of the variants and maps the run has)."""
    rows = []
    for claim in CLAIMS.get(config.task, ()):
        if claim.treatment not in config.variants or (claim.baseline and claim.baseline not in config.variants):
            continue
        for map_spec in claim.maps or config.maps:
            if map_spec not in config.maps:
                continue
            for metric in claim.metrics:
                treated = values(results, config, map_spec, claim.treatment, metric)
                row: dict[str, Any] = {"claim": claim.text, "map": map_spec, "metric": metric,
                                       "treatment": claim.treatment, "baseline": claim.baseline or "-",
                                       "expect": claim.expect, "treatment_mean": float(np.mean(treated))
                                       if len(treated) else math.nan}
                if claim.expect == "grows":
                    test = window_change(metric_matrix(results, map_spec, claim.treatment, metric),
                                         min(config.window, config.episodes), config.episodes // 2) or {
                        "moving": False, "change": math.nan, "p": math.nan}
                    row.update(baseline_mean=math.nan, diff=test["change"], p=test["p"], hedges_g=math.nan)
                else:
                    base = values(results, config, map_spec, claim.baseline, metric)
                    test = welch(treated, base)
                    row.update(baseline_mean=float(np.mean(base)) if len(base) else math.nan, diff=test["diff"],
                               p=test["p"], hedges_g=test["hedges_g"])
                row["verdict"] = verdict(claim, test)
                rows.append(row)
    return rows


def load_results(out_dir: Path) -> list[JobResult]:
    """The runs of a run folder's episodes.csv, as the runner returned them (without greedy paths)."""
    from .jobs import Job, JobResult

    runs: dict[Job, list[tuple[Any, ...]]] = {}
    with open(out_dir / EPISODES_FILE, newline="") as handle:
        for record in csv.DictReader(handle):
            job = Job(record["map"], record["variant"], int(record["run"]))
            runs.setdefault(job, []).append(tuple(
                METRIC_TYPES[name](int(record[name]) if METRIC_TYPES[name] is bool else record[name])
                for name in METRIC_FIELDS))
    return [JobResult(job, rows, []) for job, rows in runs.items()]


def profile_finals(config: ExperimentConfig, results: list[JobResult]) -> dict[str, dict[str, dict[str, np.ndarray]]]:
    """``[metric][map][variant]``: each run's final-window value of the claims' metrics (the greedy path's NaN for
    a run none of whose rollouts reached the goal there: the profile counts it as no short path)."""
    return {metric: {map_spec: {variant: greedy_final(results, config, map_spec, variant)[0]
                                if metric == "greedy_path_length" else
                                final_window(results, config, map_spec, variant, metric)
                                for variant in config.variants} for map_spec in config.maps}
            for metric in PROFILE_METRICS}


def write_claims(config: ExperimentConfig, out_dir: Path) -> str:
    """claims.csv and claims.json in the run folder, and the variants' performance profiles of the claims'
    metrics (figures/profile-METRIC.png, adrl/experiments/aggregates.py); returns the table to print."""
    results = load_results(out_dir)
    profiles = performance_profiles(profile_finals(config, results), config.seed, out_dir / "figures")
    rows = judge(config, results)
    if not rows:
        return f"wrote the performance profiles {', '.join(p.name for p in profiles)} in {out_dir / 'figures'}"
    with open(out_dir / "claims.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    write_json(out_dir / "claims.json", rows)
    lines = [f"the paper's claims (Welch's t-test over {config.runs} runs' final-window values; yes = p < {ALPHA} "
             "in the paper's direction):"]
    for r in rows:
        p = "n/a" if math.isnan(r["p"]) else "< 0.001" if r["p"] < 0.001 else f"= {r['p']:.3f}"
        versus = f" vs {r['baseline']} {number(r['baseline_mean'])}" if r["baseline"] != "-" else ""
        g = "" if math.isnan(r["hedges_g"]) else f", g = {r['hedges_g']:+.2f}"
        lines.append(f"  {r['claim']} [{r['map']}, {r['metric']}]: {r['treatment']} {number(r['treatment_mean'])}"
                     f"{versus} (diff {number(r['diff'], '+.2f')}, p {p}{g}): {r['verdict']}")
    lines.append(f"wrote {out_dir / 'claims.csv'} and claims.json, and the performance profiles "
                 f"{', '.join(p.name for p in profiles)} in {out_dir / 'figures'}")
    return "\n".join(lines)
