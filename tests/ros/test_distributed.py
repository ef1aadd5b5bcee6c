"""The distributed runtime: nodes as processes add transport and nothing else."""

from __future__ import annotations

import csv
import dataclasses
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from adrl.experiments.config import Loggers
from adrl.experiments.tensorboard import run_folder
from adrl.names import EPISODES_FILE
from adrl.runtime.launch_config import AgentSpec, WorldSpec
from adrl.runtime.launcher import NodeDied, episodes_done, launch
from adrl.runtime.report import read_episode_table
from tests.core.test_trackers import config_in, events_of, expected_events
from tests.ros.runs import distributed_rows, in_process_rows, kill_9_once_running, wait_for

pytestmark = pytest.mark.ros


def test_box_pushing_matches_in_process(launch_config, tmp_path: Path):
    config = launch_config(episodes=25, seed=3)
    launch(config, tmp_path)
    assert distributed_rows(tmp_path) == in_process_rows(config)
    log = (tmp_path / "logs" / "env.log").read_text()
    assert "episode 1/25 path_length=" in log and "episode 25/25 path_length=" in log, "progress: first and last"


def test_the_run_end_is_told_once_and_the_oracle_leaves_on_it(launch_config, tmp_path: Path, ros_env, monkeypatch):
    """/adrl/run_end carries the last episode's summary, once and latched: the oracle leaves on it (the
    launcher waits for it to), and a reader of it hears nothing of the episodes before."""
    import threading

    import rclpy
    from adrl_ros.executors import make_executor

    from adrl.names import RUN_END_TOPIC
    from adrl_interfaces.msg import EpisodeSummary
    from adrl_ros import qos

    for key in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE"):
        monkeypatch.setenv(key, ros_env[key])
    config = launch_config(episodes=6, seed=2)
    rclpy.init()
    node = rclpy.create_node("run_end_listener")
    ends: list[tuple[int, int]] = []
    node.create_subscription(EpisodeSummary, RUN_END_TOPIC, lambda m: ends.append((m.episode, m.steps)), qos.LATCHED)
    executor = make_executor()
    executor.add_node(node)
    stop = threading.Event()
    spinner = threading.Thread(target=lambda: [executor.spin_once(0.05) for _ in iter(stop.is_set, True)])
    spinner.start()
    try:
        launch(config, tmp_path)
        wait_for(lambda: ends, 10, "the run's end")  # acknowledged before the environment left: it is here
    finally:
        stop.set()
        spinner.join()
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown()
    assert ends == [(5, read_episode_table(tmp_path / EPISODES_FILE)[-1].steps)]
    assert "the environment finished episode 6 of 6: the run is over" in (tmp_path / "logs" / "oracle.log").read_text()


def test_navigation_with_slips_matches_in_process_and_records_where_each_move_aimed(launch_config, tmp_path: Path):
    """Navigation over ROS equals its in-process run, with slips: the environment node draws them from its own
    stream, as the in-process run does; the agent learns under both noise options; the recorded transitions
    carry the intended and the reached corner. (It stands for the noiseless navigation run too: the nodes take
    the same path but for the slip draws, and a noiseless environment node is the box-pushing tests'.)"""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from adrl.names import JOINT_ACTION_TOPIC

    config = launch_config(
        world=WorldSpec(task="navigation", map="g1", max_decisions=400, slip=0.2, slip_model="stall"), episodes=12,
        seed=5, greedy_every=4, greedy_rollouts=3, agents=(AgentSpec("walker", "sarsa-ad@0"),),
    )
    config = dataclasses.replace(config, record=True, loggers=Loggers(tensorboard=str(tmp_path / "board")))
    config = dataclasses.replace(config, learner=dataclasses.replace(
        config.learner, alpha=0.125, epsilon=0.15, window_states="intended", success_weighted=True))
    launch(config, tmp_path)
    assert distributed_rows(tmp_path) == in_process_rows(config)
    with open(tmp_path / EPISODES_FILE, newline="") as table:  # the environment's TensorBoard events: episodes.csv's
        scalars, text = events_of(run_folder(tmp_path / "board", "g1", "sarsa-ad@0", 0))
        assert scalars == expected_events(list(csv.DictReader(table)))
    assert config_in(text)["launch"]["world"]["slip"] == 0.2
    with open(tmp_path / "run.mcap", "rb") as handle:
        moves = [(tuple(m.state), tuple(m.intended_state), tuple(m.next_state)) for _, _, _, m in
                 make_reader(handle, decoder_factories=[DecoderFactory()]).iter_decoded_messages([JOINT_ACTION_TOPIC])]
    slipped = [m for m in moves if m[1] != m[2]]
    assert moves and slipped, "some moves stalled short of where they aimed"
    assert all(reached != aimed for _, aimed, reached in slipped)


