"""Serving a run live to Foxglove: a WebSocket client sees the recorded topics, schemas and bytes."""

from __future__ import annotations

import contextlib
import dataclasses
import socket
import time
from pathlib import Path

import pytest

from adrl.errors import LogError
from adrl.logs.in_process import LogTap
from adrl.logs.live import LiveServer, parse_address
from adrl.logs.sinks import add_run_topics
from adrl.maps import resolve_map
from adrl.messages import Wire
from adrl.runtime.in_process import run_in_process
from adrl.runtime.launch_config import LaunchConfig
from adrl.runtime.node_worlds import plane_view
from adrl.worlds.tasks import Task
from tests.foxglove_client import FoxgloveClient

ROOT = Path(__file__).resolve().parents[2]


def flush_until(server: LiveServer, client: FoxgloveClient, done, timeout: float, what: str) -> None:
    """Let the server run its latched resends (the run's thread does this at every write) until ``done``."""
    deadline = time.monotonic() + timeout
    while not done():
        assert time.monotonic() < deadline, f"no {what} within {timeout} s"
        server.maybe_flush()
        with contextlib.suppress(AssertionError):
            client.receive_until(done, timeout=0.2, what=what)


def wait_subscribed(server: LiveServer, topics: list[str], timeout: float = 30) -> None:
    deadline = time.monotonic() + timeout
    while not all(server._channels[t].has_sinks() for t in topics):
        assert time.monotonic() < deadline, f"the server did not see the subscription to {topics}"
        time.sleep(0.02)


def test_a_viewer_that_subscribes_late_still_gets_the_map():
    """The protocol has no latching: the server sends the latched topics again to a new subscriber."""
    server = LiveServer("127.0.0.1:0")
    try:
        add_run_topics(server)
        grid = Wire().occupancy_grid(resolve_map("g1"))
        server.write("/adrl/map", grid, 1)
        with FoxgloveClient(server.url) as client:
            client.wait_for_channels(["/adrl/map", "/tf"], timeout=120)
            channel = client.channels["/adrl/map"]
            assert (channel["encoding"], channel["schemaName"], channel["schemaEncoding"]) == (
                "cdr", "nav_msgs/msg/OccupancyGrid", "ros2msg")
            assert "MSG: std_msgs/Header" in channel["schema"], "the schema is rosbag2's full definition"
            client.subscribe(["/adrl/map"])
            flush_until(server, client, lambda: client.received["/adrl/map"], 30, "map")
            assert client.received["/adrl/map"][0] == grid
    finally:
        server.close()


def test_an_in_process_run_streams_its_paths_frames_and_map():
    """The in-process runtime's tap feeds a live server like the recording. A viewer that falls behind
    loses the oldest messages first (the SDK's per-client backlog), so the newest always arrive."""
    config = LaunchConfig.load(ROOT / "launch" / "box_pushing.yaml")
    tile_map = resolve_map(config.world.map)
    server = LiveServer("127.0.0.1:0")
    wire = Wire()

    def last_text(topic: str) -> str:
        received = client.received[topic]
        return wire.decode(received[-1], "visualization_msgs/msg/MarkerArray").markers[0].text if received else ""

    try:
        tap = LogTap(server, tile_map, Task(config.world.task, tile_map.goal, 2), config.agent_ids)
        with FoxgloveClient(server.url) as client:
            topics = ["/adrl/map", "/adrl/path", "/tf", "/clock"]
            client.wait_for_channels(topics, timeout=120)
            client.subscribe(topics)
            wait_subscribed(server, topics)
            run_in_process(config, 3, tap=tap)
            last_clock = tap.wire.clock()
            flush_until(server, client, lambda: last_text("/adrl/path") == "episode 2" and client.received["/adrl/map"]
                        and client.received["/clock"][-1:] == [last_clock], 60, "the last path, the map and the last step")
            path = wire.decode(client.received["/adrl/path"][-1], "visualization_msgs/msg/MarkerArray")
            assert (path.markers[0].points[-1].x, path.markers[0].points[-1].y) == tuple(map(float, tile_map.goal))
            frames = wire.decode(client.received["/tf"][-1], "tf2_msgs/msg/TFMessage")
            assert [t.child_frame_id for t in frames.transforms] == ["box", "agent_x", "agent_y"]
    finally:
        server.close()


