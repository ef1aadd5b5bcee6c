"""`adrl sweep` (issue #34): a grid, a random search and an Optuna search over experiment keys times seeds, one
results table, a report with 95% intervals and IQMs; a stopped sweep resumes to the same table; bad sweep
files are refused in one line."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from adrl.cli import main
from adrl.errors import ConfigError
from adrl.experiments.aggregates import iqm_of
from adrl.experiments.runner import run_experiment
from adrl.experiments.sweep import FINALS_FILE, SweepConfig, objective, run_sweep, trial_folder
from adrl.experiments.sweep_report import write_report
from adrl.names import EPISODES_FILE

TINY = {"maps": ["g1"], "variants": ["sarsa-ad"], "runs": 2, "episodes": 150, "window": 50, "workers": 2}
GRID = SweepConfig(base="navigation", experiment=TINY, grid={"learner.delta": (0.0, 2.0), "maps": ("g1", "g2")})
SEARCH = {"trials": 3, "seed": 5, "space": {"learner.alpha": {"low": 0.05, "high": 0.5, "log": True},
                                             "learner.epsilon": {"choices": [0.05, 0.15]}}}


def search(**over: object) -> SweepConfig:
    return SweepConfig.from_dict({"base": "navigation", "experiment": TINY, "search": {**SEARCH, **over}})


def rows_of(out: Path) -> list[dict[str, str]]:
    with open(out / "results.csv") as handle:
        return list(csv.DictReader(handle))


@pytest.fixture(scope="module")
def grid_sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return run_sweep(GRID, tmp_path_factory.mktemp("grid") / "sweep")


def test_a_grid_sweep_runs_every_combination_times_the_runs_as_ordinary_experiments(grid_sweep: Path, tmp_path: Path):
    rows = rows_of(grid_sweep)
    assert [(r["trial"], r["learner.delta"], r["maps"], r["run"]) for r in rows] == [
        (str(t), d, m, str(run)) for t, (d, m) in enumerate([("0.0", "g1"), ("0.0", "g2"), ("2.0", "g1"), ("2.0", "g2")])
        for run in range(2)]
    assert json.loads((grid_sweep / "results.json").read_text())[3]["path_length"] == float(rows[3]["path_length"])
    # trial 3 (delta 2 on g2) is the experiment `adrl run --config trials/0003/config.json` runs: the same bytes
    alone = run_experiment(GRID.trial_config({"learner.delta": 2.0, "maps": "g2"}, 3), tmp_path / "alone",
                           show_progress=False, figures=False)
    assert (alone / EPISODES_FILE).read_bytes() == (trial_folder(grid_sweep, 3) / EPISODES_FILE).read_bytes()
    finals = json.loads((alone / "summary.json").read_text())["maps"]["g2"]["sarsa-ad"]["path_length"]["mean"]
    assert math.isclose(np.mean([float(r["path_length"]) for r in rows if r["trial"] == "3"]), finals)


def test_a_sweep_gives_the_same_table_on_one_worker_as_on_a_pool(grid_sweep: Path, tmp_path: Path):
    serial = run_sweep(GRID, tmp_path / "serial", workers=1)
    assert (serial / "results.csv").read_bytes() == (grid_sweep / "results.csv").read_bytes()


def test_a_stopped_sweep_resumes_to_the_same_table_without_running_finished_trials_again(grid_sweep: Path,
                                                                                           tmp_path: Path):
    import shutil

    out = tmp_path / "sweep"
    shutil.copytree(grid_sweep, out)
    (trial_folder(out, 2) / FINALS_FILE).unlink()  # trial 2 never finished
    (out / "results.csv").unlink()
    kept = (trial_folder(out, 1) / EPISODES_FILE).stat().st_mtime_ns
    assert main(["sweep", "--resume", str(out), "--no-report"]) == 0
    assert (out / "results.csv").read_bytes() == (grid_sweep / "results.csv").read_bytes()
    assert (trial_folder(out, 1) / EPISODES_FILE).stat().st_mtime_ns == kept, "a finished trial is not run again"


def test_a_random_search_draws_each_trial_from_its_own_seed(tmp_path: Path):
    three = rows_of(run_sweep(search(), tmp_path / "three"))
    two = rows_of(run_sweep(search(trials=2), tmp_path / "two", workers=1))
    assert [r for r in three if r["trial"] != "2"] == two, "trial i's setting depends on the seed and i alone"
    settings = {(r["learner.alpha"], r["learner.epsilon"]) for r in three}
    assert len(settings) == 3 and all(0.05 <= float(a) <= 0.5 and e in ("0.05", "0.15") for a, e in settings)
    other = rows_of(run_sweep(search(seed=6, trials=1), tmp_path / "other", workers=1))
    assert other[0]["learner.alpha"] != three[0]["learner.alpha"]


def test_an_optuna_search_scores_each_trial_by_the_metrics_mean_and_resumes_to_the_same_trials(tmp_path: Path):
    sweep = SweepConfig.from_dict({"base": "navigation", "experiment": TINY, "search": {**SEARCH, "trials": 4},
                                   "optimize": {"metric": "path_length"}})
    out = run_sweep(sweep, tmp_path / "tpe", workers=1)  # trial after trial: no pool to start each time
    rows = rows_of(out)
    for trial in range(4):
        mine = [r for r in rows if r["trial"] == str(trial)]
        assert math.isclose(float(mine[0]["objective"]), np.mean([float(r["path_length"]) for r in mine]))
    best = json.loads((out / "best.json").read_text())
    assert best["value"] == min(float(r["objective"]) for r in rows) and best["direction"] == "minimize"
    (trial_folder(out, 3) / FINALS_FILE).unlink()
    assert rows_of(run_sweep(sweep, out, workers=1)) == rows, "the resumed search asks trial 3 what the unbroken one did"
    assert objective({"g1": {"v": {"path_length": [1.0, None, 3.0]}}}, "path_length") == 2.0


def test_the_report_draws_each_metric_against_each_swept_key_and_gives_iqms(grid_sweep: Path):
    text = write_report(grid_sweep)
    report = grid_sweep / "report"
    assert (report / "path_length-vs-learner-delta.png").stat().st_size > 0
    assert (report / "sample_complexity-vs-maps.png").stat().st_size > 0
    table = json.loads((report / "iqm.json").read_text())
    assert len(table) == 4 and "interquartile means" in text
    runs = [float(r["path_length"]) for r in rows_of(grid_sweep) if r["trial"] == "1"]
    assert table[1]["path_length_mean"] == pytest.approx(np.mean(runs))
    assert table[1]["path_length_iqm"] == iqm_of(np.array(runs), 0, "sweep", "1", "g2", "sarsa-ad", "path_length")["iqm"]


BAD = {
    "grid: {learner.dleta: [1]}": "unknown key 'learner.dleta'; accepted in learner are action_scope, alpha",
    "grid: {speed: [1]}": "unknown key 'speed'; accepted are experiment keys",
    "grid: {learner.delta: []}": "grid.learner.delta: empty list of values",
    "grid: {learner.alpha: [0.1, -1]}": "sweep trial 1 (learner.alpha=-1): alpha=-1",
    "search: {space: {learner.alpha: {low: 1, high: 0.5}}}": "low=1.0, high=0.5 is an empty range",
    "search: {space: {learner.alpha: {}}}": "empty distribution",
    "search: {space: {learner.alpha: {low: 0.1, high: 3}}}": "alpha=3.0 is out of range",
    "search: {space: {learner.alpha: {lo: 1}}}": "unknown key 'search.space.learner.alpha.lo'",
    "search: {space: {learner.epsilon: {low: 0, high: 0.2, log: true}}}": "log=true needs low > 0",
    "search: {space: {}}": "search.space is empty",
    "grid: {learner.delta: [1]}\nsearch: {space: {learner.alpha: {low: 0.1, high: 0.2}}}": "a grid or a search",
    "grid: {learner.delta: [1]}\noptimize: {metric: path_length}": "optimize needs a search",
    "search: {space: {learner.alpha: {low: 0.1, high: 0.2}}}\noptimize: {metric: speed}": "optimize.metric='speed'",
    "base: nowhere.yaml\ngrid: {learner.delta: [1]}": "base='nowhere.yaml' is neither a preset",
}


@pytest.mark.parametrize("text", list(BAD))
def test_a_bad_sweep_file_is_refused_in_one_line_naming_the_bad_value(text: str, tmp_path: Path, capsys):
    path = tmp_path / "sweep.yaml"
    path.write_text(text if text.startswith("base") else f"base: navigation\n{text}\n")
    with pytest.raises(ConfigError, match=None) as refused:
        SweepConfig.load(path)
    assert BAD[text] in str(refused.value) and "\n" not in str(refused.value)
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.count("\n") == 1
    assert not (tmp_path / "out").exists(), "nothing runs"


def test_each_trial_writes_its_tensorboard_events_into_a_folder_of_its_own(tmp_path: Path):
    sweep = GRID.with_experiment(loggers={"tensorboard": str(tmp_path / "tb")})
    assert [sweep.trial_config(p, i).loggers.tensorboard for i, p in enumerate(sweep.grid_points())] == [
        str(tmp_path / "tb" / f"trial-{i:04d}") for i in range(4)]


def test_the_python_api_runs_a_sweep_file_and_its_report(tmp_path: Path):
    import adrl.api

    path = tmp_path / "sweep.yaml"
    path.write_text(json.dumps({"base": "navigation", "experiment": {**TINY, "workers": 1},
                                "grid": {"learner.delta": [0.5]}}))
    done = adrl.api.sweep(path, tmp_path / "out")
    assert [(r["trial"], r["learner.delta"], r["run"]) for r in done.rows] == [(0, 0.5, 0), (0, 0.5, 1)]
    assert (done.report / "iqm.csv").is_file() and done.rows == json.loads((done.out / "results.json").read_text())
