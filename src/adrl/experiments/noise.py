"""Does action discovery still pay when moves can fail? `adrl reproduce noise` (the paper's T(s, a_ss', s''),
section 3, which it leaves for later; docs/design.md, "Noisy actions").

The study is one experiment per (task, slip model, p, learner options), each in its own folder under the
study's (config.json, summary.json, finals.json, claims.json; `adrl run --config FOLDER/config.json` re-runs
one exactly, episodes.csv included, which the study does not keep: 17 folders of them would be gigabytes).
p = 0 is one experiment per task: without a slip the models, and the options, are the same by construction
(tests/core/test_noise.py). The report compares every variant with Sarsa (JAL on box pushing) of the same
world and p, by Welch's t-test and Hedges' g on the runs' final-window values, judges the paper's claims per p
(adrl/experiments/paper_claims.py), and plots each variant's advantage over the baseline against p.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..json_files import write_json
from .claims import welch
from .config import ExperimentConfig, WorldSection, paper_box_pushing, paper_navigation
from .studies import run_studies
from .summary import FINAL_METRICS
from .tables import write_table

LEVELS = (0.0, 0.05, 0.1, 0.2, 0.3)
"""The slip probabilities of the study."""
NAVIGATION_MAPS = ("g1", "g2", "four-rooms")
NAVIGATION_MODELS = ("drift", "stall")
OPTIONS: dict[str, dict[str, Any]] = {
    "as-written": {}, "intended-window": {"window_states": "intended"}, "success-weighted": {"success_weighted": True}}
"""The learner options compared (LearnerConfig): Algorithm 1 as written, and each choice the paper leaves open."""
OPTION_VARIANTS = ("sarsa-ad@0",)
"""The variant the options are tried on: Sarsa-AD at the paper's best delta (the variants without a discovery test are
the same under every option; delta = 1 would cost the study a third more time, issue 37 asks for 5 minutes)."""
BASELINE = {"navigation": "sarsa", "box-pushing": "jal"}


@dataclass(frozen=True)
class Study:
    """One experiment of the study."""

    label: str
    """Its folder: TASK-MODEL-pP-OPTIONS (p0: TASK-p0)."""
    model: str
    p: float
    options: str
    config: ExperimentConfig


def studies(runs: int = 20, episodes: int = 10000, seed: int = 0, workers: int = 2,
            levels: tuple[float, ...] = LEVELS) -> list[Study]:
    """Every experiment of the study, with the paper's parameters (section 4)."""
    common = {"runs": runs, "episodes": episodes, "seed": seed, "workers": workers}
    out: list[Study] = []
    for task, base, models in (("navigation", paper_navigation(maps=NAVIGATION_MAPS, **common), NAVIGATION_MODELS),
                               ("box-pushing", paper_box_pushing(**common), ("push",))):
        for p in levels:
            for model in models if p > 0 else ("none",):
                for options, settings in OPTIONS.items():
                    if (p == 0 and options != "as-written") or (task == "box-pushing" and options != "as-written"):
                        continue  # p = 0: the options change nothing; box pushing: the paper's pair alone
                    world = WorldSection(slip=p, slip_model=model if p > 0 else "")
                    config = dataclasses.replace(base, world=world, learner=dataclasses.replace(base.learner, **settings))
                    if options != "as-written":
                        config = dataclasses.replace(config, variants=OPTION_VARIANTS)
                    label = f"{task}-p{p:g}" if p == 0 else f"{task}-{model}-p{p:g}-{options}"
                    out.append(Study(label, model, p, options, config))
    return out


def _values(values: list[float | None]) -> np.ndarray:
    return np.array([v for v in values if v is not None], dtype=float)


def comparison_rows(done: list[tuple[Study, dict[str, Any]]]) -> list[dict[str, Any]]:
    """One row per study, map and variant: each metric's mean over runs and, against the baseline of the same
    task, world and p (as written), the difference, its 95% interval, Welch's p and Hedges' g."""
    baselines: dict[tuple[str, str, float, str], dict[str, Any]] = {}
    for study, record in done:
        base = BASELINE[study.config.task]
        for map_spec, variants in record["finals"].items():
            if base in variants:
                baselines[(study.config.task, study.model, study.p, map_spec)] = variants[base]
    rows = []
    for study, record in done:
        base_name = BASELINE[study.config.task]
        for map_spec, variants in record["finals"].items():
            base_finals = baselines[(study.config.task, study.model, study.p, map_spec)]
            for variant, entry in variants.items():
                row: dict[str, Any] = {"task": study.config.task, "map": map_spec, "model": study.model, "slip": study.p,
                                       "options": study.options, "variant": variant, "baseline": base_name,
                                       "runs": study.config.runs}
                for metric in FINAL_METRICS:
                    mine = _values(entry[metric])
                    row[metric] = float(mine.mean()) if len(mine) else math.nan
                    test = welch(mine, _values(base_finals[metric])) if variant != base_name else {}
                    for key in ("diff", "diff_ci95", "p", "hedges_g"):
                        row[f"{metric}_{key}"] = test.get(key, math.nan) if test else math.nan
                rows.append(row)
    return rows