@pytest.mark.parametrize("text", ["abc", "70000", ":8765", "-1", "host:"])
def test_a_bad_foxglove_address_is_refused_in_one_line(text):
    with pytest.raises(LogError, match="is not PORT or HOST:PORT"):
        parse_address(text)


def test_a_taken_port_is_named():
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(LogError, match=f"cannot serve Foxglove on 127.0.0.1:{port}"):
            LiveServer(f"127.0.0.1:{port}")


def test_a_continuous_run_streams_its_plane_types_and_the_box_where_the_states_put_it():
    """A live viewer of a continuous run gets the Plane types' schemas, the map at its own resolution and origin,
    and the box's frame at the (real-valued) points the states carry."""
    config = dataclasses.replace(LaunchConfig.load(ROOT / "launch" / "continuous_box_pushing.yaml"), episodes=2)
    tile_map = resolve_map(config.world.map)
    plane = config.world.plane(tile_map)
    task, wire, frame = plane_view(plane, config.world.task, len(config.agent_ids))
    server = LiveServer("127.0.0.1:0", wire.topic_types)
    try:
        tap = LogTap(server, tile_map, task, config.agent_ids, False, wire, frame)
        with FoxgloveClient(server.url) as client:
            topics = ["/adrl/map", "/adrl/state", "/tf", "/clock"]
            client.wait_for_channels(topics, timeout=120)
            assert client.channels["/adrl/state"]["schemaName"] == "adrl_interfaces/msg/PlaneState"
            assert "MSG: adrl_interfaces/PlaneDiscovery" in client.channels["/adrl/state"]["schema"]
            client.subscribe(topics)
            wait_subscribed(server, topics)
            run_in_process(config, tap=tap)
            last_clock = tap.wire.clock()
            flush_until(server, client, lambda: client.received["/adrl/map"] and
                        client.received["/clock"][-1:] == [last_clock], 60, "the map and the last step")
            grid = wire.decode(client.received["/adrl/map"][0], "nav_msgs/msg/OccupancyGrid")
            assert (grid.info.resolution, grid.info.origin.position.x, grid.info.origin.position.y) == (
                plane.tile, *plane.origin)
            states = {tuple(wire.decode(raw, wire.STATE).state) for raw in client.received["/adrl/state"]}
            boxes = {(t.transform.translation.x, t.transform.translation.y) for raw in client.received["/tf"]
                     for t in wire.decode(raw, "tf2_msgs/msg/TFMessage").transforms if t.child_frame_id == "box"}
            assert len(boxes) > 1 and boxes <= states
    finally:
        server.close()


def test_a_stalled_viewer_costs_the_run_neither_waits_nor_memory():
    """A viewer that subscribed and then stopped reading (issue #36): the run's writes never wait for it (the
    loop below would hang) and the server keeps a bounded backlog for it, dropping its oldest messages."""
    def resident_mb() -> float:
        return int(Path("/proc/self/statm").read_text().split()[1]) * 4096 / 2**20

    server = LiveServer("127.0.0.1:0")
    try:
        with FoxgloveClient(server.url) as viewer:
            viewer.wait_for_channels(["/clock"], 30)
            viewer.subscribe(["/clock"])
            deadline = time.monotonic() + 30
            while not viewer.received["/clock"]:  # the subscription is live once a message arrives
                assert time.monotonic() < deadline, "the viewer never got a message"
                server.write("/clock", b"first", 0)
                with contextlib.suppress(TimeoutError):
                    viewer._take(viewer.connection.recv(timeout=0.1))
            before = resident_mb()  # from here on the viewer reads nothing
            payload = b"x" * 2000
            for i in range(100_000):  # 200 MB for a viewer that takes none of it
                server.write("/clock", payload, i)
            assert resident_mb() - before < 100
            got = len(viewer.received["/clock"])
            viewer.receive_until(lambda: len(viewer.received["/clock"]) > got, 30, "a message once it reads again")
            with contextlib.suppress(TimeoutError):  # take the backlog: a server stops at once with none left
                while True:
                    viewer._take(viewer.connection.recv(timeout=1.0))
    finally:
        server.close()
