"""A stop never loses the log: whatever ends a recorded run, the files are closed and no process is left.

Each case starts a long recorded run with the CLI (the launcher's own process),
waits until episodes are being recorded, stops it one way, and checks what a
user finds afterwards: a recording that `adrl info` and rosbags read without
repair, a summary of exactly the finished episodes, no stray node, and no
traceback in any node's log.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from adrl_ros.startup import TEARDOWN_LIMIT

from adrl.logs.reader import read_episodes, read_info
from adrl.runtime.launcher import compare_counts
from adrl.runtime.report import read_episode_table as read_table
from tests.ros.runs import wait_for

pytestmark = pytest.mark.ros


def _leftover(out: Path) -> list[str]:
    return subprocess.run(["pgrep", "-f", str(out)], capture_output=True, text=True).stdout.split()


def _pid_of(pattern: str) -> int:
    pids = subprocess.run(["pgrep", "-f", pattern], capture_output=True, text=True).stdout.split()
    assert pids, f"no process matches {pattern}"
    return int(pids[0])


def _start_long_recorded_run(tmp_path: Path, domain: int) -> tuple[subprocess.Popen[str], Path]:
    launch_file = tmp_path / "long.yaml"
    launch_file.write_text(f"""
world: {{task: box-pushing, map: box9}}
episodes: 1000000
domain_id: {domain}
record: true
restart: never
agents: [{{id: x, learner: jal-ad@0.1}}, {{id: y, learner: jal}}]
""")
    out = tmp_path / "o"
    proc = subprocess.Popen([sys.executable, "-m", "adrl.cli", "launch", str(launch_file), "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for(lambda: len(read_table(out / "episodes.csv")) >= 3 if (out / "episodes.csv").exists() else False,
             timeout=120, what="three recorded episodes")
    return proc, out


def _assert_closed_and_summarised(out: Path) -> None:
    from rosbags.rosbag2 import Reader

    info = read_info(out / "run.mcap")  # raises on a file without footer
    with Reader(out / "run.mcap") as reader:
        assert reader.message_count == info.message_count
    finished = read_table(out / "episodes.csv")
    assert len(finished) >= 3
    assert read_episodes(out / "run.mcap") == finished, "the recording holds exactly the finished episodes"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["episodes"] == len(finished) and summary["ended"] != "completed"
    assert compare_counts(out) == {}, "everything the environment published is in the recording"
    for log in (out / "logs").glob("*.log"):
        assert "Traceback" not in log.read_text(), f"{log.name} holds a traceback"


def _signal_launcher(proc: subprocess.Popen[str], out: Path, signum: int) -> None:
    proc.send_signal(signum)


def _sigint_env(proc: subprocess.Popen[str], out: Path, signum: int) -> None:
    subprocess.run(["kill", "-INT", str(_pid_of(f"env_node .*{out}"))], check=True)


def _sigkill_agent(proc: subprocess.Popen[str], out: Path, signum: int) -> None:
    subprocess.run(["kill", "-9", str(_pid_of(f"agent_node .*adrl_agent_y.*{out}"))], check=True)


@pytest.mark.parametrize("stop, signum, exit_code, said", [
    (_signal_launcher, signal.SIGINT, 130, "the launcher got SIGINT"),
    (_signal_launcher, signal.SIGTERM, 130, "the launcher got SIGTERM"),
    (_sigint_env, None, 130, "the environment node was stopped by a signal"),
    (_sigkill_agent, None, 2, "node 'agent y' died (exit code -9)"),
], ids=["sigint-launcher", "sigterm-launcher", "sigint-env", "sigkill-agent"])
def test_a_stopped_run_keeps_a_closed_recording(tmp_path: Path, worker_domain: int, stop, signum, exit_code, said):
    proc, out = _start_long_recorded_run(tmp_path, worker_domain)
    stop(proc, out, signum)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == exit_code, err
    assert said in err, err
    assert "kept: episodes.csv" in err and "run.mcap (closed," in err, err
    assert _leftover(out) == [], "every node is stopped"
    _assert_closed_and_summarised(out)


def test_nodes_never_outlive_a_killed_launcher(tmp_path: Path, worker_domain: int):
    proc, out = _start_long_recorded_run(tmp_path, worker_domain)
    proc.kill()
    proc.communicate(timeout=120)
    wait_for(lambda: _leftover(out) == [], timeout=300, what="every node to notice its launcher is gone")  # a hang
    _assert_closed_and_summarised(out)
    assert "launcher" in json.loads((out / "summary.json").read_text())["ended"]


TEARDOWN_HANGS = """
import time, rclpy
from adrl_ros.startup import run_node
run_node("probe", lambda stop: rclpy.create_node("teardown_probe"), lambda node, stop: 3,
         close=lambda node: time.sleep(3600))
