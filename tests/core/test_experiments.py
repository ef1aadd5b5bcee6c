"""The experiment runner: reproducible to the byte, re-runnable from its record, with figures."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest
import yaml

from adrl.cli import main
from adrl.errors import ConfigError
from adrl.experiments.config import ExperimentConfig, paper_box_pushing, paper_navigation
from adrl.experiments.runner import run_experiment
from adrl.learners.config import LearnerConfig

TINY = ExperimentConfig(maps=("g1",), variants=("sarsa", "sarsa-ad@0"), runs=2, episodes=30, window=10,
                        max_decisions=300, workers=2, seed=7)


def test_same_root_seed_same_bytes(tmp_path: Path):
    a = run_experiment(TINY, tmp_path / "a", show_progress=False, figures=False)
    b = run_experiment(TINY, tmp_path / "b", show_progress=False, figures=False)
    assert (a / "episodes.csv").read_bytes() == (b / "episodes.csv").read_bytes()
    c = run_experiment(ExperimentConfig(**{**TINY.__dict__, "seed": 8}), tmp_path / "c",
                       show_progress=False, figures=False)
    assert (a / "episodes.csv").read_bytes() != (c / "episodes.csv").read_bytes()


def test_parallel_and_serial_runs_agree(tmp_path: Path):
    serial = ExperimentConfig(**{**TINY.__dict__, "workers": 1})
    a = run_experiment(TINY, tmp_path / "a", show_progress=False, figures=False)
    b = run_experiment(serial, tmp_path / "b", show_progress=False, figures=False)
    assert (a / "episodes.csv").read_bytes() == (b / "episodes.csv").read_bytes()


def test_run_folder_can_be_rerun_from_its_config(tmp_path: Path):
    out = run_experiment(TINY, tmp_path / "a", show_progress=False, figures=True)
    assert ExperimentConfig.load(out / "config.json") == TINY
    assert main(["run", "--config", str(out / "config.json"), "--out", str(tmp_path / "b"), "--no-figures"]) == 0
    assert (out / "episodes.csv").read_bytes() == (tmp_path / "b" / "episodes.csv").read_bytes()
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["maps"]["g1"]) == {"sarsa", "sarsa-ad@0"}
    assert {p.name for p in (out / "figures").iterdir()} == {"G1_curves.png", "G1_paths.png"}
    header = (out / "episodes.csv").read_text().splitlines()[0]
    assert header == ("map,variant,run,episode,path_length,decisions,sample_complexity,new_actions,"
                      "episode_return,steps,truncated,greedy_path_length,greedy_reached,greedy_success")
    assert len((out / "episodes.csv").read_text().splitlines()) == 1 + 2 * 2 * 30


def test_box_pushing_runs_and_jal_ad_discovers(tmp_path: Path):
    config = paper_box_pushing(runs=1, episodes=40, window=10, workers=1)
    out = run_experiment(config, tmp_path, show_progress=False, figures=False)
    summary = json.loads((out / "summary.json").read_text())["maps"]["box9"]
    assert summary["jal"]["new_actions"]["mean"] == 0
    assert summary["jal-ad@0.1"]["new_actions"]["mean"] > 0


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"runs": 0}, r"runs=0 must be a whole number >= 1"),
        ({"task": "chess"}, r"task='chess' is unknown; accepted are navigation, box-pushing"),
        ({"variants": ("sarsa-ad@x",)}, r"delta 'x' is not a number"),
        ({"variants": ("q-learning",)}, r"unknown variant 'q-learning'"),
        ({"task": "box-pushing", "num_agents": 3}, r"takes 2..2 agents, got num_agents=3"),
    ],
)
def test_bad_configuration_is_named(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        ExperimentConfig(**kwargs)


def test_an_experiment_file_that_states_delta_twice_with_two_values_is_refused(tmp_path: Path):
    """learner.delta beside a variant's @DELTA: the suffix would silently win, so the file is refused in one line
    naming both; stated once, or twice alike, it is read."""
    path = tmp_path / "exp.yaml"
    head = "task: box-pushing\nmaps: [box9]\nnum_agents: 2\nvariants: [jal, jal-ad@0.1]\n"
    path.write_text(head + "learner: {delta: 0.2}\n")
    with pytest.raises(ConfigError) as refused:
        ExperimentConfig.load(path)
    assert str(refused.value) == (f"{path}: variant 'jal-ad@0.1' says delta 0.1 but learner.delta says 0.2; "
                                  "state delta once (either alone, or both equal)")
    for learner in ("learner: {delta: 0.1}\n", "learner: {alpha: 0.25}\n", ""):
        path.write_text(head + learner)
        assert ExperimentConfig.load(path).variants == ("jal", "jal-ad@0.1")


def test_a_run_record_is_read_as_recorded_though_it_states_learner_delta_beside_other_deltas(tmp_path: Path):
    """config.json states every field: the navigation experiment's learner.delta 0 beside sarsa-ad@1 is its record,
    not a second statement, so `adrl run --config RUNDIR/config.json` re-runs it; the same keys as YAML are refused."""
    config = paper_navigation(runs=1)
    assert config.variants == ("sarsa", "all-actions", "sarsa-ad@0", "sarsa-ad@1") and config.learner.delta == 0
    record = tmp_path / "config.json"
    record.write_text(config.to_json() + "\n")
    assert ExperimentConfig.load(record) == config
    written = tmp_path / "exp.yaml"
    written.write_text(yaml.safe_dump(json.loads(config.to_json())))
    with pytest.raises(ConfigError, match=r"variant 'sarsa-ad@1' says delta 1 but learner.delta says 0;"):
        ExperimentConfig.load(written)


@pytest.mark.parametrize("verb", ["run", "reproduce", "launch", "map", "demo", "info", "plot", "rerun"])
def test_every_verb_has_help(verb, capsys):
    """`adrl VERB --help` prints its options (field docs with a '%' once broke argparse's formatting)."""
    with pytest.raises(SystemExit) as exit_info:
        main([verb, "--help"])
    assert exit_info.value.code == 0 and "usage: adrl" in capsys.readouterr().out


def test_cli_help_and_errors(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--help"])
    assert exit_info.value.code == 0
    assert "reproduce" in capsys.readouterr().out
    assert main(["run", "--maps", "nowhere.map", "--runs", "1", "--episodes", "1"]) == 2
    assert "map file not found: nowhere.map" in capsys.readouterr().err


def test_cli_run_smoke(tmp_path: Path, capsys):
    code = main(["run", "--preset", "navigation", "--maps", "g2", "--variants", "sarsa", "all-actions",
                 "--runs", "1", "--episodes", "5", "--window", "2", "--epsilon", "0.3", "--out", str(tmp_path)])
    assert code == 0
    assert "g2" in capsys.readouterr().out
    config = ExperimentConfig.load(tmp_path / "config.json")
    assert config.learner.epsilon == 0.3 and config.variants == ("sarsa", "all-actions")


def test_cli_map_check(tmp_path: Path, capsys):
    assert main(["map", "g1", "--draw", str(tmp_path / "g1.png")]) == 0
    assert (tmp_path / "g1.png").stat().st_size > 0
    bad = tmp_path / "bad.map"
    bad.write_text("start: 0 0\ngoal: 1 1\ngrid:\n.?\n")
    assert main(["map", str(bad)]) == 2
    assert "unknown grid symbol '?'" in capsys.readouterr().err


@pytest.mark.parametrize("map_spec", ["g1", "g2"])
def test_compiled_kernel_matches_the_reference_learner(tmp_path: Path, map_spec):
    from adrl.experiments.config import paper_navigation

    base = paper_navigation(maps=(map_spec,), runs=2, episodes=150, window=10, max_decisions=400, seed=5,
                            learner=LearnerConfig(alpha=0.125, epsilon=0.15, q_init="backup", test_final_window=True))
    compiled = run_experiment(base, tmp_path / "compiled", show_progress=False, figures=False)
    ref = run_experiment(dataclasses.replace(base, engine="reference"), tmp_path / "ref", show_progress=False,
                         figures=False)
    assert (compiled / "episodes.csv").read_bytes() == (ref / "episodes.csv").read_bytes()
    assert (compiled / "paths.json").read_text() == (ref / "paths.json").read_text()


def test_reproduce_box_pushing_n_prints_table_sizes_and_peak_memory(tmp_path, capsys):
    from adrl.cli import main

    assert main(["reproduce", "box-pushing-n", "--runs", "1", "--episodes", "3", "--agents", "2", "3",
                 "--workers", "1", "--out", str(tmp_path)]) == 0
    said = capsys.readouterr().out
    assert "2 agents: each JAL agent's joint table holds 25 values per state" in said
    assert "3 agents: each JAL agent's joint table holds 125 values per state" in said
    assert said.count("peak memory so far: ") == 2 and (tmp_path / "scaling.csv").exists()
