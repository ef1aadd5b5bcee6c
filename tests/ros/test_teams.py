"""Swapping agent nodes: plugin learners, n agents, mixed teams."""

from __future__ import annotations

import dataclasses
import re
import textwrap
from pathlib import Path

import pytest

from adrl.logs.reader import read_info
from adrl.runtime.launch_config import AgentSpec, LaunchConfig, WorldSpec
from adrl.runtime.launcher import launch
from tests.ros.runs import distributed_rows, in_process_rows

pytestmark = pytest.mark.ros

PLUGIN = '''
"""A learner written outside adrl: always pushes towards the goal along its own axis."""
from adrl.worlds.action_sets import ActionSets


class TowardsGoal:
    def __init__(self, task, agent, config, cost, rng):
        self.task, self.agent, self.rng = task, agent, rng
        self.sets = ActionSets(task)
        self.seen = 0

    def act(self, obs):
        for d in obs.discoveries:
            self.apply(d)
        self.seen += 1
        axis = self.agent
        gap = self.task.goal[axis] - obs.state[axis]
        if self.rng.uniform() < 0.2:
            own = self.sets.get(obs.state)[self.agent]
            return own[self.rng.index(len(own))]
        return ((gap > 0) - (gap < 0),)

    def greedy_component(self, state):
        gap = self.task.goal[self.agent] - state[self.agent]
        return ((gap > 0) - (gap < 0),)

    def learn(self, joint):
        return []

    def finish(self, obs):
        return []

    def apply(self, discovery):
        self.sets.add(discovery.state, discovery.joint)
'''


def test_a_learner_defined_only_in_the_test_runs_as_a_node(tmp_path: Path, worker_domain: int):
    (tmp_path / "my_learners.py").write_text(textwrap.dedent(PLUGIN))
    config_file = tmp_path / "team.yaml"
    config_file.write_text(f"""
world: {{task: box-pushing, map: box9, max_decisions: 300}}
episodes: 8
seed: 4
domain_id: {worker_domain}
record: true
learner: {{alpha: 0.25, epsilon: 0.01, delta: 0.1}}
agents:
  - {{id: x, learner: "my_learners:TowardsGoal"}}
  - {{id: y, learner: jal-ad@0.1}}
""")
    config = LaunchConfig.load(config_file)
    out = tmp_path / "out"
    result = launch(config, out, config_dir=tmp_path)
    assert result.lost == {}
    rows = distributed_rows(out)
    assert len(rows) == 8
    assert rows == in_process_rows(config)
    info = read_info(out / "run.mcap")
    assert info.run["launch"]["agents"][0]["learner"] == "my_learners:TowardsGoal"


def test_three_agents_as_processes_match_in_process(launch_config, tmp_path: Path):
    config = launch_config(
        world=WorldSpec(task="box-pushing-n", map="box9", max_decisions=500), episodes=10, seed=9,
        agents=tuple(AgentSpec(i, "jal-ad@0.1") for i in ("a", "b", "c")),
    )
    launch(config, tmp_path)
    assert distributed_rows(tmp_path) == in_process_rows(config)


def test_mixed_team_runs_and_is_recorded(launch_config, tmp_path: Path):
    base = LaunchConfig.load(Path(__file__).resolve().parents[2] / "launch" / "mixed_team.yaml")
    config = dataclasses.replace(base, episodes=12, domain_id=launch_config().domain_id)
    result = launch(config, tmp_path)
    assert result.lost == {}
    assert distributed_rows(tmp_path) == in_process_rows(config)
    info = read_info(tmp_path / "run.mcap")
    assert info.topics["/adrl/episode"][1] == 12
    assert [a["learner"] for a in info.run["launch"]["agents"]] == ["jal-ad@0.1", "independent"]


OUT_OF_SET = '''
"""A learner that breaks the contract: it answers a push its set does not hold."""
from adrl.worlds.action_sets import ActionSets


class OutOfSet:
    """Acts in its set at the start (so the launch's preflight lets it in), outside it afterwards."""

    def __init__(self, task, agent, config, cost, rng):
        self.sets = ActionSets(task)
        self.calls = 0

    def act(self, obs):
        self.calls += 1
        return (0,) if self.calls == 1 else (2,)

    def greedy_component(self, state):
        return (0,)

    def learn(self, joint):
        return []

    def finish(self, obs):
        return []

    def apply(self, discovery):
        pass
'''


def test_an_agent_that_disagrees_about_its_set_stops_the_run_in_one_line(tmp_path: Path, worker_domain: int):
    import subprocess
    import sys

    (tmp_path / "bad_learners.py").write_text(textwrap.dedent(OUT_OF_SET))
    launch_file = tmp_path / "team.yaml"
    launch_file.write_text(f"""
world: {{task: box-pushing, map: box9}}
episodes: 3
domain_id: {worker_domain}
resend_period: 0.2
record: true
agents: [{{id: x, learner: jal-ad}}, {{id: y, learner: "bad_learners:OutOfSet"}}]
""")
    said = r"action \[2\] of agent 1 is not in its set at state \(\d+, \d+\); accepted are \[\[-1\], \[0\], \[1\]\]"
    in_process = subprocess.run([sys.executable, "-m", "adrl.cli", "launch", str(launch_file), "--in-process",
                                 "--out", str(tmp_path / "ip")], capture_output=True, text=True, timeout=120)
    assert in_process.returncode == 2 and re.search(f"agent 'y': {said}", in_process.stderr), in_process.stderr
    assert "Traceback" not in in_process.stderr
    distributed = subprocess.run([sys.executable, "-m", "adrl.cli", "launch", str(launch_file), "--out",
                                  str(tmp_path / "d")], capture_output=True, text=True, timeout=120)
    assert distributed.returncode != 0
    assert re.search(f"disagree about its action set: agent 'y': {said}", distributed.stderr), distributed.stderr
    assert "run.mcap (closed," in distributed.stderr, "the recording is closed"
