"""Distributed equals in-process for every team: the issue's mixed teams and generated cases, byte for byte."""

from __future__ import annotations

import csv
import io
import subprocess
import sys
from pathlib import Path

import pytest

from adrl.names import EPISODES_FILE
from tests.ros.differential import check_case

pytestmark = pytest.mark.ros

MIXED_TEAM = """
world: {{task: box-pushing-n, map: box9, max_decisions: 1000}}
episodes: {episodes}
greedy_every: 10
seed: {seed}
domain_id: {domain}
learner: {{alpha: 0.25, gamma: 0.9, epsilon: 0.05, delta: 0.1, q_init: {q_init}}}
agents:
  - {{id: a, learner: jal-ad@0.1}}
  - {{id: b, learner: jal-ad@0.1}}
  - {{id: c, learner: jal}}
record: true
"""


@pytest.mark.parametrize("q_init, seed, episodes", [("backup", 3, 40), ("state", 1, 60), ("state", 2, 60)])
def test_a_mixed_three_agent_team_matches_in_process(tmp_path: Path, worker_domain: int, q_init, seed, episodes):
    """Once the agents' Q initialisation asked about off-map states and died, or a JAL-AD member used its
    own fresh discovery and the environment refused it forever; now both runs match exactly, greedy
    rollouts (every 10 episodes) included. One distributed run holds the CPU latency bound (speed only)."""
    launch_file = tmp_path / "mixed.yaml"
    launch_file.write_text(MIXED_TEAM.format(episodes=episodes, seed=seed, domain=worker_domain, q_init=q_init))
    fast = ["--low-latency"] if q_init == "backup" else []
    for flags, out in ((fast, "distributed"), (["--in-process"], "in_process")):
        run = subprocess.run([sys.executable, "-m", "adrl.cli", "launch", str(launch_file), "--out", str(tmp_path / out),
                              *flags], check=True, capture_output=True, text=True, timeout=300)
        assert ("adrl: low_latency: " in run.stdout) == ("--low-latency" in flags), run.stdout[-2000:]
    distributed = (tmp_path / "distributed" / EPISODES_FILE).read_bytes()
    assert distributed.count(b"\n") == episodes + 1
    assert distributed == (tmp_path / "in_process" / EPISODES_FILE).read_bytes()
    rows = list(csv.DictReader(io.StringIO(distributed.decode())))
    assert [int(r["episode"]) for r in rows if int(r["greedy_reached"]) >= 0] == list(range(9, episodes, 10))


@pytest.mark.parametrize("seed", range(10))
def test_generated_cases_match_in_process(seed: int, worker_domain: int):
    """Ten of scripts/differential's cases (random maps, teams, Q initialisations, rollouts; compiled agents, tags)."""
    case, same = check_case(seed, worker_domain)
    assert same, case.describe()