def test_launcher_reports_which_node_died(launch_config, tmp_path: Path):
    """With restart: never (the default restarts it: tests/ros/test_faults.py)."""
    config = launch_config(episodes=100000, restart="never")
    killer, killed = kill_9_once_running(f"agent_node .*adrl_agent_y.*{tmp_path}", tmp_path, episodes=3)
    with pytest.raises(NodeDied, match=r"node 'agent y' died \(exit code -9\)") as info:
        launch(config, tmp_path)
    killer.join()
    assert "at_ns" in killed
    assert info.value.node == "agent y"
    leftover = subprocess.run(["pgrep", "-f", str(tmp_path)], capture_output=True, text=True).stdout.split()
    assert leftover == [], "the launcher stops every other node"


CRASHES_LATER = """
import os


class Learner:
    \"\"\"Acts well at the start (the preflight lets it in), then its process dies in the middle of a step.\"\"\"

    def __init__(self, task, agent, config, cost, rng):
        self.calls = 0

    def act(self, obs):
        self.calls += 1
        if self.calls > 3:
            os._exit(3)
        return (0,)

    def learn(self, joint):
        return []

    def finish(self, obs):
        return []

    def greedy_component(self, state):
        return (0,)
"""


def test_cli_launch_exits_non_zero_naming_the_node(tmp_path: Path, worker_domain: int):
    (tmp_path / "crashing.py").write_text(CRASHES_LATER)
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"""
world: {{task: box-pushing, map: box9}}
episodes: 3
domain_id: {worker_domain}
record: false
max_restarts: 1
agents:
  - {{id: x, learner: jal-ad}}
  - {{id: y, learner: "crashing:Learner"}}
""")
    result = subprocess.run([sys.executable, "-m", "adrl.cli", "launch", str(bad), "--out", str(tmp_path / "o")],
                            capture_output=True, text=True, timeout=180)
    assert result.returncode != 0
    assert "restart 1: node 'agent y' exited with code 3" in result.stdout, result.stdout
    assert "node 'agent y' died (exit code 3)" in result.stderr and "after 1 restart(s)" in result.stderr, result.stderr


def test_unknown_and_duplicate_agent_ids_are_refused(launch_config, tmp_path: Path):
    """Intruders are answered while the run is held: it cannot start before the configured team is in."""
    from adrl.runtime.node_commands import node_commands, node_environment
    from adrl.runtime.node_process import NodeProcess, write_params

    config = launch_config(episodes=3)
    nodes = {n.name: n for n in node_commands(config, tmp_path)}
    bin_dir = Path(sys.executable).parent
    for name, agent_id in (("intruder", "z"), ("twin", "x")):
        params = write_params(tmp_path / f"{name}.yaml", {"agent_id": agent_id, "register_timeout": 60.0})
        nodes[name] = NodeProcess(name, [str(bin_dir / "agent_node"), "--ros-args", "-r",
                                         f"adrl_agent:__node:=adrl_{name}", "--params-file", str(params)],
                                  tmp_path / f"{name}.log")
    env = node_environment(config.domain_id, [])
    env_log = tmp_path / "logs" / "env.log"
    try:
        for name in ("oracle", "env", "agent x"):
            nodes[name].start(env)
        wait_for(lambda: "agent 'x' (jal-ad@0.1) registered" in env_log.read_text(), 60, "agent x to register")
        nodes["intruder"].start(env)
        nodes["twin"].start(env)
        wait_for(lambda: nodes["intruder"].poll() is not None and nodes["twin"].poll() is not None, 60,
                 "both intruders to be answered")
        assert env_log.read_text().count("rejected (registration)") == 2
        assert nodes["intruder"].poll() == 2 and nodes["twin"].poll() == 2, "a refused agent exits with a usage error"
        assert "registration refused: agent id 'z' is not configured; configured ids are ['x', 'y']" in \
            nodes["intruder"].log_path.read_text()
        assert "registration refused: agent id 'x' is already registered (duplicate agent)" in \
            nodes["twin"].log_path.read_text()
        assert distributed_rows(tmp_path) == [], "the run is held until the configured team is in"
        nodes["agent y"].start(env)
        wait_for(lambda: nodes["env"].poll() is not None, 120, "the run to finish")
        assert nodes["env"].poll() == 0
    finally:
        for node in nodes.values():
            node.stop()
    assert distributed_rows(tmp_path) == in_process_rows(config)


REGISTRAR = """
import sys
import rclpy
from adrl_interfaces.srv import Register
from adrl_ros.service_calls import call_patiently
rclpy.init()
node = rclpy.create_node("registrar")
client = node.create_client(Register, "/adrl/register")
assert client.wait_for_service(timeout_sec=60.0)
def ask(request):
    response, _ = call_patiently(client, request, 60.0, None,
                                 lambda f, t: rclpy.spin_until_future_complete(node, f, timeout_sec=t) or f.done())
    return response
for session in sys.argv[1:]:
    request = Register.Request(agent_id="x", learner="jal", session=session)
    response = ask(request)
    if len(response.nonce):  # a run with keys: it answered the nonce; register with it, but with no tag
        request.nonce = response.nonce
        response = ask(request)
    print(session, response.accepted, response.index, response.message, flush=True)
"""