"""


def test_a_node_whose_teardown_hangs_still_exits_with_its_status(worker_domain: int):
    """rclpy's destroy_node was seen to spin forever at a node's exit (an agent whose launcher was killed):
    once its work is done a node leaves within TEARDOWN_LIMIT whatever its teardown does, with the
    work's exit status, and says so."""
    env = {**os.environ, "ROS_DOMAIN_ID": str(worker_domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    probe = subprocess.run([sys.executable, "-c", TEARDOWN_HANGS], capture_output=True, text=True, timeout=120, env=env)
    assert probe.returncode == 3, probe.stdout + probe.stderr
    assert f"probe: teardown did not finish within {TEARDOWN_LIMIT} s; exiting" in probe.stdout


TEARDOWN_HOLDS_THE_GIL = """
import ctypes, rclpy
from adrl_ros.startup import run_node
run_node("probe", lambda stop: rclpy.create_node("teardown_probe"), lambda node, stop: 3,
         close=lambda node: ctypes.PyDLL(None).sleep(3600))  # C code that keeps the GIL, as destroy_node did
"""


def test_a_node_whose_teardown_holds_the_gil_still_ends_and_the_launcher_takes_its_status(tmp_path: Path,
                                                                                          worker_domain: int):
    """An environment spun inside destroy_node for ten minutes after a completed run, holding the GIL: no
    Python thread ran, so the TEARDOWN_LIMIT timer never fired and the run never ended. faulthandler's
    watchdog now ends such a process (status 1, every thread's stack in its log), and the launcher's view of
    the node gives the status the work ended with, said in the log before tearing down."""
    from adrl.runtime.node_process import NodeProcess

    env = {**os.environ, "ROS_DOMAIN_ID": str(worker_domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    node = NodeProcess("probe", [sys.executable, "-c", TEARDOWN_HOLDS_THE_GIL], tmp_path / "probe.log")
    node.start(env)
    try:
        wait_for(lambda: node.process is not None and node.process.poll() is not None, timeout=120,
                 what="the probe to leave its GIL-holding teardown")
        log = node.log_path.read_text()
        assert node.process.returncode == 1 and "Timeout (" in log, log[-2000:]
        assert node.poll() == 3
        assert "adrl-teardown" not in node.tail()
    finally:
        node.stop()


WAIT_HANGS = """
import time
from adrl_ros.startup import leave_after
with leave_after(0.5, "probe", 3, "the wait for readers' acknowledgements"):
    time.sleep(3600)
"""


def test_a_node_whose_wait_for_acknowledgements_hangs_still_exits_with_its_status():
    """The environment waits for its readers' acknowledgements after closing its outputs; a wait seen to spin in
    rmw for minutes under load must not keep the run's end from coming: the node leaves with its status."""
    probe = subprocess.run([sys.executable, "-c", WAIT_HANGS], capture_output=True, text=True, timeout=120)
    assert probe.returncode == 3, probe.stdout + probe.stderr
    assert "probe: the wait for readers' acknowledgements did not finish within 0.5 s; exiting" in probe.stdout

