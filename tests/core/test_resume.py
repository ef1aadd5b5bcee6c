"""`adrl run --resume`: an in-process experiment killed at any moment (SIGKILL of its process group)
goes on from its checkpoints to the same episodes.csv; bad checkpoints are refused in one line."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from adrl.experiments.checkpoints import FOLDER, CheckpointStore
from adrl.experiments.config import ExperimentConfig
from adrl.experiments.jobs import Job, jobs_of
from adrl.experiments.runner import run_experiment
from adrl.names import EPISODES_FILE, RESUMED_FILE
from tests.core.spoiled_checkpoints import REFUSALS, spoil
from tests.core.test_json_files import strictly

ADRL = str(Path(sys.executable).parent / "adrl")
CASES = {
    "box pushing, reference learners": ["--preset", "box-pushing", "--runs", "2", "--episodes", "600",
                                        "--variants", "jal-ad@0.1", "--checkpoint-period", "0.0001", "--workers", "1",
                                        "--engine", "reference"],
    "box pushing, compiled team kernel": ["--preset", "box-pushing", "--task", "box-pushing-n", "--num-agents", "3",
                                          "--runs", "3", "--episodes", "6000", "--checkpoint-period", "0.0001",
                                          "--workers", "2"],
    "navigation, compiled kernel": ["--preset", "navigation", "--runs", "3", "--episodes", "3000",
                                    "--checkpoint-period", "0.0001", "--workers", "2"],
    "continuous navigation, compiled kernel": ["--task", "continuous-navigation", "--maps", "g1", "--variants",
                                               "sarsa-ad@0", "--runs", "2", "--episodes", "12000",
                                               "--checkpoint-period", "0.0001", "--workers", "2"],
}


def headers(folder: Path) -> list[dict]:
    found = []
    for path in sorted((folder / FOLDER).glob("*.ckpt")):
        with contextlib.suppress(OSError, ValueError):  # being replaced right now
            found.append(strictly(path.read_bytes().partition(b"\n")[0].decode()))  # a header is strict JSON
    return found


@pytest.mark.parametrize("case", list(CASES))
def test_a_killed_run_resumes_to_the_same_episodes(case: str, tmp_path: Path):
    out = tmp_path / "killed"
    run = subprocess.Popen([ADRL, "run", *CASES[case], "--out", str(out), "--no-figures"], start_new_session=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 300
    while not (unfinished := [h for h in headers(out) if not h["finished"]]):
        assert run.poll() is None, "the run ended before a checkpoint of an unfinished job was seen"
        assert time.monotonic() < deadline, "no checkpoint within 300 s"
        time.sleep(0.02)
    os.killpg(run.pid, signal.SIGKILL)  # the CLI and its workers, mid-run
    run.wait()
    assert not (out / EPISODES_FILE).exists()
    resumed = subprocess.run([ADRL, "run", "--resume", str(out), "--no-figures"], capture_output=True, text=True,
                             timeout=600)
    assert resumed.returncode == 0, resumed.stderr
    assert not (out / FOLDER).exists(), "checkpoints are removed once done"
    continued = {(j["map"], j["variant"], j["run"]): j["from_episode"]
                 for j in json.loads((out / RESUMED_FILE).read_text())["jobs"]}
    for header in unfinished:  # a newer checkpoint may have replaced the one seen: at least as far, never less
        assert continued[tuple(header["job"])] >= header["episodes"] > 0, (header, continued)
    assert f"{json.loads((out / RESUMED_FILE).read_text())['continued']} runs continued" in resumed.stdout
    config = ExperimentConfig.load(out / "config.json")
    whole = run_experiment(config, tmp_path / "whole", show_progress=False, figures=False)
    assert (out / EPISODES_FILE).read_bytes() == (whole / EPISODES_FILE).read_bytes()
    again = subprocess.run([ADRL, "run", "--resume", str(out)], capture_output=True, text=True, timeout=60)
    assert again.returncode == 0 and "is complete: nothing to resume" in again.stdout


def small_config() -> ExperimentConfig:
    return ExperimentConfig(task="box-pushing", maps=("box9",), variants=("jal",), runs=1, episodes=60,
                            num_agents=2, workers=1, engine="reference", checkpoint_period=0.0001, window=10)




@pytest.mark.parametrize("how", list(REFUSALS))
def test_a_bad_checkpoint_is_refused_in_one_line_and_the_previous_one_is_used(how: str, tmp_path: Path, capsys):
    from adrl.experiments import runner

    config = small_config()
    job: Job = jobs_of(config)[0]
    whole = runner.run_job((config, job, None))
    store = CheckpointStore(tmp_path, config.to_json())
    saves = []
    original = CheckpointStore.save

    def save_then_stop(self, job, episodes, finished, payload):  # type: ignore[no-untyped-def]
        original(self, job, episodes, finished, payload)
        saves.append(episodes)
        if episodes == 40:
            raise KeyboardInterrupt  # stands for the kill: the run ends right after its second checkpoint

    CheckpointStore.save = save_then_stop  # type: ignore[method-assign]
    try:
        with pytest.raises(KeyboardInterrupt):
            runner.run_job((config, job, store))
    finally:
        CheckpointStore.save = original  # type: ignore[method-assign]
    assert saves == [20, 40]
    newest = store.path(job)
    assert newest.with_suffix(".ckpt.prev").exists(), "the 20-episode checkpoint is kept as the previous one"
    spoil(newest, how, store.key)
    capsys.readouterr()
    resumed = runner.run_job((config, job, store))
    said = capsys.readouterr().err.strip().splitlines()
    assert len(said) == 1 and str(newest) in said[0] and REFUSALS[how] in said[0] and "using the previous one" in said[0]
    assert resumed.resumed_from == 20, "the previous (20-episode) checkpoint was used, not a fresh start"
    assert resumed.rows == whole.rows, "resumed from the previous checkpoint to the same rows"


def test_with_no_good_checkpoint_the_run_starts_over(tmp_path: Path, capsys):
    from adrl.experiments import runner

    config = small_config()
    job = jobs_of(config)[0]
    store = CheckpointStore(tmp_path, config.to_json())
    store.folder.mkdir(parents=True)
    store.path(job).write_bytes(b"garbage")
    started_over = runner.run_job((config, job, store))
    assert started_over.resumed_from == 0 and started_over.rows == runner.run_job((config, job, None)).rows
    assert "not an adrl checkpoint" in capsys.readouterr().err


def interrupted_run(config: ExperimentConfig, out: Path, monkeypatch, at: int = 40) -> None:
    """``adrl run`` of ``config`` into ``out``, killed (KeyboardInterrupt) right after its checkpoint at ``at``."""
    original = CheckpointStore.save

    def save_then_stop(self, job, episodes, finished, payload):  # type: ignore[no-untyped-def]
        original(self, job, episodes, finished, payload)
        if episodes == at:
            raise KeyboardInterrupt

    with monkeypatch.context() as killed:
        killed.setattr(CheckpointStore, "save", save_then_stop)
        with pytest.raises(KeyboardInterrupt):
            run_experiment(config, out, show_progress=False, figures=False)


def test_a_resume_refuses_tampered_checkpoints_in_one_line_each_and_starts_that_run_over(tmp_path: Path, monkeypatch,
                                                                                      capsys):
    from adrl.cli import main

    config, out = small_config(), tmp_path / "run"
    interrupted_run(config, out, monkeypatch)
    newest = CheckpointStore(out, config.to_json()).path(jobs_of(config)[0])
    tampered = [newest, newest.with_suffix(".ckpt.prev")]
    for path in tampered:  # the episodes done, raised
        line, _, rest = path.read_bytes().partition(b"\n")
        path.write_bytes(line.replace(b'"episodes": ', b'"episodes": 5') + b"\n" + rest)
    capsys.readouterr()
    assert main(["run", "--resume", str(out), "--no-figures"]) == 0
    err = capsys.readouterr().err  # a refusal may follow the progress bar on its line
    said = [line[line.index("adrl: "):] for line in err.splitlines() if "adrl: " in line]
    assert said == [f"adrl: checkpoint {path} refused: its MAC does not match: tampered, or written with another "
                    f"run's key; using the previous one" for path in tampered]
    assert json.loads((out / RESUMED_FILE).read_text())["started_over"] == 1
    whole = run_experiment(config, tmp_path / "whole", show_progress=False, figures=False)
    assert (out / EPISODES_FILE).read_bytes() == (whole / EPISODES_FILE).read_bytes()


def test_a_resume_stops_at_a_checkpoint_of_another_code_version_unless_allowed(tmp_path: Path, monkeypatch, capsys):
    from adrl import checkpoint_files
    from adrl.cli import main

    config, out = small_config(), tmp_path / "run"
    with monkeypatch.context() as old_adrl:
        old_adrl.setattr(checkpoint_files, "code_version", lambda: {"adrl": "0.0.9", "commit": None})
        interrupted_run(config, out, monkeypatch)
    newest = CheckpointStore(out, config.to_json()).path(jobs_of(config)[0])
    capsys.readouterr()
    assert main(["run", "--resume", str(out), "--no-figures"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[-1] == (f"adrl: error: checkpoint {newest} refused: written by adrl 0.0.9 (no git commit), this is "
                       f"{checkpoint_files.describe_code(checkpoint_files.code_version())}; --allow-other-version goes "
                       f"on from it")
    assert not any("adrl" in line for line in err[:-1]), err
    assert not (out / EPISODES_FILE).exists() and newest.exists(), "nothing was run again, nothing removed"
    assert main(["run", "--resume", str(out), "--no-figures", "--allow-other-version"]) == 0
    assert json.loads((out / RESUMED_FILE).read_text())["jobs"][0]["from_episode"] == 40
    whole = run_experiment(config, tmp_path / "whole", show_progress=False, figures=False)
    assert (out / EPISODES_FILE).read_bytes() == (whole / EPISODES_FILE).read_bytes()
    assert main(["run", "--allow-other-version", "--out", str(tmp_path / "x")]) == 2
    assert "--allow-other-version is for --resume RUNDIR" in capsys.readouterr().err
