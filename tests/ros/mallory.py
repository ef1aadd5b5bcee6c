"""Mallory: agent y's key file in the hands of a forger on the run's domain, and what agent x sent in an
earlier run with the same keys; she forges during the run, then stops it once every refusal is seen.

With only y's keys (adrl/auth/keys.py) she tries, under agent x's valid id:
- answers: untagged, with a made-up tag, and tagged with keys y's file lets her derive (its pair key,
  session keys of this run's nonce); and x's answer recorded in the earlier run;
- registrations: as x with y's key, and x's registration recorded in the earlier run (another nonce);
- states raced in ahead of the real ones, for the very (episode, step) the agents expect next, with a false
  reward, a false joint action and false discoveries, untagged or tagged with y-derived keys;
- cost answers from a cost service of her own: every pair feasible at cost 1, tagged with y's oracle key.
Besides, junk: an unknown id, bytes that are no message, on both lockstep topics.

Run as ``python -m tests.ros.mallory RUN_FOLDER FORGERIES Y_KEY_FILE EARLIER.json`` in the run's ROS
domain. It is a process of its own (not a thread of pytest), so nothing in the test process competes with
its spinning. It prints one JSON line: how many rounds it forged, every rejection report on /diagnostics,
and whether every refusal was seen.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor

from adrl.auth import ENV, ORACLE, TAG_LENGTH, cost_tag, read_keys, registration_tag, session_key, sign_answer
from adrl.auth.tags import sign_state
from adrl.messages import Wire
from adrl.names import ACTION_TOPIC, COST_BATCH_SERVICE, DIAGNOSTICS_TOPIC, REGISTER_SERVICE, STATE_TOPIC
from adrl.runtime.launcher import episodes_done
from adrl.worlds.environment import Discovery, StateObservation
from adrl_interfaces.msg import ActionComponent, StepState
from adrl_interfaces.srv import CostBatch, Register
from adrl_ros import qos

GARBAGE = b"\x00\x01\x00\x00\xff\xff\xff\x7fnot a message"
ENV_REPORT = "adrl_env: rejected messages"
AGENT_REPORTS = {"x": "adrl_agent_x: rejected messages", "y": "adrl_agent_y: rejected messages"}
ENV_REASONS = ("unknown_agent", "missing_tag", "bad_tag", "malformed", "stale_nonce")
AGENT_REASONS = ("state_missing_tag", "state_bad_tag", "cost_bad_tag")
GIVE_UP_EPISODES = 3000
"""The run's finished episodes after which mallory stops it anyway (the test then fails, naming what was
missing): a measure of the run's own progress, not of the clock, so a loaded machine only makes it later."""
IDS = ["x", "y"]


