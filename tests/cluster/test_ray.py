"""Experiments on Ray (issue #34): `--cluster` gives the local runner's run folder byte for byte, on a local Ray,
after a worker is killed, after Ctrl-C and `--resume`; a sweep on a two-node cluster in two simulated hosts gives
the local sweep's folder. Every
Ray here is started and stopped by its test, its dashboard off, and none of its processes is left behind.

One file, so pytest-xdist (--dist loadfile) runs these one after another: two Rays at once would starve the
suite's two cores."""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from adrl.experiments.checkpoints import FOLDER
from adrl.experiments.config import ExperimentConfig
from adrl.experiments.runner import run_experiment
from adrl.experiments.sweep import SweepConfig, run_sweep, trial_folder
from adrl.json_files import read_json
from adrl.names import EPISODES_FILE, RESUMED_FILE, SUMMARY_FILE
from tests.cluster.ray_hosts import new_ray_root, processes_under, ray_cluster, ray_env, run_on, wait_for, wait_until_gone, with_signal
from tests.core.test_resume import headers
from tests.ros.hosts import SimulatedHosts

ADRL = str(Path(sys.executable).parent / "adrl")
COMPARED = ("config.json", EPISODES_FILE, SUMMARY_FILE, "paths.json")
"""The files of a run folder that must be the same bytes whichever engine ran it."""
RUNS = ["--maps", "g1", "--variants", "sarsa-ad@0", "--runs", "4", "--episodes", "3000", "--engine", "reference",
        "--no-figures", "--workers", "2", "--checkpoint-period", "0.2"]
"""Four runs of a few seconds each (the readable learners), checkpointed often: long enough to be killed midway,
and for a second node to take some."""


SWEEP = {"experiment": {"maps": ["g1"], "variants": ["sarsa-ad"], "runs": 2, "episodes": 1000, "engine": "reference",
                        "checkpoint_period": 0.2},
         "grid": {"learner.delta": [0.0, 1.0]}}
"""A sweep of four runs as long as RUNS'."""


def config_of(flags: list[str]) -> ExperimentConfig:
    from adrl.cli import build_parser, config_from_args

    return config_from_args(build_parser().parse_args(["run", *flags]), ExperimentConfig())


@pytest.fixture(scope="module")
def local(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The local runner's run folder (process pool), to compare with."""
    return run_experiment(config_of(RUNS), tmp_path_factory.mktemp("local") / "run", show_progress=False,
                          figures=False)


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The sweep on the local process pool, to compare with."""
    return run_sweep(SweepConfig.from_dict(SWEEP), tmp_path_factory.mktemp("local") / "sweep", workers=2)


@pytest.fixture
def ray_dir() -> Iterator[Path]:
    """A Ray root of this test's own; checks no process of it is left."""
    root = new_ray_root()
    yield root
    leftover = wait_until_gone(root, 30)
    for pid in leftover:  # clean up for the next test before failing this one
        with_signal(pid, signal.SIGKILL)
    assert not leftover, f"Ray processes left behind: {leftover}"
    subprocess.run(["rm", "-rf", str(root)], check=False)


def same_bytes(a: Path, b: Path) -> None:
    for name in COMPARED:
        assert (a / name).read_bytes() == (b / name).read_bytes(), f"{name} differs between {a} and {b}"


def adrl_run(root: Path, *args: str) -> subprocess.Popen[str]:
    """``adrl run ARGS`` on this Ray root, as from a terminal: SIGINT at its default, so Python turns it into
    KeyboardInterrupt even when the suite itself was started in the background (SIGINT ignored, inherited)."""
    return subprocess.Popen([ADRL, "run", *args], env=ray_env(root), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def test_a_killed_ray_worker_is_retried_and_the_run_folder_is_the_local_runners_byte_for_byte(
        local: Path, ray_dir: Path, tmp_path: Path):
    run = adrl_run(ray_dir, *RUNS, "--cluster", "ray", "--out", str(tmp_path / "ray"))
    victim = wait_for("a Ray worker running a run", lambda: next(
        (pid for pid, cmd in processes_under(ray_dir).items() if cmd.startswith("ray::_placed")), None))
    with_signal(victim, signal.SIGKILL)
    _, err = run.communicate(timeout=300)
    assert run.returncode == 0, err
    assert victim not in processes_under(ray_dir)
    same_bytes(local, tmp_path / "ray")
    assert re.search(r"Ray ran 4 tasks in [0-9.]+ s on 1 node: \S+ 4", err), err
    assert "4/4" in err, "the progress bar counts finished runs"


def test_ctrl_c_cancels_every_ray_task_and_resume_goes_on_to_the_same_results(local, ray_dir: Path, tmp_path: Path):
    folder = tmp_path / "ray"
    run = adrl_run(ray_dir, *RUNS, "--cluster", "ray", "--out", str(folder))
    wait_for("a checkpoint of a run under way", lambda: any(not h["finished"] for h in headers(folder)))
    run.send_signal(signal.SIGINT)  # a run is under way: the command cannot have ended
    _, err = run.communicate(timeout=120)
    assert run.returncode == 130, err
    assert not wait_until_gone(ray_dir, 60), "Ctrl-C stops every Ray process the command started"
    assert not (folder / SUMMARY_FILE).exists() and list((folder / FOLDER).glob("*.ckpt"))
    resumed = adrl_run(ray_dir, "--resume", str(folder), "--cluster", "ray", "--no-figures")
    _, err = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, err
    assert read_json(folder / RESUMED_FILE)["continued"] >= 1, "runs went on from their checkpoints"
    same_bytes(local, folder)


def test_a_sweep_on_a_two_node_ray_cluster_in_two_simulated_hosts_runs_tasks_on_both(local_sweep: Path,
                                                                                     ray_dir: Path, tmp_path: Path):
    with SimulatedHosts(["head", "worker"]) as hosts, ray_cluster(hosts, ["head", "worker"], ray_dir,
                                                                  tmp_path) as address:
        (tmp_path / "sweep.yaml").write_text(json.dumps(SWEEP))
        driver = run_on(hosts, "head", [ADRL, "sweep", str(tmp_path / "sweep.yaml"), "--cluster", address, "--out",
                                        str(tmp_path / "cluster"), "--no-report"], ray_dir, timeout=300)
        assert driver.returncode == 0, driver.stderr
    placed = re.search(r"Ray ran 4 tasks in [0-9.]+ s on 2 nodes: (\S+) (\d+), (\S+) (\d+)", driver.stderr)
    assert placed, driver.stderr
    print(placed.group(0))  # the note quotes it
    assert {placed.group(1), placed.group(3)} == {hosts.hosts["head"].address, hosts.hosts["worker"].address}
    assert int(placed.group(2)) > 0 and int(placed.group(4)) > 0
    for name in ("results.csv", "results.json", "sweep.json"):
        assert (tmp_path / "cluster" / name).read_bytes() == (local_sweep / name).read_bytes(), name
    for trial in (0, 1):
        same_bytes(trial_folder(local_sweep, trial), trial_folder(tmp_path / "cluster", trial))