def claim_rows(done: list[tuple[Study, dict[str, Any]]]) -> list[dict[str, Any]]:
    """The paper's claims judged per p (the studies as written)."""
    return [{"model": study.model, "slip": study.p, **row} for study, record in done if study.options == "as-written"
            for row in record["claims"]]


def headline(rows: list[dict[str, Any]]) -> str:
    """The note's table: per map and p, each discovering variant against the baseline on the greedy path (with
    its success rate) and the sample complexity, with p-values."""
    lines = ["map         model  slip  options           variant      greedy path (success)   vs base: diff, p, g"
             "          sample complexity  vs base: diff, p, g"]
    for r in rows:
        if r["variant"] == r["baseline"]:
            continue
        lines.append(
            f"{r['map']:<11} {r['model']:<6} {r['slip']:<5g} {r['options']:<17} {r['variant']:<12} "
            f"{r['greedy_path_length']:7.2f} ({r['greedy_success']:.2f})      {_test(r, 'greedy_path_length'):<28} "
            f"{r['sample_complexity']:9.1f}          {_test(r, 'sample_complexity')}")
    return "\n".join(lines)


def _test(row: dict[str, Any], metric: str) -> str:
    p = row[f"{metric}_p"]
    if isinstance(p, float) and math.isnan(p):
        return "n/a"
    shown = "<0.001" if p < 0.001 else f"{p:.3f}"
    g = row[f"{metric}_hedges_g"]
    return f"{row[f'{metric}_diff']:+.2f}, p {shown}, g {g:+.2f}" if not math.isnan(g) else \
        f"{row[f'{metric}_diff']:+.2f}, p {shown}"


def plot_advantage(rows: list[dict[str, Any]], out: Path) -> list[Path]:
    """Per map: each variant's advantage over the baseline (difference of final-window means, 95% Welch
    interval) against p, for the greedy path and the sample complexity, one column per slip model."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    for map_spec in dict.fromkeys(r["map"] for r in rows):
        mine = [r for r in rows if r["map"] == map_spec and r["variant"] != r["baseline"]]
        models = [m for m in dict.fromkeys(r["model"] for r in mine) if m != "none"]
        fig, axes = plt.subplots(2, len(models), figsize=(6 * len(models), 8), squeeze=False)
        for column, model in enumerate(models):
            for line, metric in enumerate(("greedy_path_length", "sample_complexity")):
                ax = axes[line][column]
                for key in dict.fromkeys((r["variant"], r["options"]) for r in mine):
                    points = sorted((r for r in mine if (r["variant"], r["options"]) == key
                                     and (r["model"] == model or (r["slip"] == 0 and key[1] == "as-written"))),
                                    key=lambda r: r["slip"])
                    if not points:
                        continue
                    x = [r["slip"] for r in points]
                    y = np.array([r[f"{metric}_diff"] for r in points], dtype=float)
                    half = np.array([r[f"{metric}_diff_ci95"] for r in points], dtype=float)
                    label = key[0] if key[1] == "as-written" else f"{key[0]} ({key[1]})"
                    ax.plot(x, y, marker="o", label=label)
                    ax.fill_between(x, y - half, y + half, alpha=0.15)
                ax.axhline(0.0, color="black", linewidth=0.8)
                ax.set_xlabel("slip probability p")
                ax.set_title(f"{map_spec}, {model}: {metric.replace('_', ' ')} minus {mine[0]['baseline']}")
                ax.grid(alpha=0.3)
        axes[0][0].legend(fontsize=8)
        fig.tight_layout()
        path = out / f"advantage-{map_spec}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    return written


def write_report(out: Path, done: list[tuple[Study, dict[str, Any]]]) -> str:
    """noise.csv / noise.json (the comparisons), claims.csv / claims.json (per p), advantage-MAP.png."""
    rows = comparison_rows(done)
    write_table(out / "noise.csv", rows)
    write_json(out / "noise.json", rows)
    claims = claim_rows(done)
    if claims:
        write_table(out / "claims.csv", claims)
        write_json(out / "claims.json", claims)
    figures = plot_advantage(rows, out)
    return headline(rows) + f"\nwrote {out / 'noise.csv'}, noise.json, claims.csv, claims.json and " \
        f"{', '.join(p.name for p in figures)}"


def run_noise_study(out: Path, runs: int = 20, episodes: int = 10000, seed: int = 0, workers: int = 2,
                    levels: tuple[float, ...] = LEVELS, show_progress: bool = True, cluster: str = "") -> str:
    """Every experiment of the study, all in one pool or on one Ray ``cluster`` (those already in ``out`` are read back: a stopped study
    goes on where it stopped), then the report; returns its text."""
    plan = studies(runs, episodes, seed, workers, levels)
    records = run_studies(out, [(study.label, study.config) for study in plan], workers, "noise study",
                          show_progress=show_progress, cluster=cluster)
    return write_report(out, list(zip(plan, records, strict=True)))
