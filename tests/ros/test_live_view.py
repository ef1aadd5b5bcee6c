"""adrl launch --foxglove: a Foxglove WebSocket client watches a distributed run as it happens."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from adrl.logs.reader import read_info
from adrl.maps import resolve_map
from adrl.messages import Wire
from tests.foxglove_client import FoxgloveClient

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def connect_when_listening(url: str, launcher: subprocess.Popen, timeout: float) -> FoxgloveClient:
    deadline = time.monotonic() + timeout
    while True:
        assert launcher.poll() is None, f"the launch ended first: {launcher.communicate()[0]}"
        try:
            return FoxgloveClient(url, timeout=10)
        except OSError:
            assert time.monotonic() < deadline, f"nothing listened on {url} within {timeout} s"
            time.sleep(0.2)


def test_a_client_subscribes_and_receives_the_map_and_a_path(tmp_path: Path):
    port = free_port()
    out = tmp_path / "run"
    launcher = subprocess.Popen(
        [sys.executable, "-m", "adrl.cli", "launch", str(ROOT / "launch" / "box_pushing.yaml"), "--episodes", "100000",
         "--out", str(out), "--foxglove", f"127.0.0.1:{port}"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    wire = Wire()
    try:
        with connect_when_listening(f"ws://127.0.0.1:{port}", launcher, timeout=120) as client:
            client.wait_for_channels(["/adrl/map", "/adrl/path", "/tf"], timeout=60)
            client.subscribe(["/adrl/map", "/adrl/path", "/tf"])
            client.receive_until(lambda: client.received["/adrl/map"] and client.received["/adrl/path"]
                                 and client.received["/tf"], timeout=120, what="the map, a path and frames")
        grid = wire.decode(client.received["/adrl/map"][0], "nav_msgs/msg/OccupancyGrid")
        box9 = resolve_map("box9")
        assert (grid.info.width, grid.info.height) == (box9.width, box9.height)
        path = wire.decode(client.received["/adrl/path"][0], "visualization_msgs/msg/MarkerArray")
        points = path.markers[0].points
        assert (points[0].x, points[0].y) == tuple(map(float, box9.start))
        assert (points[-1].x, points[-1].y) == tuple(map(float, box9.goal)), "an episode ends at the goal"
    finally:
        launcher.send_signal(signal.SIGINT)
        output, _ = launcher.communicate(timeout=120)
    assert f"Foxglove: open a Foxglove WebSocket connection to ws://127.0.0.1:{port}" in output
    assert read_info(out / "run.mcap").topics["/adrl/path"][1] >= 1, "the recording was closed and kept"
