"""Recording runs to MCAP: other tools read every message; nothing is lost; crashes are survivable."""

from __future__ import annotations

import dataclasses
import json
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from adrl.cli import main
from adrl.errors import LogError
from adrl.logs.reader import read_episodes, read_info, repair
from adrl.logs.rerun import rerun
from adrl.runtime.launcher import NodeDied, launch
from tests.conftest import hold_domain
from tests.ros.runs import distributed_rows, kill_9_once_running

pytestmark = pytest.mark.ros


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> Path:
    from adrl.runtime.launch_config import LaunchConfig

    out = tmp_path_factory.mktemp("recorded")
    base = LaunchConfig.load(Path(__file__).resolve().parents[2] / "launch" / "box_pushing.yaml")
    domain, lock = hold_domain()
    config = dataclasses.replace(base, episodes=15, seed=2, record=True, domain_id=domain)
    try:
        result = launch(config, out)
    finally:
        lock.close()
    assert result.lost == {}, "every message the environment published is in the file"
    return out


def test_every_message_the_environment_made_is_read_back_from_the_file(recorded: Path):
    """No data loss, judged by what the file holds: each message is read back (not a counter of the writer's)
    and their number per topic is what the environment made; those it sent are never more than that. (The
    file also holds what the environment subscribes to: the agents' discoveries, /diagnostics, /rosout.)"""
    from adrl.logs.reader import count_messages

    counts = json.loads((recorded / "published.json").read_text())
    read_back = count_messages(recorded / "run.mcap")
    assert {topic: read_back.get(topic, 0) for topic in counts["made"]} == counts["made"]
    assert read_back["/adrl/state"] > 0 and read_back["/adrl/discoveries"] > 0
    statistics = {topic: n for topic, (_, n) in read_info(recorded / "run.mcap").topics.items() if n}
    assert read_back == statistics, "the file's statistics agree"
    assert all(counts["sent"].get(topic, 0) <= n for topic, n in counts["made"].items())
    assert counts["sent"]["/adrl/state"] == counts["made"]["/adrl/state"], "every state goes on the wire"


def test_every_json_file_of_a_launch_parses_strictly(recorded: Path):
    from tests.core.test_json_files import strictly

    files = sorted(recorded.rglob("*.json"))
    assert {f.name for f in files} >= {"summary.json", "published.json", "launch.json", "last_path.json"}
    for path in files:
        strictly(path.read_text())


