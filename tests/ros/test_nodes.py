"""Single nodes: the oracle service, parameter checks, and message round trips."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest
import rclpy
from rclpy.serialization import deserialize_message, serialize_message

import adrl_interfaces.msg as adrl_msg
import adrl_interfaces.srv as adrl_srv
from adrl.geometry import CostOracle
from adrl.maps import shipped_map

pytestmark = pytest.mark.ros
BIN = Path(sys.executable).parent

MESSAGES = ["ActionComponent", "DiscoveredAction", "Discoveries", "EpisodeSummary", "StepState", "Transition"]
SERVICES = ["Cost", "CostBatch", "Register"]


def filled(cls):
    """A message with every field set to a non-default value of its type."""
    msg = cls()
    for name, kind in msg.get_fields_and_field_types().items():
        if kind == "string":
            setattr(msg, name, f"{name}-value")
        elif kind.startswith("sequence<int32"):
            setattr(msg, name, [3, -4, 5])
        elif kind.startswith("sequence<float64"):
            setattr(msg, name, [1.5, math.inf])
        elif kind.startswith("sequence<string"):
            setattr(msg, name, ["a", "b"])
        elif kind.startswith("sequence<adrl_interfaces/DiscoveredAction"):
            setattr(msg, name, [filled(adrl_msg.DiscoveredAction)])
        elif kind in ("uint32", "uint64", "int32"):
            setattr(msg, name, 7)
        elif kind == "float64":
            setattr(msg, name, 2.25)
        elif kind == "boolean":
            setattr(msg, name, True)
    return msg


@pytest.mark.parametrize("name", MESSAGES)
def test_messages_round_trip_through_serialization(name):
    cls = getattr(adrl_msg, name)
    msg = filled(cls)
    assert deserialize_message(serialize_message(msg), cls) == msg


@pytest.mark.parametrize("name", SERVICES)
def test_services_round_trip_through_serialization(name):
    srv = getattr(adrl_srv, name)
    for cls in (srv.Request, srv.Response):
        msg = filled(cls)
        assert deserialize_message(serialize_message(msg), cls) == msg


def test_two_nodes_exchange_cost_queries(ros_env, monkeypatch):
    """The oracle node (its own process) answers the agent's oracle client (another node)."""
    oracle = subprocess.Popen([str(BIN / "oracle_node"), "--ros-args", "-p", "map:=g1"], env=ros_env,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    for key in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE"):
        monkeypatch.setenv(key, ros_env[key])
    rclpy.init()
    from adrl_agent_node.oracle_client import OracleClient

    client = OracleClient("smoke_client", timeout=60.0)
    try:
        client.wait(20.0)
        reference = CostOracle(shipped_map("g1"))
        # off the map is a fair question with the core's answer, +inf (one definition for both runtimes)
        pairs = [((1, 1), (4, 3)), ((0, 0), (20, 20)), ((3, 3), (3, 3)), ((5, 5), (6, 5)), ((3, -1), (4, -2)),
                 ((0, 0), (-1, 5))]
        assert client.query(pairs) == [reference(a, b) for a, b in pairs]
        assert client((1, 1), (4, 3)) == math.hypot(3, 2) and client.service_calls == 1, "answers are cached"
        assert client((3, -1), (4, -2)) == math.inf and client.service_calls == 1
    finally:
        client.close()
        rclpy.shutdown()
        oracle.terminate()
        oracle.wait(10)


@pytest.mark.parametrize(
    "node, args, message",
    [
        ("agent_node", ["-p", "alpha:=1.5"], "alpha=1.5 is out of range; accepted is (0.0, 1.0]"),
        ("agent_node", ["-p", "epsilon:=-0.1"], "parameter 'epsilon': value out of range; accepted is [0.0, 1.0]"),
        ("env_node", ["-p", "episodes:=0"], "parameter 'episodes': value out of range; accepted is [1, 1000000000]"),
        ("env_node", ["-p", "episodes:=abc"], "expected a value of type int, like 300"),
        ("env_node", ["-p", "task:=chess"], "task='chess' is unknown; accepted are navigation"),
        ("oracle_node", ["-p", "map:=/nonexistent.map"], "map file not found: /nonexistent.map"),
    ],
)
def test_bad_parameters_are_refused_at_start(ros_env, node, args, message):
    result = subprocess.run([str(BIN / node), "--ros-args", *args], env=ros_env, capture_output=True, text=True,
                            timeout=60)
    output = result.stdout + result.stderr
    assert result.returncode == 2, output
    assert message in output
    assert "Traceback" not in output
