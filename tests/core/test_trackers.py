"""TensorBoard event files (adrl/experiments/tensorboard.py), read back with TensorBoard's own reader and
compared with episodes.csv of the same run, value by value; nothing is written unasked; a bad folder is
refused in one line before anything runs."""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from adrl.cli import main
from adrl.errors import ConfigError
from adrl.experiments.config import ExperimentConfig, Loggers
from adrl.experiments.jobs import Job, JobResult
from adrl.experiments.tensorboard import (
    CONFIG_TAG,
    EVENT_FILES,
    TAGS,
    RunTracker,
    run_folder,
    safe_name,
    write_finished_run,
)
from adrl.runtime.launch_config import LaunchConfig
from adrl.runtime.node_commands import RunFolder, env_config
from adrl.runtime.supervision import launch_hash
from adrl.worlds.environment import METRIC_FIELDS, EpisodeMetrics

EXPECTED_TAGS = {"episode/path_length", "episode/sample_complexity", "episode/new_actions", "greedy/path_length",
                 "greedy/success_rate"}


def events_of(folder: Path) -> tuple[dict[str, list[tuple[int, float]]], str]:
    """A run folder's scalars (tag -> [(step, value)]) and its config text, as TensorBoard reads them."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    assert len(list(folder.glob(EVENT_FILES))) == 1, f"one event file in {folder}"
    reader = EventAccumulator(str(folder), size_guidance={"scalars": 0, "tensors": 0})
    reader.Reload()
    scalars = {tag: [(e.step, e.value) for e in reader.Scalars(tag)] for tag in reader.Tags()["scalars"]}
    text = reader.Tensors(f"{CONFIG_TAG}/text_summary")[0].tensor_proto.string_val[0].decode()
    return scalars, text


def expected_events(rows: list[dict[str, str]]) -> dict[str, list[tuple[int, float]]]:
    """What the event file must hold, from episodes.csv's rows of one run (as 32-bit floats, TensorBoard's)."""
    def f32(cell: str) -> float:
        return float(np.float32(float(cell)))

    out: dict[str, list[tuple[int, float]]] = {tag: [] for tag in EXPECTED_TAGS}
    for row in rows:
        step = int(row["episode"])
        for tag, column in (("episode/path_length", "path_length"), ("episode/sample_complexity", "sample_complexity"),
                            ("episode/new_actions", "new_actions")):
            out[tag].append((step, f32(row[column])))
        if int(row["greedy_reached"]) == 1:
            out["greedy/path_length"].append((step, f32(row["greedy_path_length"])))
        if float(row["greedy_success"]) >= 0:
            out["greedy/success_rate"].append((step, f32(row["greedy_success"])))
    return {tag: values for tag, values in out.items() if values}


def config_in(text: str) -> dict:
    assert text.startswith("```json\n") and text.endswith("\n```"), "the configuration in a code block"
    return json.loads(text.removeprefix("```json\n").removesuffix("\n```"))


def runs_of(table: Path) -> dict[tuple[str, str, int], list[dict[str, str]]]:
    runs: dict[tuple[str, str, int], list[dict[str, str]]] = {}
    with open(table, newline="") as handle:
        for row in csv.DictReader(handle):
            runs.setdefault((row["map"], row["variant"], int(row["run"])), []).append(row)
    return runs


RUN = ["run", "--task", "navigation", "--maps", "g1", "--variants", "sarsa", "sarsa-ad@1", "--runs", "2",
       "--episodes", "80", "--greedy-every", "5", "--slip", "0.2", "--greedy-rollouts", "3", "--workers", "1",
       "--no-figures", "--checkpoint-period", "0"]


def test_every_run_s_event_file_holds_its_episodes_csv_values_and_its_configuration(tmp_path: Path, capsys):
    out, board = tmp_path / "run", tmp_path / "board"
    assert main([*RUN, "--out", str(out), "--tensorboard", str(board)]) == 0
    runs = runs_of(out / "episodes.csv")
    assert len(runs) == 4
    greedy_outcomes = set()
    for (map_spec, variant, run), rows in runs.items():
        scalars, text = events_of(run_folder(board, map_spec, variant, run))
        assert scalars == expected_events(rows), (map_spec, variant, run)
        assert set(scalars) == EXPECTED_TAGS == set(TAGS)
        assert config_in(text) == json.loads((out / "config.json").read_text())
        greedy_outcomes |= {int(r["greedy_reached"]) for r in rows}
    assert greedy_outcomes == {-1, 0, 1}, "the greedy tags were tried on failed, reached and no rollouts alike"
    assert sorted(p.relative_to(board).as_posix() for p in board.glob("*/*/*")) == [
        "g1/sarsa-ad@1/run-0", "g1/sarsa-ad@1/run-1", "g1/sarsa/run-0", "g1/sarsa/run-1"]
    assert ExperimentConfig.load(out / "config.json").loggers == Loggers(str(board)), "a re-run writes them again"


def test_nothing_is_written_and_config_json_is_unchanged_without_the_option(tmp_path: Path, capsys):
    out = tmp_path / "run"
    assert main([*RUN, "--episodes", "10", "--out", str(out)]) == 0
    assert not list(tmp_path.rglob(EVENT_FILES))
    assert "loggers" not in json.loads((out / "config.json").read_text())
    assert ExperimentConfig.load(out / "config.json").loggers == Loggers(), "an older config.json reads as none"


def test_a_folder_that_cannot_be_written_is_refused_in_one_line_before_the_run(tmp_path: Path, capsys):
    (tmp_path / "taken").write_text("")
    board = tmp_path / "taken" / "board"
    out = tmp_path / "run"
    assert main([*RUN, "--out", str(out), "--tensorboard", str(board)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"adrl: error: loggers.tensorboard='{board}': "), err
    assert not out.exists(), "refused before anything ran"


def test_reproduce_takes_tensorboard_except_for_the_noise_study(capsys):
    assert main(["reproduce", "noise", "--tensorboard", "x"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--tensorboard is for navigation, box-pushing and box-pushing-n" in err


def test_a_live_run_s_events_are_readable_after_each_flush_and_equal_the_finished_writer_s(tmp_path: Path):
    rows = [EpisodeMetrics(i, path_length=10.0 + i / 3, sample_complexity=100 - i, new_actions=i % 2,
                           greedy_path_length=7.25 if i % 2 else 0.0, greedy_reached=(-1, 1, 0)[i % 3],
                           greedy_success=(-1.0, 2 / 3, 0.0)[i % 3]) for i in range(9)]
    with RunTracker(tmp_path / "live", '{"b": 1, "a": [2]}') as tracker:
        for metrics in rows[:5]:
            tracker.episode(metrics.as_row())
        tracker.flush()
        assert [s for s, _ in events_of(tmp_path / "live")[0]["episode/path_length"]] == [0, 1, 2, 3, 4]
        for metrics in rows[5:]:
            tracker.episode(metrics.as_row())
    result = JobResult(Job("g1", "sarsa", 0), [tuple(m.as_row()[f] for f in METRIC_FIELDS) for m in rows], [])
    finished = write_finished_run(tmp_path / "done", result, '{"b": 1, "a": [2]}')
    assert events_of(tmp_path / "live") == events_of(finished)
    scalars, text = events_of(finished)
    assert scalars["greedy/path_length"] == [(1, 7.25), (4, 0.0), (7, 7.25)]
    assert [s for s, _ in scalars["greedy/success_rate"]] == [1, 2, 4, 5, 7, 8]
    assert config_in(text) == {"a": [2], "b": 1}


def test_a_run_folder_written_again_holds_the_new_run_alone(tmp_path: Path):
    first = JobResult(Job("g1", "sarsa", 0), [(i, 1.0, 1, 1, 0, 0.0, 1, False, 0.0, -1, -1.0) for i in range(5)], [])
    second = JobResult(first.job, first.rows[:2], [])
    earlier = write_finished_run(tmp_path, first, "{}")
    for written in earlier.glob(EVENT_FILES):  # another second's file name (names are to the second)
        written.rename(earlier / "events.out.tfevents.1000000000.elsewhere")
    folder = write_finished_run(tmp_path, second, "{}")
    assert [s for s, _ in events_of(folder)[0]["episode/path_length"]] == [0, 1]


def test_map_paths_become_distinct_folder_names():
    assert safe_name("g1") == "g1" and safe_name("sarsa-ad@0.1") == "sarsa-ad@0.1"
    names = {safe_name(n) for n in ("maps/a.map", "maps_a.map", "/abs/maps/a.map", "../a.map")}
    assert len(names) == 4 and all("/" not in n and not n.startswith(".") for n in names)


def test_a_launch_file_s_loggers_reach_the_environment_node_and_change_no_hash(tmp_path: Path):
    base = LaunchConfig.load(Path(__file__).resolve().parents[2] / "launch" / "box_pushing.yaml")
    logged = LaunchConfig.from_dict({**base.to_dict(), "loggers": {"tensorboard": "tb"}})
    assert env_config(logged, RunFolder(tmp_path)).tensorboard == "tb"
    assert env_config(base, RunFolder(tmp_path)).tensorboard == ""
    assert launch_hash(logged) == launch_hash(base)
    with pytest.raises(ConfigError, match=r"unknown key 'loggers.tensorbord'; accepted there are tensorboard"):
        LaunchConfig.from_dict({**base.to_dict(), "loggers": {"tensorbord": "tb"}})
    assert dataclasses.replace(base, loggers=Loggers("tb")).loggers.tensorboard == "tb"