def test_a_repeated_registration_is_answered_again(launch_config, tmp_path: Path, ros_env):
    """An agent whose registration answer was lost asks again under its session token and is let in
    again (same index); another process under the same id is still a duplicate."""
    from adrl.runtime.node_commands import node_commands

    nodes = {n.name: n for n in node_commands(launch_config(episodes=2), tmp_path)}
    try:
        nodes["env"].start(ros_env)
        answers = subprocess.run([sys.executable, "-c", REGISTRAR, "first", "first", "other"], env=ros_env,
                                 capture_output=True, text=True, timeout=180)
    finally:
        nodes["env"].stop()
    assert answers.returncode == 0, answers.stderr
    lines = answers.stdout.splitlines()
    assert [line.split()[:3] for line in lines] == [["first", "True", "0"], ["first", "True", "0"],
                                                     ["other", "False", "0"]]
    assert "is already registered (duplicate agent)" in lines[2]
    assert (tmp_path / "logs" / "env.log").read_text().count("agent 'x' (jal) registered") == 1


def test_with_keys_an_untagged_registration_is_refused(launch_config, tmp_path: Path, ros_env):
    """A process that knows a valid agent id and the run's nonce (anyone can ask for it) but not the agent's
    key cannot join (adrl/auth/tags.py)."""
    from adrl.auth import make_keys
    from adrl.runtime.node_commands import node_commands

    config = launch_config(episodes=2)
    keys = make_keys(tmp_path / "keys", config.agent_ids)
    nodes = {n.name: n for n in node_commands(config, tmp_path, keys=keys)}
    try:
        nodes["env"].start(ros_env)
        answers = subprocess.run([sys.executable, "-c", REGISTRAR, "intruder"], env=ros_env,
                                 capture_output=True, text=True, timeout=180)
    finally:
        nodes["env"].stop()
    assert answers.returncode == 0, answers.stderr
    assert answers.stdout.split()[:2] == ["intruder", "False"]
    assert "registration of 'x' refused (missing_tag)" in answers.stdout
    assert "rejected (missing_tag)" in (tmp_path / "logs" / "env.log").read_text()


def test_an_agent_started_with_another_agents_key_file_is_refused_naming_both(launch_config, tmp_path: Path,
                                                                             ros_env):
    from adrl.auth import make_keys
    from adrl.runtime.node_commands import node_commands

    config = launch_config(episodes=2)
    keys = make_keys(tmp_path / "keys", config.agent_ids)
    nodes = {n.name: n for n in node_commands(config, tmp_path, keys={**keys, "agent:x": keys["agent:y"]})}
    nodes["agent x"].start(ros_env)
    wait_for(lambda: nodes["agent x"].poll() is not None, 60, "agent x to stop")
    assert nodes["agent x"].poll() == 2
    log = nodes["agent x"].log_path.read_text()
    assert f"the key file {keys['agent:y'].resolve()} is agent:y's, not agent:x's: each node takes its own party's " \
           f"file (agent-x.key)" in log and "Traceback" not in log


VIEWER = """
import rclpy
from adrl_interfaces.msg import StepState
from adrl_ros import qos
rclpy.init()
node = rclpy.create_node("slow_viewer")
node.create_subscription(StepState, "/adrl/state", lambda msg: None, qos.STEP)
rclpy.spin(node)
"""


def test_a_stalled_reader_slows_the_run_down_instead_of_ending_it(launch_config, tmp_path: Path, ros_env):
    """A viewer frozen with SIGSTOP stops acknowledging; once it is 1000 states behind, the environment
    waits for it (the topics are keep-all) and the run goes on, unchanged, when the viewer resumes."""
    import threading

    config = launch_config(episodes=400, seed=8)
    viewer = subprocess.Popen([sys.executable, "-c", VIEWER], env=ros_env)
    env_log = tmp_path / "logs" / "env.log"
    outcome: dict[str, object] = {}

    def freeze_then_thaw() -> None:
        wait_for(lambda: episodes_done(tmp_path) >= 3, 120, "three finished episodes")
        viewer.send_signal(signal.SIGSTOP)
        wait_for(lambda: "a reader is too far behind" in env_log.read_text(), 120, "the environment to wait")
        outcome["held_at"] = episodes_done(tmp_path)
        time.sleep(0.5)  # the run stays held while the viewer is frozen (checked below)
        outcome["still_at"] = episodes_done(tmp_path)
        viewer.send_signal(signal.SIGCONT)

    thread = threading.Thread(target=freeze_then_thaw, daemon=True)
    thread.start()
    try:
        launch(config, tmp_path, env_overrides={"extra_subscribers": 1})  # wait for the viewer to listen
    finally:
        viewer.send_signal(signal.SIGCONT)
        viewer.kill()
        viewer.wait()
    thread.join(5)
    assert outcome["held_at"] == outcome["still_at"] < config.episodes, outcome
    assert "caught up" in env_log.read_text()
    assert distributed_rows(tmp_path) == in_process_rows(config)
