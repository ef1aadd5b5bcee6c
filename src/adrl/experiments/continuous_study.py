"""Does action discovery close the gap to the exact optimum on continuous maps? `adrl reproduce continuous` (the
paper's section 6, which leaves it open; docs/design.md, "Continuous maps").

One experiment per design of how a new action enters the approximator (``DESIGNS``), each in its own folder
(config.json, summary.json, finals.json, paths.json, figures/: learning curves and greedy paths on the maps; `adrl run --config
FOLDER/config.json` re-runs one exactly, episodes.csv included, which the study does not keep). Every setting was
fixed before any of its runs was seen (docs/results.md, "Action discovery on continuous maps"): the paper's
navigation parameters, 8 headings of one tile, 8 tilings of one-step tiles. The report compares every
variant with fixed headings (``sarsa`` of the per-action design: the designs differ for discovered actions only)
and the designs with each other, by Welch's t-test and Hedges' g on the runs' final-window values, and gives each
greedy path's ratio to the exact shortest path (adrl/continuous/optimum.py).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..json_files import read_json, write_json
from ..learners.config import LearnerConfig
from .claims import welch
from .config import ExperimentConfig, paper_box_pushing
from .jobs import JobResult
from .studies import record_study, run_studies
from .summary import FINAL_METRICS
from .tables import write_table

MAPS = ("g1", "g2", "open", "office")
"""G1 and G2 read as continuous maps, an open field (its goal at 21 degrees: the 8 headings' worst case is 22.5)
and a robot map (map_server YAML and PNG, 0.5 m tiles)."""
BASELINE = "sarsa"
"""Fixed headings: linear Sarsa over the K atomic headings alone."""
DESIGNS: dict[str, tuple[dict[str, Any], tuple[str, ...]]] = {
    "per-action": ({"approximator": "per-action"}, ("sarsa", "sarsa-ad@0", "sarsa-ad@1")),
    "displacement": ({"approximator": "displacement"}, ("sarsa-ad@0", "sarsa-ad@1")),
    "per-action-everywhere": ({"approximator": "per-action", "action_scope": "everywhere"}, ("sarsa-ad@0",)),
}
"""Each design's learner keys and the variants it runs (fixed headings once: they discover nothing, and the
designs differ only in how discovered actions enter)."""
TEAM_MAPS = ("box9",)
"""The pushing team's map: the tile box task's, read as a continuous map."""
TEAM_SIZES = (2, 3, 4)
TEAM_BASELINE = "jal"
"""JAL over the team's atomic pushes alone."""
TEAM_DESIGNS: dict[str, tuple[dict[str, Any], tuple[str, ...]]] = {
    "per-action": ({"approximator": "per-action"}, ("jal", "jal-ad@0.1")),
    "displacement": ({"approximator": "displacement"}, ("jal-ad@0.1",)),
}
"""The team's designs and variants: JAL once, JAL-AD at the paper's delta under each design."""
EPISODES = 3000
"""Episodes per run, fixed by the time budget before any result was seen: 20 runs of every map, design and variant,
the pushing team's included, within the issue's 15 minutes on 2 cores. Whether a run levelled off is each
summary's plateau check (the last 900 episodes against the 900 before)."""
OPTIMA_FILE = "optima.json"


def continuous_navigation(**overrides: Any) -> ExperimentConfig:
    """The study's base: the paper's navigation parameters (section 4.1) on the continuous maps."""
    base = ExperimentConfig(task="continuous-navigation", maps=MAPS, variants=DESIGNS["per-action"][1],
                            episodes=EPISODES, learner=LearnerConfig(alpha=0.125, gamma=0.9, epsilon=0.15))
    return dataclasses.replace(base, **overrides)


def continuous_box_pushing(num_agents: int, **overrides: Any) -> ExperimentConfig:
    """The team's base: the paper's box-pushing parameters (section 4.3) on box9 read as a continuous map."""
    base = ExperimentConfig(task="continuous-box-pushing", maps=TEAM_MAPS, variants=TEAM_DESIGNS["per-action"][1],
                            num_agents=num_agents, episodes=EPISODES, learner=paper_box_pushing().learner)
    return dataclasses.replace(base, **overrides)


