"""The distributed runtime: nodes as processes add transport and nothing else."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import time
from pathlib import Path

import pytest

from adrl.runtime.launch_config import AgentSpec, WorldSpec
from adrl.runtime.launcher import NodeDied, launch

from tests.ros.runs import distributed_rows, in_process_rows, kill_9_once_running

pytestmark = pytest.mark.ros


def test_box_pushing_matches_in_process(launch_config, tmp_path: Path):
    config = launch_config(episodes=25, seed=3)
    launch(config, tmp_path)
    assert distributed_rows(tmp_path) == in_process_rows(config)


def test_navigation_matches_in_process(launch_config, tmp_path: Path):
    config = launch_config(
        world=WorldSpec(task="navigation", map="g1", max_decisions=400), episodes=12, seed=5,
        agents=(AgentSpec("walker", "sarsa-ad@0"),),
    )
    config = dataclasses.replace(config, learner=dataclasses.replace(config.learner, alpha=0.125, epsilon=0.15))
    launch(config, tmp_path)
    assert distributed_rows(tmp_path) == in_process_rows(config)


def test_launcher_reports_which_node_died(launch_config, tmp_path: Path):
    config = launch_config(episodes=100000)
    killer, killed = kill_9_once_running(f"agent_node .*adrl_agent_y.*{tmp_path}", tmp_path, delay=1.0)
    started = time.monotonic()
    with pytest.raises(NodeDied, match=r"node 'agent y' died \(exit code -9\)") as info:
        launch(config, tmp_path)
    killer.join()
    assert "at_ns" in killed
    assert info.value.node == "agent y"
    assert time.monotonic() - started < 60
    leftover = subprocess.run(["pgrep", "-f", str(tmp_path)], capture_output=True, text=True).stdout.split()
    assert leftover == [], "the launcher stops every other node"


def test_cli_launch_exits_non_zero_naming_the_node(tmp_path: Path, worker_domain: int):
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"""
world: {{task: box-pushing, map: box9}}
episodes: 3
domain_id: {worker_domain}
record: false
agents:
  - {{id: x, learner: jal-ad}}
  - {{id: y, learner: "adrl.learners.observer:Observer"}}
""")
    result = subprocess.run([sys.executable, "-m", "adrl.cli", "launch", str(bad), "--out", str(tmp_path / "o")],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode != 0
    assert "node 'agent y' died" in result.stderr


def test_unknown_and_duplicate_agent_ids_are_refused(launch_config, tmp_path: Path):
    config = launch_config(episodes=2)
    bin_dir = Path(sys.executable).parent
    intruders = []

    def extra(out: Path):
        from adrl.runtime.launcher import NodeProcess, write_params
        nodes = []
        for name, agent_id in (("intruder", "z"), ("twin", "x")):
            params = write_params(out / f"{name}.yaml", {"agent_id": agent_id, "register_timeout": 20.0})
            nodes.append(NodeProcess(f"agent {name}", [str(bin_dir / "agent_node"), "--ros-args", "-r",
                                                        f"adrl_agent:__node:=adrl_{name}", "--params-file", str(params)],
                                     out / f"{name}.log"))
        intruders.extend(nodes)
        return nodes

    with pytest.raises(NodeDied) as info:
        launch(config, tmp_path, extra_nodes=extra)
    logs = {n.name: n.log_path.read_text() for n in intruders}
    refused = [text for text in logs.values() if "registration refused" in text]
    assert refused, logs
    assert info.value.code == 2, "a refused agent exits with a usage error, not a crash"
    assert "agent id 'z' is not configured; configured ids are ['x', 'y']" in logs["agent intruder"] or \
        "already registered (duplicate agent)" in logs["agent twin"]
