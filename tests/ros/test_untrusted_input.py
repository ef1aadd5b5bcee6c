"""Forged and malformed messages on the run's topics are rejected, counted, and change nothing."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from adrl.runtime.launch_config import LaunchConfig
from adrl.runtime.launcher import RunStopped, launch
from tests.conftest import hold_domain
from tests.ros.mallory import ENV_REPORT, GARBAGE_REFUSAL, GREEDY_REFUSAL, OFF_MAP_REFUSAL, STATE_REFUSAL
from tests.ros.runs import distributed_rows, in_process_rows

pytestmark = pytest.mark.ros
FORGERIES = 20
ROOT = Path(__file__).resolve().parents[2]


@dataclass
class ForgedRun:
    config: LaunchConfig
    out: Path
    forged: int
    env_counts: dict[str, int]

    def agent_log(self, agent: str) -> str:
        return (self.out / "logs" / f"agent_{agent}.log").read_text()


@pytest.fixture(scope="module")
def forged_run(tmp_path_factory) -> ForgedRun:
    """A run that goes on until mallory (tests/ros/mallory.py, a process of its own) has forged and every
    refusal is seen; then mallory stops it, and its finished episodes can be compared in-process."""
    tmp_path = tmp_path_factory.mktemp("forged")
    domain, lock = hold_domain()
    base = LaunchConfig.load(ROOT / "launch" / "box_pushing.yaml")
    config = dataclasses.replace(base, domain_id=domain, record=False, episodes=10**6, seed=11)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONPATH=str(ROOT))
    mallory = subprocess.Popen([sys.executable, "-m", "tests.ros.mallory", str(tmp_path), str(FORGERIES)],
                               cwd=ROOT, env=env, stdout=subprocess.PIPE, text=True)
    try:
        with pytest.raises(RunStopped):
            launch(config, tmp_path, env_overrides={"extra_subscribers": 1})  # wait for mallory to listen
        said, _ = mallory.communicate(timeout=60)
    finally:
        mallory.kill()
        lock.close()
    outcome = json.loads(said.splitlines()[-1])
    assert outcome["refused"], outcome
    return ForgedRun(config, tmp_path, outcome["forged"], outcome["reports"][ENV_REPORT])


def test_each_kind_of_forged_answer_is_refused_under_its_reason(forged_run: ForgedRun):
    # mallory is unknown; its answers under x's and y's ids carry no tag or a made-up one (it has no key:
    # the end-of-episode discoveries, the every-step and the next-step answers); the garbage is malformed
    kinds = ("unknown_agent", "missing_tag", "bad_tag", "malformed")
    assert {k: forged_run.env_counts.get(k, 0) >= 1 for k in kinds} == dict.fromkeys(kinds, True)
    assert "rejected (bad_tag): an answer under agent id 'x'" in (forged_run.out / "logs" / "env.log").read_text()
    assert "rejected (unknown_agent): agent id 'mallory' is not one of ['x', 'y']" in \
        (forged_run.out / "logs" / "env.log").read_text()


def test_refusals_never_outnumber_the_forgeries(forged_run: ForgedRun):
    # only mallory sends an unknown id (once a round), and only mallory sends malformed answers: its
    # garbage, and x's push when the step it forges for ends an episode (an answer there carries no action); a refusal
    # is counted once, and nothing real is refused under these reasons
    counts = forged_run.env_counts
    assert counts["unknown_agent"] <= FORGERIES and counts["malformed"] <= 2 * FORGERIES, counts


def test_the_agents_refuse_forged_and_malformed_states(forged_run: ForgedRun):
    for agent in ("x", "y"):
        log = forged_run.agent_log(agent)
        assert STATE_REFUSAL.search(log) and GARBAGE_REFUSAL.search(log) and OFF_MAP_REFUSAL.search(log)
        assert GREEDY_REFUSAL.search(log), "a forged greedy state mid-episode is refused"


def test_the_run_goes_on_unchanged(forged_run: ForgedRun):
    rows = distributed_rows(forged_run.out)
    assert len(rows) >= 5 and rows == in_process_rows(forged_run.config, len(rows))


