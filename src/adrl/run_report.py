"""What an in-process experiment prints when it ends: its wall time and its summary's tables (`adrl run`, `adrl
reproduce`)."""

from __future__ import annotations

import time
from pathlib import Path

from .experiments.claims import format_test
from .experiments.config import ExperimentConfig
from .json_files import read_json
from .names import SUMMARY_FILE
from .text_table import mean_ci, text_table


def run_and_report(config: ExperimentConfig, out: Path, figures: bool = True, resume: bool = False,
                   allow_other_version: bool = False, cluster: str = "") -> None:
    from .experiments.runner import run_experiment

    started = time.perf_counter()
    run_experiment(config, out, figures=figures, resume=resume, allow_other_version=allow_other_version,
                   cluster=cluster)
    print(f"done in {time.perf_counter() - started:.1f} s")
    print_summary(out)


def print_summary(out_dir: Path) -> None:
    table = read_json(out_dir / SUMMARY_FILE)
    print(f"final {table['window']}-episode window, mean +- 95% CI over {table['runs']} runs (greedy: the rollouts "
          "in the window that reached the goal, failed of all):")
    metrics = ("greedy_path_length", "path_length", "sample_complexity", "new_actions")
    rows = [[map_spec, variant, mean_ci(entry[metrics[0]]["mean"], entry[metrics[0]]["ci95"]),
             f"{entry[metrics[0]]['failed']}/{entry[metrics[0]]['rollouts']}",
             *(mean_ci(entry[m]["mean"], entry[m]["ci95"]) for m in metrics[1:]), entry["truncated_episodes"]]
            for map_spec, variants in table["maps"].items() for variant, entry in variants.items()]
    print(text_table(("map", "variant", "greedy path", "failed", "path length", "sample complexity", "new actions",
                      "truncated"), rows))
    from .text_table import number  # the IQMs (adrl/experiments/aggregates.py), where the summary has them

    iqms = [[map_spec, variant, *(f"{number(e[m]['iqm']['iqm'])} [{number(e[m]['iqm']['low'])}, "
                                  f"{number(e[m]['iqm']['high'])}]" for m in metrics[:2])]
            for map_spec, variants in table["maps"].items() for variant, e in variants.items() if "iqm" in e[metrics[1]]]
    if iqms:
        print("interquartile mean [95% stratified bootstrap interval] over the same runs:")
        print(text_table(("map", "variant", "greedy path", "path length"), iqms))
    tests = [(map_spec, variant, key, entry) for map_spec, variants in table["maps"].items()
             for variant, entry in variants.items() for key in entry["path_length"] if key.startswith("vs_")]
    if tests:
        print(f"against {tests[0][2].removeprefix('vs_')} (difference, Welch's two-sided p, Hedges' g; "
              "significant: p < 0.05):")
        print(text_table(("map", "variant", "greedy path", "path length", "sample complexity"),
                         [[map_spec, variant, *(format_test(entry[m][key]) for m in metrics[:3])]
                          for map_spec, variant, key, entry in tests]))
    print(f"run folder: {out_dir}  (config.json, episodes.csv, summary.json, figures/)")
