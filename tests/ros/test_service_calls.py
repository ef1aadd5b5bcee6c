"""A one-time exchange gets through a client that stopped completing calls (adrl_ros/service_calls.py)."""

from __future__ import annotations

import subprocess
import sys

import pytest

pytestmark = pytest.mark.ros

DEAF_FIRST_CLIENT = """
import sys
import threading
import rclpy
from rclpy.executors import SingleThreadedExecutor
from adrl_interfaces.srv import Register
from adrl_ros.executors import spinning
from adrl_ros.service_calls import RenewingClient

renew_after = float(sys.argv[1])
rclpy.init()
server = rclpy.create_node("register_server")
served = []

def answer(request, response):
    served.append(request.session)
    response.accepted, response.message = True, "served"
    return response

server.create_service(Register, "/test/register", answer)
serving = SingleThreadedExecutor()
serving.add_node(server)
threading.Thread(target=serving.spin, daemon=True).start()

node = rclpy.create_node("asker")
made = []

def make():
    client = node.create_client(Register, "/test/register")
    if not made:  # the first client is deaf: every answer arrives and completes nothing (a stale pending entry)
        def deaf(sequence_number):
            raise KeyError(sequence_number)
        client.get_pending_request = deaf
    made.append(client)
    return client

clients = RenewingClient(make, node.destroy_client)
assert clients.client.wait_for_service(timeout_sec=30.0)
with spinning(node) as executor:
    response = clients.call(Register.Request(agent_id="x", session="s"), 6.0, None,
                            lambda f, t: executor.spin_until_future_complete(f, timeout_sec=t) or f.done(),
                            renew_after)
clients.close()
print(response.message if response is not None else "no answer", len(made), len(served) > 0, flush=True)
"""


def run_asker(renew_after: float, ros_env: dict[str, str]) -> list[str]:
    done = subprocess.run([sys.executable, "-c", DEAF_FIRST_CLIENT, str(renew_after)], env=ros_env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout.split()


def test_a_call_whose_client_stopped_completing_calls_is_answered_on_a_fresh_client(ros_env):
    """Once an agent's registration went unanswered for a minute through seven repeats while the environment
    served each one; asked again on a fresh client after a stretch of silence, it is answered. The server is
    served requests from the deaf client too: the fault is the client's alone."""
    message, clients, served = run_asker(2.0, ros_env)
    assert (message, served) == ("served", "True")
    assert int(clients) >= 2


def test_without_renewal_the_deaf_client_is_never_answered(ros_env):
    """The fault the fresh client cures is real: one client kept for the whole timeout gets no answer."""
    message = run_asker(30.0, ros_env)
    assert message[:3] == ["no", "answer", "1"]