@dataclass(frozen=True)
class Design:
    """One experiment of the study, and where its baseline is."""

    label: str
    config: ExperimentConfig
    group: str = "per-action"
    """The experiment that holds this one's baseline (the per-action design of the same task and team size)."""
    baseline: str = BASELINE


def designs(runs: int = 20, episodes: int = EPISODES, seed: int = 0, workers: int = 2) -> list[Design]:
    """Every experiment of the study: the robot's designs, then the team's for each size."""
    common = {"runs": runs, "episodes": episodes, "seed": seed, "workers": workers}
    base = continuous_navigation(**common)
    plan = [Design(label, dataclasses.replace(base, variants=variants,
                                              learner=dataclasses.replace(base.learner, **keys)))
            for label, (keys, variants) in DESIGNS.items()]
    for n in TEAM_SIZES:
        team = continuous_box_pushing(n, **common)
        plan += [Design(f"team-n{n}-{label}", dataclasses.replace(team, variants=variants,
                                                                  learner=dataclasses.replace(team.learner, **keys)),
                        f"team-n{n}-per-action", TEAM_BASELINE)
                 for label, (keys, variants) in TEAM_DESIGNS.items()]
    return plan


def optima(configs: list[ExperimentConfig]) -> dict[str, dict[str, Any]]:
    """Per map of the study: the exact shortest path's length and points, and the straight line's length to the
    goal disc (one world section serves every experiment: the robot's and the box's radius are the same)."""
    from ..continuous.optimum import shortest_path
    from ..maps import resolve_map

    out = {}
    config = configs[0]
    for map_spec in dict.fromkeys(m for c in configs for m in c.maps):
        plane = config.world.plane(resolve_map(map_spec))
        best = shortest_path(plane)
        out[map_spec] = {"length": best.length, "points": [list(p) for p in best.points],
                         "straight": math.dist(plane.start, plane.goal) - plane.goal_radius}
    return out


def _values(values: list[float | None]) -> np.ndarray:
    return np.array([v for v in values if v is not None], dtype=float)


