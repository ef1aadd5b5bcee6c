"""What agent x sent in an earlier run with the same keys: its registration and one answer, for replaying.

Run as ``python -m tests.ros.earlier_run AGENT_X_KEY_FILE OUT.json`` in the domain of a running environment
(started alone, with the run's key files). It joins as agent x does (adrl_agent_node/joining.py: the
nonce, then the registration tagged over it, then the session key), signs an answer for episode 0 step 0
with its session key, and writes both, as they went on the wire, to OUT.json.
"""

from __future__ import annotations

import json
import socket
import sys
import uuid
from pathlib import Path

import rclpy
from adrl_ros.service_calls import call_patiently

from adrl.auth import ENV, read_keys, registration_tag, session_key
from adrl.messages import Wire
from adrl.names import REGISTER_SERVICE
from adrl.worlds.environment import StateObservation
from adrl_interfaces.srv import Register


def main(key_file: Path, out: Path) -> None:
    rclpy.init()
    node = rclpy.create_node("earlier_x")
    client = node.create_client(Register, REGISTER_SERVICE)
    assert client.wait_for_service(timeout_sec=60.0)
    pair = read_keys(key_file, "agent:x").with_peer(ENV)
    session = uuid.uuid4().hex
    request = Register.Request(agent_id="x", learner="jal-ad@0.1", session=session, host=socket.gethostname())

    def call() -> Register.Response:
        response, _ = call_patiently(client, request, 60.0, None, lambda f, t: rclpy.spin_until_future_complete(
            node, f, timeout_sec=t) or f.done())
        return response

    nonce = bytes(call().nonce)
    request.nonce = list(nonce)
    request.tag = list(registration_tag(pair, nonce, "x", request.learner, session, request.host))
    assert call().accepted
    answer = Wire().answer("x", StateObservation(0, 0, (0, 0), 0.0, False, False, ()), (1,), [], ["x", "y"],
                           session_key(pair, nonce, session))
    out.write_text(json.dumps({"registration": {"agent_id": "x", "learner": request.learner, "session": session,
                                                "host": request.host, "nonce": nonce.hex(),
                                                "tag": bytes(request.tag).hex()},
                               "answer": answer.hex()}))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]))
