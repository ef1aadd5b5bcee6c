"""`adrl reproduce continuous` (adrl/experiments/continuous_study.py): one experiment per design, every variant
against fixed headings and every design against the per-action one, each greedy path's ratio to the exact optimum,
a figure per map, and a stopped study that goes on."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from adrl.experiments.continuous_study import BASELINE, DESIGNS, MAPS, TEAM_MAPS, TEAM_SIZES, designs, run_continuous_study


def test_the_study_runs_fixed_headings_once_and_discovery_under_every_design():
    plan = designs()
    robot = [d for d in plan if d.config.task == "continuous-navigation"]
    assert [d.label for d in robot] == list(DESIGNS)
    assert [BASELINE in d.config.variants for d in robot] == [True, False, False]
    team = [d for d in plan if d.config.task == "continuous-box-pushing"]
    assert [(d.config.num_agents, d.label, d.group) for d in team] == [
        (n, f"team-n{n}-{label}", f"team-n{n}-per-action") for n in TEAM_SIZES for label in ("per-action", "displacement")]
    assert all(d.baseline == "jal" and d.config.learner.delta == 0.1 for d in team)
    assert {d.config.learner.approximator for d in plan} == {"per-action", "displacement"}
    first = robot[0].config
    assert (first.maps, first.runs, first.task, first.learner.alpha, first.learner.epsilon) == (
        MAPS, 20, "continuous-navigation", 0.125, 0.15)


def test_a_small_study_writes_its_tables_and_figures_and_goes_on_where_it_stopped(tmp_path: Path):
    report = run_continuous_study(tmp_path, runs=2, episodes=60, workers=1, show_progress=False)
    rows = list(csv.DictReader((tmp_path / "continuous.csv").read_text().splitlines()))
    assert {(r["design"], r["variant"]) for r in rows} == {(d.label, v) for d in designs() for v in d.config.variants}
    optima = json.loads((tmp_path / "optima.json").read_text())
    for r in rows:
        assert (r["sample_complexity_vs_baseline_p"] == "nan") == (r["variant"] == r["baseline"]), r
        assert float(r["optimum"]) == optima[r["map"]]["length"]
        if not math.isnan(float(r["path_ratio"])):
            assert float(r["path_ratio"]) >= 1.0 - 1e-9  # no learned path beats the exact optimum
    assert sorted(p.name for p in tmp_path.glob("paths-*.png")) == sorted(f"paths-{m}.png" for m in (*MAPS, *TEAM_MAPS))
    assert "sarsa-ad@0" in report
    table = (tmp_path / "continuous.csv").read_bytes()
    finals = tmp_path / "displacement" / "finals.json"
    record = json.loads(finals.read_text())
    finals.unlink()  # as if stopped before that experiment ended: it alone runs again
    again = run_continuous_study(tmp_path, runs=2, episodes=60, workers=1, show_progress=False)
    assert json.loads(finals.read_text()) == record and (tmp_path / "continuous.csv").read_bytes() == table
    assert again == report