def test_mcap_and_mcap_ros2_decode_every_message(recorded: Path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    info = read_info(recorded / "run.mcap")
    with open(recorded / "run.mcap", "rb") as handle:
        reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        summary = reader.get_summary()
        decoded = sum(1 for _ in reader.iter_decoded_messages())
    assert header.profile == "ros2"
    assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
    assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
    assert all("offered_qos_profiles" in c.metadata for c in summary.channels.values())
    step_state = next(s for s in summary.schemas.values() if s.name == "adrl_interfaces/msg/StepState")
    assert b"MSG: adrl_interfaces/DiscoveredAction" in step_state.data and b"MSG: std_msgs/Header" in step_state.data
    assert decoded == info.message_count > 0


def test_rosbags_decodes_every_message(recorded: Path):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    typestore = get_typestore(Stores.ROS2_JAZZY)
    with Reader(recorded / "run.mcap") as reader:
        types = {}
        for connection in reader.connections:
            types.update(get_types_from_msg(connection.msgdef.data, connection.msgtype))
        typestore.register(types)
        count = 0
        episodes = []
        for connection, _, raw in reader.messages():
            msg = typestore.deserialize_cdr(raw, connection.msgtype)
            count += 1
            if connection.topic == "/adrl/episode":
                episodes.append(msg.episode)
    assert count == read_info(recorded / "run.mcap").message_count
    assert episodes == list(range(15))


def test_log_holds_the_run_record_and_the_viewer_topics(recorded: Path):
    info = read_info(recorded / "run.mcap")
    assert info.run["launch"]["seed"] == 2 and info.seed == 2
    assert info.topics["/adrl/map"] == ("nav_msgs/msg/OccupancyGrid", 1)
    assert info.topics["/adrl/path"][0] == "visualization_msgs/msg/MarkerArray"
    assert info.topics["/adrl/run_config"][1] == 1
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(recorded / "run.mcap", "rb") as handle:
        states = [msg for *_, msg in make_reader(handle, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
            topics=["/adrl/state"])]
    learning = [s for s in states if not s.greedy]
    assert info.topics["/adrl/joint_action"][1] == len(learning) - 15, "one per non-final state"
    episodes = read_episodes(recorded / "run.mcap")
    assert [m.episode for m in episodes if m.greedy_reached >= 0] == [14], "one greedy rollout, after the last"
    rollout = [s for s in states if s.greedy]
    assert len(rollout) >= 2 and all(s.episode == 14 and not len(s.joint_action) for s in rollout)
    assert rollout[-1].terminal == (episodes[-1].greedy_reached == 1)
    assert [tuple(m.__dict__.values()) for m in episodes] == distributed_rows(recorded)


def test_the_log_holds_what_foxglove_users_look_for(recorded: Path):
    """Frames on /tf_static and /tf, /clock at every step, one clock for the headers of every process,
    and each node's log lines on /rosout."""
    from mcap.reader import make_reader

    from adrl.maps import resolve_map
    from adrl.messages import Wire
    from tests.core.test_views import assert_one_clock

    info = read_info(recorded / "run.mcap")
    states = info.topics["/adrl/state"][1]
    assert info.topics["/tf"] == ("tf2_msgs/msg/TFMessage", states)
    assert info.topics["/clock"] == ("rosgraph_msgs/msg/Clock", states)
    assert info.topics["/adrl/discoveries"][1] > 0, "the agents' own messages are checked against the clock too"
    assert_one_clock(recorded / "run.mcap")
    wire, box9 = Wire(), resolve_map("box9")
    with open(recorded / "run.mcap", "rb") as handle:
        messages = [(c.topic, m.data) for _, c, m in make_reader(handle).iter_messages()
                    if c.topic in ("/tf_static", "/tf", "/rosout")]
    static = wire.decode(next(d for t, d in messages if t == "/tf_static"), "tf2_msgs/msg/TFMessage")
    assert {(t.header.frame_id, t.child_frame_id, t.transform.translation.x, t.transform.translation.y)
            for t in static.transforms} == {("map", "goal", *map(float, box9.goal)),
                                            ("map", "start", *map(float, box9.start))}
    first = wire.decode(next(d for t, d in messages if t == "/tf"), "tf2_msgs/msg/TFMessage")
    assert [(t.header.frame_id, t.child_frame_id) for t in first.transforms] == [
        ("map", "box"), ("box", "agent_x"), ("box", "agent_y")]
    assert (first.transforms[0].transform.translation.x, first.transforms[0].transform.translation.y) == tuple(
        map(float, box9.start))
    loggers = {wire.decode(d, "rcl_interfaces/msg/Log").name for t, d in messages if t == "/rosout"}
    assert {"adrl_env", "adrl_oracle", "adrl_agent_x", "adrl_agent_y"} <= loggers


def test_rerun_reproduces_the_log(recorded: Path, capsys):
    assert rerun(recorded / "run.mcap").matches
    assert main(["rerun", str(recorded / "run.mcap")]) == 0
    assert "all 15 recorded episodes are reproduced exactly" in capsys.readouterr().out


def test_info_reads_like_ros2_bag_info(recorded: Path, capsys):
    assert main(["info", str(recorded / "run.mcap")]) == 0
    out = capsys.readouterr().out
    assert "Topic: /adrl/state" in out and "Type: adrl_interfaces/msg/StepState" in out and "Run (seed 2)" in out


def test_plot_rebuilds_curves_from_logs(recorded: Path, tmp_path: Path, capsys):
    assert main(["plot", str(recorded / "run.mcap"), str(recorded / "run.mcap"), "--out", str(tmp_path / "c.png")]) == 0
    assert (tmp_path / "c.png").stat().st_size > 10000
    assert "2 run(s)" in capsys.readouterr().out


@pytest.mark.parametrize(
    "content, message",
    [
        (None, "no such file"),
        (b"hello, not a log", "not an MCAP file"),
        ("truncate", "truncated MCAP file (no footer"),
    ],
)
def test_bad_logs_get_one_line_errors(recorded: Path, tmp_path: Path, capsys, content, message):
    path = tmp_path / "bad.mcap"
    if content == "truncate":
        path.write_bytes((recorded / "run.mcap").read_bytes()[:5000])
    elif content is not None:
        path.write_bytes(content)
    with pytest.raises(LogError, match=re.escape(message)):
        read_info(path)
    assert main(["info", str(path)]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_an_mcap_file_that_is_not_an_adrl_run_is_named(tmp_path: Path):
    from mcap.writer import Writer

    path = tmp_path / "other.mcap"
    with open(path, "wb") as handle:
        writer = Writer(handle)
        writer.start(profile="ros2", library="someone else")
        writer.finish()
    with pytest.raises(LogError, match="not an adrl run"):
        read_info(path)


@pytest.mark.parametrize("attempt", range(3))
def test_replay_waits_for_a_subscriber_that_starts_with_it(recorded: Path, ros_env, monkeypatch, attempt):
    """A subscriber started at the same moment as `adrl replay --wait-for-subscribers 1` gets every message."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from adrl_interfaces.msg import EpisodeSummary, StepState
    from adrl_ros import qos

    for key in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE"):
        monkeypatch.setenv(key, ros_env[key])
    player = subprocess.Popen([sys.executable, "-m", "adrl.cli", "replay", str(recorded / "run.mcap"), "--rate", "20",
                               "--wait-for-subscribers", "2", "--topics", "/adrl/episode", "/adrl/state"],
                              env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    rclpy.init()
    node = rclpy.create_node("viewer")
    episodes, states = [], []
    node.create_subscription(EpisodeSummary, "/adrl/episode", lambda m: episodes.append(m.episode), qos.STEP)
    node.create_subscription(StepState, "/adrl/state", lambda m: states.append((m.episode, m.step)), qos.STEP)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    info = read_info(recorded / "run.mcap")
    deadline = time.monotonic() + 60
    try:
        while len(states) < info.topics["/adrl/state"][1] or len(episodes) < 15:
            executor.spin_once(timeout_sec=0.05)
            assert time.monotonic() < deadline, f"got {len(states)} states and {len(episodes)} episodes"
        output = player.communicate(timeout=120)[0]
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown()
        player.kill()
    assert player.returncode == 0, output
    assert episodes == list(range(15))
    assert len(states) == info.topics["/adrl/state"][1] and states[0] == (0, 0)
    assert f"replayed {info.topics['/adrl/episode'][1] + info.topics['/adrl/state'][1]} messages" in output


def test_replay_starts_paused_until_resumed(recorded: Path, ros_env, tmp_path: Path):
    player = subprocess.Popen([sys.executable, "-m", "adrl.cli", "replay", str(recorded / "run.mcap"), "--rate", "50",
                               "--start-paused", "--topics", "/adrl/episode"], env=ros_env, stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert player.stdout is not None and player.stdin is not None
    assert "paused: press Enter" in player.stdout.readline()
    assert player.poll() is None, "it waits"
    player.stdin.write("\n")
    player.stdin.flush()
    output = player.communicate(timeout=60)[0]
    assert player.returncode == 0 and "replayed 15 messages" in output, output


def test_a_kill_9_leaves_a_repairable_recording_of_the_runs_start(launch_config, tmp_path: Path):
    config = dataclasses.replace(launch_config(episodes=100000), record=True, restart="never")
    thread, _ = kill_9_once_running(f"env_node.*{tmp_path}", tmp_path, episodes=30)
    with pytest.raises(NodeDied, match="node 'env' died"):
        launch(config, tmp_path)
    thread.join()
    log = tmp_path / "run.mcap"
    with pytest.raises(LogError, match="truncated"):
        read_info(log)
    report = repair(log)
    assert not report.complete
    survived = read_info(report.output)
    assert survived.topics["/adrl/state"][1] > 100
    assert rerun(report.output).matches, "what survived is exactly the start of the run"
    # how much of the run a kill loses (about the 0.5 s flush period) is a figure: benchmarks/bench_faults.py


def test_in_process_runs_record_alike(recorded: Path, tmp_path: Path):
    from rosbags.rosbag2 import Reader

    from adrl.logs.in_process import record_in_process
    from adrl.runtime.launch_config import LaunchConfig

    config = LaunchConfig.from_dict(read_info(recorded / "run.mcap").run["launch"])
    record_in_process(config, tmp_path / "in_process.mcap")
    info = read_info(tmp_path / "in_process.mcap")
    assert info.run["runtime"] == "in-process"
    distributed = read_info(recorded / "run.mcap")
    for topic in ("/adrl/state", "/adrl/joint_action", "/adrl/episode", "/adrl/path", "/adrl/map", "/tf", "/tf_static",
                  "/clock"):
        assert info.topics[topic] == distributed.topics[topic], topic
    assert read_episodes(tmp_path / "in_process.mcap") == read_episodes(recorded / "run.mcap")
    with Reader(tmp_path / "in_process.mcap") as reader:
        assert reader.message_count == info.message_count


def test_the_standalone_recorder_records_a_run_like_ros2_bag_record(launch_config, tmp_path: Path):
    import sys

    from adrl.runtime.node_process import NodeProcess, write_params

    config = launch_config(episodes=6)
    bag = tmp_path / "bag.mcap"

    def recorder(out: Path) -> list[NodeProcess]:
        params = write_params(out / "recorder.yaml", {"output": str(bag), "run_config": '{"note": "standalone"}'})
        return [NodeProcess("recorder", [str(Path(sys.executable).parent / "recorder_node"), "--ros-args",
                                         "--params-file", str(params)], out / "recorder.log", role="service")]

    env_params = dict(extra_subscribers=1)
    launch(dataclasses.replace(config, resend_period=1.0), tmp_path / "out", extra_nodes=recorder,
           env_overrides=env_params)
    from adrl.logs.reader import count_messages

    info = read_info(bag)
    sent = json.loads((tmp_path / "out" / "published.json").read_text())["sent"]
    received = count_messages(bag)
    assert info.run == {"note": "standalone"}
    for topic in ("/adrl/state", "/adrl/episode", "/adrl/map"):
        assert received[topic] == sent[topic] > 0, topic  # a subscriber in its own process received them all
