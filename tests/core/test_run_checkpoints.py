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

NODES = {"env": b"e" * 32, "agent_x": b"x" * 32, "agent_y": b"y" * 32}
"""Each node and its own key."""
HASH = "0123456789abcdef"


def stores(tmp_path: Path, boundaries: dict[str, list[int]]) -> dict[str, NodeCheckpoints]:
    made = {}
    for node in NODES:
        made[node] = NodeCheckpoints(tmp_path, node, HASH, NODES[node])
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
    spoil(made["agent_x"].path(30), how, NODES["agent_x"])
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


# --- the launcher's side: each node's own key, another code version, the nodes' parameters ---------------------


def launched_run(tmp_path: Path, monkeypatch, old_code_at: tuple[int, ...] = ()):
    """A launch's run folder with its key files and every node's checkpoints at 10, 20 and 30 episodes, those
    at ``old_code_at`` written by another version of adrl."""
    from adrl import checkpoint_files
    from adrl.auth import make_keys
    from adrl.runtime.launch_config import LaunchConfig
    from adrl.runtime.supervision import checkpoint_keys, launch_hash

    config = LaunchConfig()
    key_files = make_keys(tmp_path / "keys", config.agent_ids)
    keys = checkpoint_keys(config, key_files)
    assert sorted(keys) == ["agent_x", "agent_y", "env"] and len(set(keys.values())) == 3, "each node its own key"
    for node, key in keys.items():
        for episodes in (10, 20, 30):
            with monkeypatch.context() as code:
                if episodes in old_code_at:
                    code.setattr(checkpoint_files, "code_version", lambda: {"adrl": "0.0.9", "commit": None})
                NodeCheckpoints(tmp_path, node, launch_hash(config), key).save(episodes, episodes)
    return config, key_files


def test_the_launcher_verifies_each_nodes_checkpoints_with_that_nodes_own_key(tmp_path: Path, monkeypatch, capsys):
    from adrl.runtime.launcher import _boundary

    config, key_files = launched_run(tmp_path, monkeypatch)
    assert _boundary(config, tmp_path, key_files, False, "the run goes on") == 30
    env = NodeCheckpoints(tmp_path, "env", "", b"")
    env.path(20).write_bytes(NodeCheckpoints(tmp_path, "agent_x", "", b"").path(20).read_bytes())
    env.path(30).write_bytes(env.path(30).read_bytes().replace(b'"node": "env"', b'"node": "env" '))
    capsys.readouterr()
    assert _boundary(config, tmp_path, key_files, False, "the run goes on") == 10
    bad_mac = "its MAC does not match: tampered, or written with another run's key; using an older boundary"
    assert capsys.readouterr().out.splitlines() == [f"adrl: checkpoint {env.path(30)} refused: {bad_mac}",
                                                    f"adrl: checkpoint {env.path(20)} refused: {bad_mac}",
                                                    "adrl: the run goes on from the checkpoint after 10 episodes"]


def test_a_resume_stops_before_anything_starts_at_checkpoints_of_another_code_version_unless_allowed(
        tmp_path: Path, monkeypatch, capsys):
    from adrl.errors import AdrlError
    from adrl.runtime.launcher import _boundary

    config, key_files = launched_run(tmp_path, monkeypatch, old_code_at=(20, 30))
    with pytest.raises(AdrlError, match=rf"^the checkpoint after 30 episodes in {tmp_path} was written by another "
                                        rf"version of adrl \(said above\): `adrl launch --resume {tmp_path} "
                                        r"--allow-other-version` goes on from it; nothing was started$"):
        _boundary(config, tmp_path, key_files, False, "the run goes on")
    said = capsys.readouterr().out.splitlines()
    assert len(said) == 6 and all("refused: written by adrl 0.0.9 (no git commit), this is adrl" in s for s in said)
    assert _boundary(config, tmp_path, key_files, True, "the run goes on") == 30
    assert all(NodeCheckpoints(tmp_path, "env", "", b"").path(e).exists() for e in (10, 20, 30)), "nothing removed"


def test_the_nodes_are_told_whether_another_code_versions_checkpoint_will_do():
    from adrl.errors import ConfigError
    from adrl.runtime.launch_config import LaunchConfig
    from adrl.runtime.node_commands import RunFolder, agent_config, env_config, launch_params

    config = LaunchConfig()
    keys = {"env": Path("/r/keys/env.key"), "agent:x": Path("/r/keys/agent-x.key")}
    for allowed in (False, True):
        folder = RunFolder(Path("/r"), keys, resume_from=20, allow_other_version=allowed)
        env, agent = env_config(config, folder), agent_config(config, config.agents[0], folder)
        assert env.allow_other_version is agent.allow_other_version is allowed
        assert launch_params(env)["allow_other_version"] is allowed, "stated in the params file"
    assert env_config(config, None).allow_other_version is False, "a node started by hand"
    folder = RunFolder(Path("/r"), keys)
    env, agent = env_config(config, folder), agent_config(config, config.agents[0], folder)
    for node in (env, agent):
        with pytest.raises(ConfigError, match=r"^checkpoint_dir='/r' needs key_file \(the node's checkpoints carry a "
                                              r"MAC with its own key\); accepted are both, as a launch gives them, or "
                                              r"neither$"):
            type(node)(**{**node.__dict__, "key_file": ""})
    assert type(env)(**{**env.__dict__, "key_file": "", "checkpoint_dir": ""}).checkpoint_dir == ""
