"""Checkpoints of distributed runs: one boundary every node has, bad files refused in one line (issue #15)."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from adrl.runtime.run_checkpoints import KEEP, NodeCheckpoints, checkpoint_due, common_boundary
from adrl.runtime.supervision import Restart, is_stopped, restartable
from tests.core.spoiled_checkpoints import REFUSALS, spoil

NODES = ["env", "agent_x", "agent_y"]
HASH = "0123456789abcdef"


def stores(tmp_path: Path, boundaries: dict[str, list[int]]) -> dict[str, NodeCheckpoints]:
    made = {}
    for node in NODES:
        made[node] = NodeCheckpoints(tmp_path, node, HASH)
        for episodes in boundaries.get(node, [10, 20, 30]):
            made[node].save(episodes, {"node": node, "episodes": episodes})
    return made




def test_the_newest_boundary_every_node_has_is_the_one_to_go_on_from(tmp_path: Path):
    stores(tmp_path, {"agent_y": [10, 20]})  # agent y died before its write at 30
    assert common_boundary(tmp_path, NODES, HASH) == (20, [])
    assert common_boundary(tmp_path / "nothing", NODES, HASH) == (0, [])


@pytest.mark.parametrize("how", list(REFUSALS))
def test_a_bad_checkpoint_is_refused_in_one_line_and_an_older_boundary_is_used(tmp_path: Path, how: str):
    made = stores(tmp_path, {})
    spoil(made["agent_x"].path(30), how)
    boundary, refused = common_boundary(tmp_path, NODES, HASH)
    assert boundary == 20
    assert len(refused) == 1 and str(made["agent_x"].path(30)) in refused[0] and REFUSALS[how] in refused[0]
    assert "\n" not in refused[0] and refused[0].endswith("using an older boundary")
    assert made["agent_x"].load(20) == {"node": "agent_x", "episodes": 20}


def test_each_node_keeps_its_newest_boundaries_only(tmp_path: Path):
    store = stores(tmp_path, {"env": list(range(10, 100, 10))})["env"]
    assert store.boundaries() == list(range(90, 90 - 10 * KEEP, -10))


def test_checkpoints_follow_every_kth_episode_but_not_the_last():
    assert [e for e in range(50) if checkpoint_due(e, 50, 10)] == [9, 19, 29, 39]
    assert not any(checkpoint_due(e, 50, 0) for e in range(50))


def test_which_deaths_are_faults_to_restart():
    assert restartable(-9, "agent") and restartable(3, "agent") and restartable(1, "agent")
    assert restartable(None, "env") and restartable(-9, "env")
    assert not restartable(2, "agent"), "a refused configuration is refused again"
    assert not restartable(1, "env"), "the environment ended the run for a reason it named"


def test_a_stopped_process_is_seen_stopped():
    proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        assert not is_stopped(proc.pid)
        proc.send_signal(signal.SIGSTOP)
        deadline = time.monotonic() + 10
        while not is_stopped(proc.pid):
            assert time.monotonic() < deadline, "the process never showed as stopped"
            time.sleep(0.01)
    finally:
        proc.kill()
        proc.wait()


def test_a_restart_says_what_failed_and_what_is_run_again():
    said = str(Restart(2, "node 'env' was killed by SIGKILL", "12:00:01", 57, 50))
    assert said == ("restart 2: node 'env' was killed by SIGKILL at 12:00:01 after 57 episodes; every node goes on "
                    "from the checkpoint after 50 episodes, 7 episodes to run again")
