"""Every script in examples/ runs to the end with small settings and prints what it promises; those that
learn have learned (fewer decisions per episode at the end than at the start: the runs are seeded, so
this holds on every machine or on none)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = {
    # script: (arguments with small settings, a pattern its output must match, needs ROS)
    "gym_q_learning.py": (["--episodes", "60"], r"decisions per episode: first 6 episodes [\d.]+, last 6 [\d.]+", False),
    "robot_map.py": ([], r"office\.yaml \(trinary, resolution 0\.05 m, 10 x 10 cells a tile\): 40 x 30 = 1200 tiles", False),
    "launch_from_python.py": (["--episodes", "8"], r"the same 8 episodes: True", True),
    "plugin_as_node.py": (["--episodes", "6"], r"GreedyPusher keeps the learner contract.*\n6 episodes as nodes", True),
    "replay_into_observer.py": (["--episodes", "5"], r"the observer saw 5 episodes, \d+ states", True),
}
LEARNED = {
    # script: a pattern whose two groups are the decisions per episode at the start and at the end (adrl's
    # learners; gym_q_learning.py's own learner starts optimistic, so its episodes shorten even without reward)
    "launch_from_python.py": r"decisions per episode: the first (\d+), the last (\d+)",
    "plugin_as_node.py": r"decisions (\d+) in the first, (\d+) in the last",
}


def test_every_example_is_tested():
    assert sorted(p.name for p in (ROOT / "examples").glob("*.py")) == sorted(EXAMPLES)


@pytest.mark.parametrize("script", [pytest.param(name, marks=[pytest.mark.ros] if ros else [])
                                    for name, (_, _, ros) in EXAMPLES.items()])
def test_example_runs(script: str, tmp_path: Path, worker_domain: int):
    args, pattern, ros = EXAMPLES[script]
    env = None
    if ros:
        import os

        env = dict(os.environ, ROS_DOMAIN_ID=str(worker_domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    result = subprocess.run([sys.executable, str(ROOT / "examples" / script), *args], cwd=tmp_path, env=env,
                            capture_output=True, text=True, timeout=240)
    assert result.returncode == 0, result.stderr[-2000:]
    assert re.search(pattern, result.stdout), result.stdout
    if script in LEARNED:
        start, end = map(float, re.search(LEARNED[script], result.stdout).groups())  # type: ignore[union-attr]
        assert end < start, f"nothing learned: {start} decisions per episode at the start, {end} at the end"
