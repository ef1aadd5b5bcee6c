"""Forged and malformed messages on the run's topics are rejected, counted, and change nothing."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import threading
from dataclasses import dataclass
from pathlib import Path

import pytest

from adrl.auth import make_keys
from adrl.names import KEYS_FOLDER
from adrl.runtime.launch_config import LaunchConfig
from adrl.runtime.launcher import RunStopped, launch
from tests.conftest import hold_domain
from tests.ros.mallory import AGENT_REASONS, AGENT_REPORTS, ENV_REASONS, ENV_REPORT
from tests.ros.runs import distributed_rows, in_process_rows

pytestmark = pytest.mark.ros
FORGERIES = 20
ROOT = Path(__file__).resolve().parents[2]


@dataclass
class ForgedRun:
    config: LaunchConfig
    out: Path
    forged: int
    reports: dict[str, dict[str, int]]
    registrations: dict[str, str]

    @property
    def env_counts(self) -> dict[str, int]:
        return self.reports[ENV_REPORT]

    def agent_counts(self, agent: str) -> dict[str, int]:
        return self.reports[AGENT_REPORTS[agent]]

    def log(self, node: str) -> str:
        return (self.out / "logs" / f"{node}.log").read_text()


def earlier_run(config: LaunchConfig, keys: dict[str, Path], out: Path, env: dict[str, str]) -> Path:
    """An environment alone, with the run's key files: agent x joins it as it would (tests/ros/earlier_run.py)
    and keeps what it sent, for mallory to replay into the next run with the same keys."""
    from adrl.runtime.node_commands import node_commands

    nodes = {n.name: n for n in node_commands(config, out, keys=keys)}
    recorded = out / "earlier.json"
    try:
        nodes["env"].start(env)
        subprocess.run([sys.executable, "-m", "tests.ros.earlier_run", str(keys["agent:x"]), str(recorded)],
                       cwd=ROOT, env=env, check=True, timeout=120)
    finally:
        nodes["env"].stop()
    return recorded


@pytest.fixture(scope="module")
def forged_run(tmp_path_factory) -> ForgedRun:
    """A run that goes on until mallory (tests/ros/mallory.py, a process of its own, holding agent y's key file
    and what x sent in an earlier run with the same keys) has forged and every refusal is seen; then mallory
    stops it, and its finished episodes can be compared in-process."""
    tmp_path = tmp_path_factory.mktemp("forged")
    domain, lock = hold_domain()
    base = LaunchConfig.load(ROOT / "launch" / "box_pushing.yaml")
    config = dataclasses.replace(base, domain_id=domain, record=False, episodes=10**6, seed=11)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONPATH=str(ROOT))
    keys = make_keys(tmp_path / "run" / KEYS_FOLDER, config.agent_ids)  # the run folder's own: the launch uses them
    try:
        recorded = earlier_run(config, keys, tmp_path / "earlier", env)
        mallory = subprocess.Popen([sys.executable, "-m", "tests.ros.mallory", str(tmp_path / "run"), str(FORGERIES),
                                    str(keys["agent:y"]), str(recorded)], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                                   text=True)
        # the run has no end of its own: mallory stops it, and so does her exit, whatever its cause
        threading.Thread(target=lambda: mallory.wait() is not None and subprocess.run(
            ["pkill", "-INT", "-f", f"env_node .*{tmp_path / 'run'}"]), daemon=True).start()
        try:
            with pytest.raises(RunStopped):
                launch(config, tmp_path / "run", env_overrides={"extra_subscribers": 1})  # wait for mallory to listen
            said, _ = mallory.communicate(timeout=60)
        finally:
            mallory.kill()
    finally:
        lock.close()
    outcome = json.loads(said.splitlines()[-1])
    assert outcome["refused"], outcome
    return ForgedRun(config, tmp_path / "run", outcome["forged"], outcome["reports"], outcome["registrations"])


def test_an_agent_holding_its_own_key_cannot_answer_or_register_as_another(forged_run: ForgedRun):
    """Answers under x's id tagged with every key y's file yields, untagged or made up, are refused; so is a
    registration as x with y's key, and the run goes on (test_the_run_goes_on_unchanged)."""
    counts = forged_run.env_counts
    assert {k: counts.get(k, 0) >= 1 for k in ENV_REASONS} == dict.fromkeys(ENV_REASONS, True), counts
    env_log = forged_run.log("env")
    assert "rejected (bad_tag): an answer under agent id 'x'" in env_log
    assert "rejected (missing_tag): an answer under agent id 'x'" in env_log
    assert "rejected (unknown_agent): agent id 'mallory' is not one of ['x', 'y']" in env_log
    assert forged_run.registrations["as x with y's key"] == (
        "registration of 'x' refused (bad_tag): it must carry this run's nonce and the tag of the key agent 'x' "
        "shares with the environment")


def test_what_x_sent_in_an_earlier_run_with_the_same_keys_is_refused_and_x_still_joins(forged_run: ForgedRun):
    assert forged_run.registrations["x's, recorded earlier"] == (
        "registration of 'x' refused (stale_nonce): it must carry this run's nonce and the tag of the key agent "
        "'x' shares with the environment")
    assert forged_run.env_counts["stale_nonce"] == 1
    assert "agent 'x' (jal-ad@0.1) registered" in forged_run.log("env"), "the real x was not locked out"


def test_refusals_never_outnumber_the_forgeries(forged_run: ForgedRun):
    # only mallory sends an unknown id (once a round), and only mallory sends malformed answers (her garbage);
    # a refusal is counted once, and nothing real is refused under these reasons
    counts = forged_run.env_counts
    assert counts["unknown_agent"] <= FORGERIES and counts["malformed"] <= FORGERIES, counts


def test_the_agents_refuse_and_count_forged_states_and_cost_answers(forged_run: ForgedRun):
    """States for the very step each agent expects next, raced in before the real one with a false reward,
    joint action and discoveries, and cost answers from a cost service of mallory's: counted per reason on
    /diagnostics, and the real ones are taken (the run goes on unchanged)."""
    for agent in ("x", "y"):
        counts = forged_run.agent_counts(agent)
        assert {k: counts.get(k, 0) >= 1 for k in AGENT_REASONS} == dict.fromkeys(AGENT_REASONS, True), counts
        assert set(counts) <= set(AGENT_REASONS), f"agent {agent} refused nothing else: {counts}"
        assert "rejected (state_bad_tag): a StepState without the environment's tag" in forged_run.log(f"agent_{agent}")


def test_the_run_goes_on_unchanged(forged_run: ForgedRun):
    rows = distributed_rows(forged_run.out)
    assert len(rows) >= 5 and rows == in_process_rows(forged_run.config, len(rows))