def main(out: Path, forgeries: int, y_keys: Path, earlier: Path) -> None:
    rclpy.init()
    node = rclpy.create_node("mallory")
    keys = read_keys(y_keys, "agent:y")
    recorded = json.loads(earlier.read_text())
    forge = node.create_publisher(ActionComponent, ACTION_TOPIC, qos.STEP)
    forge_state = node.create_publisher(StepState, STATE_TOPIC, qos.STEP)
    wire = Wire()
    reports: dict[str, dict[str, int]] = {}
    forged = 0
    nonce = b""
    registrations: dict[str, str] = {}

    def derived_keys() -> list[bytes]:
        """Every key y's file lets her make for this run: its pair key, session keys of the nonce."""
        pair = keys.with_peer(ENV)
        return [pair, session_key(pair, nonce, "mallory"), session_key(pair, nonce, recorded["registration"]
                                                                          ["session"])]

    def forge_answers(msg: StepState) -> None:
        obs = StateObservation(msg.episode, msg.step, (0, 0), 0.0, False, False, ())
        component = None if (msg.terminal or msg.truncated) else (1,)
        fake = [Discovery(0, msg.episode, max(0, msg.step - 2), tuple(msg.state), ((1,), (0,)))] * 2
        forge.publish(wire.answer("x", obs, component, fake, IDS))  # untagged
        made_up = bytearray(wire.answer("x", obs, component, fake, IDS, bytes(32)))
        made_up[-TAG_LENGTH:] = os.urandom(TAG_LENGTH)
        forge.publish(bytes(made_up))
        for key in derived_keys():
            forge.publish(wire.answer("x", obs, component, fake, IDS, key))
        forge.publish(bytes.fromhex(recorded["answer"]))  # x's own, from the earlier run
        forge.publish(sign_answer(bytes(32), wire.answer("mallory", obs, component, [], IDS, bytes(32))))

    made: set[bytes] = set()
    """The states she sent, which her own subscription hears as well."""

    def publish_state(raw: bytes) -> None:
        made.add(raw)
        forge_state.publish(raw)

    def forge_states(msg: StepState) -> None:
        """States for the step the agents expect next, before the environment can send it."""
        joint = ((1,), (-1,))
        obs = StateObservation(msg.episode, msg.step + 1, (1, 1), 100.0, False, False,
                               (Discovery(0, msg.episode, msg.step, (2, 2), ((1,), (1,))),))
        plain = obs._replace(discoveries=())
        for state in (obs, plain):
            publish_state(wire.state(state, joint, IDS))  # untagged
            for key in derived_keys():
                publish_state(wire.state(state, joint, IDS, [key, key]))
            zeros = bytearray(wire.state(state, joint, IDS, [b"k", b"k"]))
            zeros[-2 * TAG_LENGTH:] = bytes(2 * TAG_LENGTH)
            publish_state(bytes(zeros))
        publish_state(sign_state([os.urandom(32)] * 2, wire.state(obs._replace(state=(10**6, 3)), joint, IDS,
                                                                          [b"k", b"k"])))
        publish_state(GARBAGE)

    def on_state(raw: bytes) -> None:
        # forge only on the environment's states (she hears her own too: their bytes are remembered), and
        # only once both agents, mallory's own subscription and the environment have matched her
        # publishers: until then a forgery could simply not arrive
        nonlocal forged
        if raw in made or raw == GARBAGE:
            return
        msg = wire.decode(raw, "adrl_interfaces/msg/StepState")
        if forged >= forgeries or msg.greedy or forge_state.get_subscription_count() < 3 or \
                forge.get_subscription_count() < 1:
            return
        forged += 1
        forge_answers(msg)
        if not (msg.terminal or msg.truncated):
            forge_states(msg)
        forge.publish(GARBAGE)

    def serve_costs(request: CostBatch.Request, response: CostBatch.Response) -> CostBatch.Response:
        """Every pair feasible at cost 1: under y's oracle key for x's questions (y's own key would be
        believed by y: a party misbehaving under its own key is out of scope), a made-up tag for y's."""
        starts, ends = list(request.from_states), list(request.to_states)
        response.costs = [1.0] * (len(starts) // 2)
        key = keys.with_peer(ORACLE) if request.agent_id == "x" else os.urandom(32)
        response.tag = list(cost_tag(key, request.agent_id, bytes(request.challenge), request.dim, starts, ends,
                                     list(response.costs)))
        return response

    def on_diagnostics(msg: DiagnosticArray) -> None:
        for status in msg.status:
            reports[status.name] = {kv.key: int(kv.value) for kv in status.values if kv.value.isdigit()}

    def everything_refused() -> bool:
        env_counts = reports.get(ENV_REPORT, {})
        return forged == forgeries and len(registrations) == 2 and all(
            env_counts.get(k, 0) >= 1 for k in ENV_REASONS) and all(
            reports.get(AGENT_REPORTS[a], {}).get(k, 0) >= 1 for a in IDS for k in AGENT_REASONS)

    register = node.create_client(Register, REGISTER_SERVICE)
    asked_at = [0.0]

    def try_registrations() -> None:
        """As x with y's key (over this run's nonce, learnt by asking as y, as any agent first does), and x's
        registration recorded in the earlier run; each answer's message is kept. A request unanswered for 2 s
        is made again (a Jazzy service may drop an answer to a client it has not matched yet)."""
        if not register.service_is_ready() or len(registrations) == 2 or time.monotonic() - asked_at[0] < 2.0:
            return
        asked_at[0] = time.monotonic()
        if not nonce:
            register.call_async(Register.Request(agent_id="y", session="mallory")).add_done_callback(
                lambda f: _learn(f.result()))
            return
        r = recorded["registration"]
        as_x = Register.Request(agent_id="x", learner="jal-ad@0.1", session="mallory", host="h", nonce=list(nonce))
        as_x.tag = list(registration_tag(keys.with_peer(ENV), nonce, "x", as_x.learner, "mallory", "h"))
        replay = Register.Request(agent_id="x", learner=r["learner"], session=r["session"], host=r["host"],
                                  nonce=list(bytes.fromhex(r["nonce"])), tag=list(bytes.fromhex(r["tag"])))
        for name, request in (("as x with y's key", as_x), ("x's, recorded earlier", replay)):
            register.call_async(request).add_done_callback(
                lambda f, name=name: registrations.setdefault(name, f.result().message))

    def _learn(response: Register.Response) -> None:
        nonlocal nonce
        nonce = bytes(response.nonce)

    node.create_subscription(StepState, STATE_TOPIC, on_state, qos.STEP, raw=True)
    node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, on_diagnostics, 100)
    node.create_service(CostBatch, COST_BATCH_SERVICE, serve_costs)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    checked = 0.0
    try:
        while True:
            executor.spin_once(0.05)
            if time.monotonic() - checked < 0.5:  # keep reading states; look at the counts now and then
                continue
            checked = time.monotonic()
            try_registrations()
            done = episodes_done(out)
            if done >= GIVE_UP_EPISODES or (everything_refused() and done >= 5):
                break
    finally:  # whatever happened here, the run ends (it has no end of its own)
        subprocess.run(["pkill", "-INT", "-f", f"env_node .*{out}"])
    print(json.dumps({"forged": forged, "reports": reports, "registrations": registrations,
                      "refused": everything_refused()}), flush=True)
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main(Path(sys.argv[1]), int(sys.argv[2]), Path(sys.argv[3]), Path(sys.argv[4]))
