"""Faults (issue #15): killed or hung nodes are brought back, and the run ends with the undisturbed numbers.

Each test drives the CLI as a user does and waits for conditions (episodes finished, processes gone),
never for a time: the faults land wherever the run happens to be.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from adrl.logs.reader import read_episodes
from adrl.names import EPISODES_FILE
from adrl.runtime.launcher import compare_counts, episodes_done
from adrl.runtime.run_checkpoints import FOLDER, NodeCheckpoints
from tests.ros.runs import wait_for

pytestmark = pytest.mark.ros

# Pushes fail at p = 0.2 (docs/design.md, "Noisy actions"): a restarted or resumed run equals the undisturbed
# one only if the environment's slip streams are in its checkpoints.

RUN = """
world: {{task: box-pushing, map: box9, max_decisions: 300, slip: 0.2}}
episodes: {episodes}
greedy_every: 20
checkpoint_every: 10
max_restarts: {max_restarts}
step_timeout: 3.0
domain_id: {domain}
record: true
learner: {{alpha: 0.25, gamma: 0.9, epsilon: 0.05, delta: 0.1}}
agents: [{{id: x, learner: jal-ad@0.1}}, {{id: y, learner: jal}}]
"""


def write_run(tmp_path: Path, domain: int, episodes: int, max_restarts: int = 3) -> Path:
    launch_file = tmp_path / "run.yaml"
    launch_file.write_text(RUN.format(episodes=episodes, max_restarts=max_restarts, domain=domain))
    return launch_file


def undisturbed(launch_file: Path, tmp_path: Path) -> bytes:
    """episodes.csv of the same run in-process (equal to an undisturbed distributed run: test_differential)."""
    subprocess.run([sys.executable, "-m", "adrl.cli", "launch", str(launch_file), "--in-process", "--out",
                    str(tmp_path / "undisturbed")], check=True, capture_output=True, timeout=300)
    return (tmp_path / "undisturbed" / EPISODES_FILE).read_bytes()


def start(launch_file: Path, out: Path, *more: str) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "adrl.cli", "launch", *more, *([str(launch_file), "--out", str(out)]
                                                                                   if launch_file else [])],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)


def pid_of(pattern: str) -> int:
    pids = subprocess.run(["pgrep", "-f", pattern], capture_output=True, text=True).stdout.split()
    assert pids, f"no process matches {pattern}"
    return int(pids[0])


def assert_whole(out: Path, expected: bytes, episodes: int) -> None:
    assert (out / EPISODES_FILE).read_bytes() == expected, "the undisturbed run's episodes.csv, byte for byte"
    assert [m.episode for m in read_episodes(out / "run.mcap")] == list(range(episodes)), "each episode logged once"
    assert compare_counts(out) == {}, "everything the environment published is in the recording, once"
    assert not (out / FOLDER).exists(), "a finished run keeps no checkpoints"


def test_a_run_survives_five_kills_and_a_stopped_agent(tmp_path: Path, worker_domain: int):
    """Each fault comes once the run has gone on from the previous one (its restart reported, 15 episodes past
    the checkpoint it went on from): a fault during a restart would be absorbed by it."""
    episodes = 260  # the faults use about 150 (6 x 15 past a checkpoint every 10): room to spare
    launch_file = write_run(tmp_path, worker_domain, episodes, max_restarts=8)
    out = tmp_path / "chaos"
    stdout, stderr = tmp_path / "launcher.out", tmp_path / "launcher.err"
    with open(stdout, "w") as said_to, open(stderr, "w") as err_to:
        proc = subprocess.Popen([sys.executable, "-m", "adrl.cli", "launch", str(launch_file), "--out", str(out)],
                                stdout=said_to, stderr=err_to, text=True, start_new_session=True)
    faults = [(signal.SIGKILL, "env_node", "node 'env' was killed by SIGKILL"),
              (signal.SIGKILL, "oracle_node", "node 'oracle' was killed by SIGKILL"),
              (signal.SIGKILL, "agent_node .*adrl_agent_x", "node 'agent x' was killed by SIGKILL"),
              (signal.SIGKILL, "agent_node .*adrl_agent_y", "node 'agent y' was killed by SIGKILL"),
              (signal.SIGKILL, "env_node", "node 'env' was killed by SIGKILL"),
              (signal.SIGSTOP, "agent_node .*adrl_agent_y", "node 'agent y' ")]

    def restarts() -> list[str]:
        return [line for line in stdout.read_text().splitlines() if line.startswith("adrl: restart ")]

    going_on_from = 0
    for number, (signum, who, _) in enumerate(faults, start=1):
        wait_for(lambda: episodes_done(out) >= going_on_from + 15 or proc.poll() is not None,  # noqa: B023 - now
                 timeout=240,
                 what=f"15 episodes past the checkpoint after {going_on_from}")
        assert proc.poll() is None, stderr.read_text()
        os.kill(pid_of(f"{who}.*{out}"), signum)
        wait_for(lambda: len(restarts()) >= number or proc.poll() is not None, timeout=120,  # noqa: B023 - now
                 what=f"restart {number} ({who}, {signum.name})")
        going_on_from = int(re.search(r"from the checkpoint after (\d+) episodes", restarts()[-1]).group(1))
    assert proc.wait(timeout=600) == 0, stderr.read_text()
    said = stdout.read_text()
    assert len(restarts()) == len(faults), said
    for line, (_, _, fault) in zip(restarts(), faults, strict=False):
        assert fault in line and "every node goes on from the checkpoint after" in line, line
    assert "stopped by a signal" in restarts()[-1] or "left a state unanswered" in restarts()[-1], restarts()[-1]
    assert "after 6 restart(s)" in said and "messages published but not recorded: none" in said, said
    assert_whole(out, undisturbed(launch_file, tmp_path), episodes)


def test_resume_after_the_whole_process_group_was_killed(tmp_path: Path, worker_domain: int):
    """The launcher and its nodes die at once; `adrl launch --resume` goes on from the last common checkpoint,
    and a corrupt newest checkpoint is refused in one line (its MAC fails) for the one before."""
    episodes = 120
    launch_file = write_run(tmp_path, worker_domain, episodes)
    out = tmp_path / "killed"
    proc = start(launch_file, out)
    wait_for(lambda: episodes_done(out) >= 45 or proc.poll() is not None, timeout=240, what="45 finished episodes")
    os.killpg(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=120)
    wait_for(lambda: subprocess.run(["pgrep", "-f", str(out)], capture_output=True).returncode != 0, timeout=120,
             what="every node to notice its launcher is gone")
    env = NodeCheckpoints(out, "env", "", b"")  # its files only: neither hash nor key is needed
    newest = env.boundaries()[0]
    assert newest >= 40
    spoiled = env.path(newest)
    raw = spoiled.read_bytes()
    spoiled.write_bytes(raw[:-10] + bytes(b ^ 1 for b in raw[-10:]))
    resumed = start(None, out, "--resume", str(out))  # type: ignore[arg-type]
    said, err = resumed.communicate(timeout=600)
    assert resumed.returncode == 0, err
    assert (f"checkpoint {spoiled} refused: its MAC does not match: tampered, or written with another run's key; "
            f"corrupt too (its payload does not match its SHA-256); using an older boundary") in said, said
    assert f"the run goes on from the checkpoint after {newest - 10} episodes" in said, said
    assert_whole(out, undisturbed(launch_file, tmp_path), episodes)
    again = start(None, out, "--resume", str(out))  # type: ignore[arg-type]
    said, _ = again.communicate(timeout=120)
    assert again.returncode == 0 and "the run is complete" in said


def test_with_restart_never_a_hung_agent_stops_the_run_cleanly(tmp_path: Path, worker_domain: int):
    launch_file = write_run(tmp_path, worker_domain, 100000)
    launch_file.write_text(launch_file.read_text() + "restart: never\n")
    out = tmp_path / "never"
    proc = start(launch_file, out)
    wait_for(lambda: episodes_done(out) >= 5 or proc.poll() is not None, timeout=240, what="5 finished episodes")
    os.kill(pid_of(f"agent_node .*adrl_agent_x.*{out}"), signal.SIGSTOP)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode != 0
    assert "node 'agent x' was stopped by a signal for" in err or "node 'agent x' on " in err, err
    assert "run.mcap (closed," in err, err


def test_sigterm_checkpoints_where_the_run_stops_and_resume_goes_on_from_there(tmp_path: Path, worker_domain: int):
    """SIGTERM: every node checkpoints where the run stops, and a resume goes on from there; from checkpoints
    another version of adrl wrote only with --allow-other-version (without it the resume stops before any node
    starts; with it the nodes are told, and read those files too)."""
    episodes = 150
    launch_file = write_run(tmp_path, worker_domain, episodes)
    out = tmp_path / "terminated"
    proc = start(launch_file, out)
    wait_for(lambda: episodes_done(out) >= 33 or proc.poll() is not None, timeout=240, what="33 finished episodes")
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    stopped_at = episodes_done(out)
    assert proc.returncode == 130, err
    assert f"the launcher got SIGTERM; every node checkpointed after {stopped_at} episodes" in err, err
    assert "run.mcap (closed," in err, err
    relabel_as_another_adrl(out, stopped_at)
    refused = start(None, out, "--resume", str(out))  # type: ignore[arg-type]
    said, err = refused.communicate(timeout=300)
    assert refused.returncode == 2, err
    assert f"checkpoints/env/{stopped_at:09d}.ckpt refused: written by adrl 0.0.9 (no git commit), this is" in said
    assert (f"the checkpoint after {stopped_at} episodes in {out} was written by another version of adrl (said "
            f"above): `adrl launch --resume {out} --allow-other-version` goes on from it; nothing was started") in err
    assert episodes_done(out) == stopped_at, "nothing ran"
    resumed = start(None, out, "--resume", str(out), "--allow-other-version")  # type: ignore[arg-type]
    said, err = resumed.communicate(timeout=600)
    assert resumed.returncode == 0, err
    assert f"the run goes on from the checkpoint after {stopped_at} episodes" in said, said
    assert_whole(out, undisturbed(launch_file, tmp_path), episodes)


def relabel_as_another_adrl(out: Path, episodes: int) -> None:
    """Every node's checkpoint after ``episodes`` as another version of adrl would have written it (signed again
    with the node's own key: only the code version differs)."""
    from adrl.auth import ENV, agent_party, key_file_name, read_keys
    from adrl.names import KEYS_FOLDER
    from tests.core.spoiled_checkpoints import parts, signed

    for node, party in (("env", ENV), ("agent_x", agent_party("x")), ("agent_y", agent_party("y"))):
        path = NodeCheckpoints(out, node, "", b"").path(episodes)
        header, _, data = parts(path)
        key = read_keys(out / KEYS_FOLDER / key_file_name(party), party).own
        path.write_bytes(signed({**header, "code": {"adrl": "0.0.9", "commit": None}}, data, key))