def comparison_rows(done: list[tuple[Design, dict[str, Any]]], best: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per design, map and variant: each metric's mean over runs, the greedy path's ratio to the optimum,
    and against the baseline (fixed headings; the team's JAL of the same size) and against the per-action design's
    same variant, the difference, its 95% interval, Welch's p and Hedges' g."""
    finals = {design.label: record["finals"] for design, record in done}
    rows = []
    for design, record in done:
        group = finals[design.group]
        for map_spec, variants in record["finals"].items():
            for variant, entry in variants.items():
                ratios = _values(entry["greedy_path_length"]) / best[map_spec]["length"]
                row: dict[str, Any] = {"design": design.label, "task": design.config.task,
                                       "agents": design.config.num_agents, "map": map_spec, "variant": variant,
                                       "baseline": design.baseline, "runs": design.config.runs,
                                       "optimum": best[map_spec]["length"],
                                       "path_ratio": float(ratios.mean()) if len(ratios) else math.nan,
                                       "path_ratio_ci95": float(1.96 * ratios.std(ddof=1) / math.sqrt(len(ratios)))
                                       if len(ratios) > 1 else math.nan}
                against = {"baseline": group[map_spec].get(design.baseline)}
                if design.label != design.group and variant in group[map_spec]:
                    against["per_action"] = group[map_spec][variant]
                for metric in FINAL_METRICS:
                    mine = _values(entry[metric])
                    row[metric] = float(mine.mean()) if len(mine) else math.nan
                    for name, other in against.items():
                        test = welch(mine, _values(other[metric])) if other is not None and other is not entry else {}
                        for key in ("diff", "diff_ci95", "p", "hedges_g"):
                            row[f"{metric}_vs_{name}_{key}"] = test.get(key, math.nan)
                rows.append(row)
    return rows


def headline(rows: list[dict[str, Any]]) -> str:
    """The note's table: per map, design and variant, the greedy path's ratio to the optimum, the success rate and
    the sample complexity, with the tests against the baseline."""
    lines = ["map      design                 variant      path/optimum   success  vs base: greedy path diff, p, g"
             "       sample complexity  vs base: diff, p, g"]
    for r in rows:
        lines.append(f"{r['map']:<8} {r['design']:<22} {r['variant']:<12} {r['path_ratio']:6.3f} ± "
                     f"{r['path_ratio_ci95']:.3f}  {r['greedy_success']:6.2f}   {_test(r, 'greedy_path_length'):<36} "
                     f"{r['sample_complexity']:9.1f}          {_test(r, 'sample_complexity')}")
    return "\n".join(lines)


def _test(row: dict[str, Any], metric: str, against: str = "baseline") -> str:
    p = row.get(f"{metric}_vs_{against}_p", math.nan)
    if isinstance(p, float) and math.isnan(p):
        return "-"
    shown = "<0.001" if p < 0.001 else f"{p:.3f}"
    g = row[f"{metric}_vs_{against}_hedges_g"]
    return f"{row[f'{metric}_vs_{against}_diff']:+.2f}, p {shown}" + ("" if math.isnan(g) else f", g {g:+.2f}")


PATHS_FILE = "paths.json"


def plot_paths(out: Path, done: list[tuple[Design, dict[str, Any]]], best: dict[str, dict[str, Any]]) -> list[Path]:
    """paths-MAP.png: the exact optimum and run 0's greedy path of the baseline and of every design's discovering
    variant at the study's delta, on the map (each design's own figures show its variants alone)."""
    from ..maps import resolve_map
    from .figures import plot_map

    written = []
    for map_spec in best:
        tile_map = resolve_map(map_spec)
        paths: dict[str, Any] = {"exact optimum": best[map_spec]["points"]}
        for design, _ in done:
            if map_spec not in design.config.maps:
                continue
            drawn = read_json(out / design.label / PATHS_FILE)[map_spec]
            for variant in (design.baseline, "sarsa-ad@0", "jal-ad@0.1"):
                if variant in drawn:
                    paths[f"{variant} {design.label}" if variant != BASELINE else variant] = drawn[variant]
        written.append(plot_map(tile_map, paths, out / f"paths-{map_spec}.png", done[0][0].config.world.plane(tile_map)))
    return written


def write_report(out: Path, done: list[tuple[Design, dict[str, Any]]], best: dict[str, dict[str, Any]]) -> str:
    """continuous.csv / continuous.json (the comparisons), optima.json and paths-MAP.png; returns the headline
    table."""
    rows = comparison_rows(done, best)
    write_table(out / "continuous.csv", rows)
    write_json(out / "continuous.json", rows)
    figures = plot_paths(out, done, best)
    return headline(rows) + f"\nwrote {out / 'continuous.csv'}, continuous.json, {OPTIMA_FILE}, " \
        f"{', '.join(p.name for p in figures)} and each design's figures (DESIGN/figures/)"


def run_continuous_study(out: Path, runs: int = 20, episodes: int = EPISODES, seed: int = 0, workers: int = 2,
                         show_progress: bool = True, cluster: str = "") -> str:
    """Every experiment of the study in one pool or on one Ray ``cluster`` (those already in ``out`` are read back:
    a stopped study goes on where it stopped), then the report; returns its text."""
    plan = designs(runs, episodes, seed, workers)
    out.mkdir(parents=True, exist_ok=True)
    best = optima([design.config for design in plan])
    write_json(out / OPTIMA_FILE, best, indent=1)
    records = run_studies(out, [(design.label, design.config) for design in plan], workers, "continuous study",
                          record_design, show_progress, cluster)
    return write_report(out, list(zip(plan, records, strict=True)), best)


def record_design(config: ExperimentConfig, folder: Path, results: list[JobResult]) -> dict[str, Any]:
    """A design's folder: its figures and run 0's greedy paths (paths.json) beside what every study records."""
    from .figures import write_figures

    write_figures(config, results, folder / "figures")
    paths: dict[str, dict[str, Any]] = {}
    for r in results:
        if r.job.run == 0:
            paths.setdefault(r.job.map_spec, {})[r.job.variant] = [list(p) for p in r.greedy_path]
    write_json(folder / PATHS_FILE, paths)
    return record_study(config, folder, results)
