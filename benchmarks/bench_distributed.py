#!/usr/bin/env python3
"""Distributed speed, measured in one run on this machine:

1. the raw rclpy pub/sub round-trip rate between two processes (the bound);
2. the lockstep's transport ceiling: the same message types, QoS and executor as the nodes,
   with two agents that answer at once (no world, no learning);
3. distributed two-agent box pushing: joint steps per second, without recording, with
   recording (written in the environment's own process), with the recording written by a
   writer process (ADRL_RECORDING_WRITER=process, adrl/logs/writer_process.py), and with recording plus a
   live Foxglove server that one viewer subscribed to every topic watches (each repeat runs the
   four in a rotating order; the costs are the medians of the per-repeat ratios, so the
   machine's drift cancels);
4. cost-oracle service round trips with several executor set-ups (why Jazzy services are slow).

``--only auth`` measures what authentication costs (adrl/auth/tags.py): the same run launched with its
key files (every state, answer, registration and cost answer tagged and checked) and without any
(``authenticate=False``), alternating, as the median of the per-repeat ratios; and beside it what each
tag costs per message, alone (benchmarks/auth_costs.py).

``--low-latency`` holds the CPU wake-up latency request of a ``low_latency`` run
(adrl/runtime/low_latency.py) for the whole benchmark; ``--only idle`` measures the ceiling and the
run with the CPUs' usual idle states and with the request, alternating, side by side.

The bound, the ceiling and the runs are measured in turn, repeat after repeat, and each
run is compared with the bound measured just before it: this machine's speed drifts by
+-30% over minutes, and adjacent measurements drift together.

Usage: .venv/bin/python benchmarks/bench_distributed.py [--episodes N] [--rounds N] [--repeats N]
       [--calls N] [--only pubsub|distributed|services|idle|auth] [--low-latency]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", "97")

import rclpy
from adrl_ros.executors import make_executor
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Int64

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.auth_costs import print_costs

from adrl.logs.writer_process import WRITER_VARIABLE
from adrl.names import COST_BATCH_SERVICE, EPISODE_TOPIC, RUN_END_TOPIC
from adrl.runtime.launch_config import LaunchConfig
from adrl.runtime.launcher import launch
from adrl.runtime.low_latency import cpu_latency_request
from adrl.runtime.node_process import BIN
from adrl_interfaces.msg import EpisodeSummary
from adrl_interfaces.srv import CostBatch
from adrl_ros import qos

ROOT = Path(__file__).resolve().parent.parent
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
PONG = """
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Int64
rclpy.init()
node = rclpy.create_node("pong")
q = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
pub = node.create_publisher(Int64, "/bench/pong", q)
node.create_subscription(Int64, "/bench/ping", lambda m: pub.publish(m), q)
ex = SingleThreadedExecutor(); ex.add_node(node)
try:
    ex.spin()
except (KeyboardInterrupt, ExternalShutdownException):
    pass
"""


def stop_process(process: subprocess.Popen) -> None:  # type: ignore[type-arg]
    """SIGTERM, and SIGKILL after 5 s: a bare rclpy script was seen spinning at 100% CPU in its exit."""
    process.terminate()
    try:
        process.wait(timeout=5)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


def pubsub_round_trips(rounds: int) -> float:
    """Round trips per second of a std_msgs/Int64 ping-pong with another process."""
    pong = subprocess.Popen([sys.executable, "-c", PONG])
    node = rclpy.create_node("ping")
    pub = node.create_publisher(Int64, "/bench/ping", RELIABLE)
    got = threading.Event()
    node.create_subscription(Int64, "/bench/pong", lambda m: got.set(), RELIABLE)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while pub.get_subscription_count() == 0 or node.count_publishers("/bench/pong") == 0:
            executor.spin_once(timeout_sec=0.1)
        for _ in range(50):  # warm up; a ping answered before the pong's publisher matched is lost: again
            got.clear()
            pub.publish(Int64(data=0))
            asked = time.monotonic()
            while not got.is_set():
                executor.spin_once(timeout_sec=0.1)
                if time.monotonic() - asked > 1.0:
                    pub.publish(Int64(data=0))
                    asked = time.monotonic()
        started = time.perf_counter()
        for i in range(rounds):
            got.clear()
            pub.publish(Int64(data=i))
            while not got.is_set():
                executor.spin_once(timeout_sec=1.0)
        return rounds / (time.perf_counter() - started)
    finally:
        executor.shutdown()
        node.destroy_node()
        stop_process(pong)


NULL_AGENT = """
import sys, rclpy
from adrl_interfaces.msg import ActionComponent, StepState
from adrl.runtime.step_timeline import StepTimeline, now
from adrl_ros import qos
from adrl_ros.executors import spin_until_shutdown
from rclpy.executors import ExternalShutdownException
rclpy.init()
node = rclpy.create_node("null_agent_" + sys.argv[1])
pub = node.create_publisher(ActionComponent, "/bench/action", qos.STEP)
timeline = StepTimeline.from_environment("null-agent-" + sys.argv[1])
def answer(m):
    arrived = now()
    msg = ActionComponent(agent_id=sys.argv[1], episode=m.episode, step=m.step, action=[0])
    decided = now()
    pub.publish(msg)
    if timeline is not None:
        timeline.decided(m.episode, m.step, arrived, decided)
node.create_subscription(StepState, "/bench/state", answer, qos.STEP)
try:
    spin_until_shutdown(node)
except (KeyboardInterrupt, ExternalShutdownException):
    pass
"""


def lockstep_ceiling(rounds: int, agents: int = 2) -> float:
    """Steps per second of the lockstep exchange alone: a StepState out, every agent's ActionComponent back."""
    from adrl.runtime.step_timeline import StepTimeline, now
    from adrl_interfaces.msg import ActionComponent, StepState

    timeline = StepTimeline.from_environment("null-env")

    processes = [subprocess.Popen([sys.executable, "-c", NULL_AGENT, f"a{i}"]) for i in range(agents)]
    node = rclpy.create_node("null_env")
    pub = node.create_publisher(StepState, "/bench/state", qos.STEP)
    answered: set[str] = set()
    step = [0]

    def on_answer(msg: ActionComponent) -> None:
        if timeline is not None:
            timeline.answered(msg.agent_id, msg.episode, msg.step, now())
        if msg.step == step[0]:
            answered.add(msg.agent_id)
        if len(answered) == agents:
            answered.clear()
            step[0] += 1
            built = now()
            pub.publish(StepState(step=step[0], state=[1, 2]))
            if timeline is not None:
                timeline.sent(0, step[0], built)

    node.create_subscription(ActionComponent, "/bench/action", on_answer, qos.STEP)
    executor = make_executor()
    executor.add_node(node)
    try:
        while pub.get_subscription_count() < agents or node.count_publishers("/bench/action") < agents:
            executor.spin_once(timeout_sec=0.1)
        time.sleep(0.5)  # let the agents' publishers match this node's subscription too
        started = None
        pub.publish(StepState(step=0, state=[1, 2]))
        progress = (0, time.monotonic())
        while step[0] < rounds + 50:
            executor.spin_once(timeout_sec=0.2)
            if started is None and step[0] >= 50:  # warm up
                started = time.perf_counter()
            if step[0] != progress[0]:
                progress = (step[0], time.monotonic())
            elif time.monotonic() - progress[1] > 1.0:  # a reader matched late and missed it: ask again
                pub.publish(StepState(step=step[0], state=[1, 2]))
                progress = (step[0], time.monotonic())
        return rounds / (time.perf_counter() - started)
    finally:
        if timeline is not None:
            timeline.save()
        executor.shutdown()
        node.destroy_node()
        for process in processes:
            stop_process(process)


def watch_live(port: int, stop: threading.Event) -> None:
    """A Foxglove viewer: subscribes to every advertised channel and reads until told to stop."""
    import json

    from websockets.exceptions import ConnectionClosed
    from websockets.sync.client import connect

    while not stop.is_set():
        try:
            connection = connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"], open_timeout=5).__enter__()
            break
        except OSError:
            time.sleep(0.1)
    else:
        return
    subscribed = 0
    with connection:
        while not stop.is_set():
            try:
                frame = connection.recv(timeout=0.2)
            except TimeoutError:
                continue
            except ConnectionClosed:  # the run ended and its server with it
                return
            if isinstance(frame, str) and json.loads(frame).get("op") == "advertise":
                channels = json.loads(frame)["channels"]
                connection.send(json.dumps({"op": "subscribe", "subscriptions": [
                    {"id": subscribed + i + 1, "channelId": c["id"]} for i, c in enumerate(channels)]}))
                subscribed += len(channels)


def free_port() -> int:
    import socket

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def distributed_steps_per_second(episodes: int, record: bool, live: bool = False, authenticate: bool = True,
                                 writer: str = "inline", **overrides: object) -> tuple[float, int]:
    """Joint steps per second of the demo run, timed from the summary of its episode ``episodes // 4`` to its
    last: the same episodes every time (the seed is fixed), whenever the watcher's subscription matched.

    The stopwatch listens to /adrl/episode only until its start and to /adrl/run_end for its end: a reader
    of every summary costs the run a send and a wake-up at each episode's first step (adrl.names.RUN_END_TOPIC),
    which would be the benchmark's cost, not the system's. ``writer``: where the environment writes its recording
    (adrl/logs/writer_process.py: its own process, or ``inline`` in the environment's)."""
    os.environ[WRITER_VARIABLE] = writer  # the launched nodes inherit it
    node = rclpy.create_node("bench_watch")
    stamps: list[tuple[float, int]] = []

    def on_summary(summary: EpisodeSummary) -> None:
        if summary.episode >= episodes // 4 and not stamps:
            stamps.append((time.perf_counter(), summary.steps))

    def on_run_end(summary: EpisodeSummary) -> None:
        stamps.append((time.perf_counter(), summary.steps))

    watching = node.create_subscription(EpisodeSummary, EPISODE_TOPIC, on_summary, qos.STEP)
    node.create_subscription(EpisodeSummary, RUN_END_TOPIC, on_run_end, qos.LATCHED)
    executor = make_executor()  # the nodes' executor: a wait-set executor cost the run ~8% of a core here
    executor.add_node(node)
    stop = threading.Event()

    def spin() -> None:
        nonlocal watching
        while not stop.is_set():
            executor.spin_once(0.05)
            if stamps and watching is not None:  # the start is stamped: stop hearing every episode
                node.destroy_subscription(watching)
                watching = None

    spinner = threading.Thread(target=spin, daemon=True)
    spinner.start()
    config = LaunchConfig.load(ROOT / "launch" / "box_pushing.yaml")
    config = dataclasses.replace(config, episodes=episodes, record=record,
                                 domain_id=int(os.environ["ROS_DOMAIN_ID"]), **overrides)
    port = free_port()
    viewer = threading.Thread(target=watch_live, args=(port, stop), daemon=True)
    if live:
        viewer.start()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            launch(config, Path(tmp), env_overrides={"foxglove": f"127.0.0.1:{port}"} if live else None,
                   authenticate=authenticate)
    finally:
        stop.set()
        spinner.join()
        if live:
            viewer.join()
        executor.shutdown()
        node.destroy_node()
    if len(stamps) != 2:
        raise RuntimeError(f"the stopwatch got {len(stamps)} of its 2 stamps (episode {episodes // 4}, the run's end)")
    (t0, s0), (t1, s1) = stamps
    return (s1 - s0) / (t1 - t0), s1 - s0


def _timed_calls(name: str, calls: int, new_executor) -> float:  # type: ignore[no-untyped-def]
    """Seconds per call for one executor set-up, on a fresh node and client."""
    node = rclpy.create_node(f"bench_{name}")
    client = node.create_client(CostBatch, COST_BATCH_SERVICE)
    if not client.wait_for_service(timeout_sec=20):
        raise RuntimeError("the oracle service did not come up")
    request = CostBatch.Request(dim=2, from_states=[1, 1], to_states=[3, 2])
    executor = new_executor()
    if executor is not None:
        executor.add_node(node)
    try:
        started = time.perf_counter()
        for _ in range(calls):
            future = client.call_async(request)
            if executor is None:
                rclpy.spin_until_future_complete(node, future, timeout_sec=5)
            else:
                executor.spin_until_future_complete(future, timeout_sec=5)
            if not future.done():
                raise RuntimeError(f"{name}: a call timed out")
        return (time.perf_counter() - started) / calls
    finally:
        if executor is not None:
            executor.remove_node(node)
            executor.shutdown()
        node.destroy_node()


def service_round_trips(calls: int) -> dict[str, float]:
    """Milliseconds per cost query with different client set-ups."""
    from adrl_agent_node.oracle_client import OracleClient
    from rclpy.experimental.events_executor import EventsExecutor

    oracle = subprocess.Popen([str(BIN / "oracle_node"), "--ros-args", "-p", "map:=box9"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    results: dict[str, float] = {}
    try:
        results["global executor, spin_until_future_complete per call"] = _timed_calls("global", calls, lambda: None)
        results["one SingleThreadedExecutor, node added once"] = _timed_calls("single", calls, SingleThreadedExecutor)
        results["EventsExecutor (experimental)"] = _timed_calls("events", calls, EventsExecutor)
        client = OracleClient("bench_oracle_client")
        client.wait(20)
        started = time.perf_counter()
        for i in range(calls):
            client.query([((1, 1), (3, 2 + i % 2))])
        results["adrl OracleClient (executor thread, call_async + event)"] = (time.perf_counter() - started) / calls
        client.close()
    finally:
        stop_process(oracle)
    return {k: v * 1000 for k, v in results.items()}


def idle_comparison(episodes: int, rounds: int, repeats: int) -> None:
    """The ceiling and the plain run with the usual idle states and with the low-latency request, in turn."""
    figures: dict[bool, list[tuple[float, float]]] = {False: [], True: []}
    for repeat in range(repeats):
        for held in (False, True) if repeat % 2 == 0 else (True, False):
            with cpu_latency_request(held) as said:
                if said is not None and "held" not in said:
                    raise SystemExit(said)
                figures[held].append((lockstep_ceiling(rounds),
                                      distributed_steps_per_second(episodes, record=False)[0]))
        print(f"repeat {repeat + 1}/{repeats}: " + "; ".join(
            f"{'low latency' if held else 'usual idle'}: ceiling {c:,.0f}/s, run {r:,.0f}/s ({100 * r / c:.0f}%)"
            for held, (c, r) in ((h, figures[h][-1]) for h in (False, True))), flush=True)
    print(f"{'median of ' + str(repeats) + ' repeats':<28}{'ceiling':>12}{'run':>12}{'run/ceiling':>13}")
    for held in (False, True):
        ceiling, run = (statistics.median(f[i] for f in figures[held]) for i in (0, 1))
        ratio = statistics.median(r / c for c, r in figures[held])
        print(f"{'low latency (request held)' if held else 'usual idle states':<28}{ceiling:>10,.0f}/s"
              f"{run:>10,.0f}/s{100 * ratio:>12.0f}%")


def auth_comparison(episodes: int, repeats: int) -> None:
    """The run with its key files and without, alternating (the order turns each repeat), side by side. Both
    without checkpoints: a run without keys cannot checkpoint (its checkpoints would carry no MAC), and their
    cost is bench_checkpoints.py's."""
    keyed, keyless = [], []
    for repeat in range(repeats):
        order = [True, False] if repeat % 2 == 0 else [False, True]
        rates = {authenticate: distributed_steps_per_second(episodes, record=False, authenticate=authenticate,
                                                            checkpoint_every=0)[0] for authenticate in order}
        keyed.append(rates[True])
        keyless.append(rates[False])
        print(f"repeat {repeat + 1}/{repeats}: with keys {keyed[-1]:,.0f} joint steps/s, without "
              f"{keyless[-1]:,.0f} joint steps/s ({100 * (1 - keyed[-1] / keyless[-1]):+.1f}%)", flush=True)
    cost = statistics.median(1 - k / u for k, u in zip(keyed, keyless, strict=True))
    print(f"distributed box pushing, 2 JAL-AD agents, {episodes} episodes: with authentication "
          f"{statistics.median(keyed):,.0f} joint steps/s, without {statistics.median(keyless):,.0f} joint steps/s: "
          f"{100 * cost:+.1f}% slower (median of {repeats} per-repeat ratios; target <= 3%)")
    print("what the tags cost per message (each alone):")
    print_costs()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=400, help="episodes of the distributed run (default 400)")
    parser.add_argument("--rounds", type=int, default=10000,
                        help="pub/sub round trips and lockstep steps of the ceiling (default 10000: a few seconds "
                             "each, like the runs they are compared with)")
    parser.add_argument("--calls", type=int, default=200, help="service calls per set-up (default 200)")
    parser.add_argument("--repeats", type=int, default=3, help="plain/recorded run pairs (default 3)")
    parser.add_argument("--only", choices=("pubsub", "distributed", "services", "idle", "auth"),
                        help="run one part only")
    parser.add_argument("--low-latency", action="store_true", help="hold the CPU wake-up latency request throughout")
    args = parser.parse_args()
    with cpu_latency_request(args.low_latency) as said:
        if said is not None:
            print(said, flush=True)
        measure(args)


def measure(args: argparse.Namespace) -> None:
    """The parts ``args`` ask for, in one ROS context."""
    rclpy.init()
    try:
        if args.only == "idle":
            idle_comparison(args.episodes, args.rounds, args.repeats)
            return
        if args.only == "auth":
            auth_comparison(args.episodes, args.repeats)
            return
        if args.only == "services":
            for name, ms in service_round_trips(args.calls).items():
                print(f"cost service round trip, {name}: {ms:.3f} ms")
            return
        if args.only == "pubsub":
            bound = pubsub_round_trips(args.rounds)
            print(f"raw rclpy pub/sub round trips (2 processes, Int64, reliable): {bound:,.0f}/s "
                  f"({1000 / bound:.3f} ms each)")
            return
        bounds, ceilings, plain_rates, recorded_rates, live_rates, process_rates = [], [], [], [], [], []
        variants = [("plain", dict(record=False)), ("recorded", dict(record=True)),
                    ("live", dict(record=True, live=True)), ("process", dict(record=True, writer="process"))]
        for repeat in range(args.repeats):
            bounds.append(pubsub_round_trips(args.rounds))
            ceilings.append(lockstep_ceiling(args.rounds))
            rates = {}
            turn = repeat % len(variants)
            for name, kwargs in variants[turn:] + variants[:turn]:
                rates[name], steps = distributed_steps_per_second(args.episodes, **kwargs)
            plain_rates.append(rates["plain"])
            recorded_rates.append(rates["recorded"])
            live_rates.append(rates["live"])
            process_rates.append(rates["process"])
            print(f"repeat {repeat + 1}/{args.repeats}: bound {bounds[-1]:,.0f}/s, ceiling {ceilings[-1]:,.0f}/s, "
                  f"run {plain_rates[-1]:,.0f}/s ({100 * plain_rates[-1] / bounds[-1]:.0f}% of the bound, "
                  f"{100 * plain_rates[-1] / ceilings[-1]:.0f}% of the ceiling), "
                  f"recorded {recorded_rates[-1]:,.0f}/s (by a writer process {process_rates[-1]:,.0f}/s), "
                  f"recorded + live viewer {live_rates[-1]:,.0f}/s", flush=True)
        bound, plain = (statistics.median(v) for v in (bounds, plain_rates))
        recording_cost = statistics.median(1 - r / p for r, p in zip(recorded_rates, plain_rates, strict=False))
        live_cost = statistics.median(1 - r / p for r, p in zip(live_rates, plain_rates, strict=False))
        ratio = statistics.median(p / b for p, b in zip(plain_rates, bounds, strict=False))
        ceiling_ratio = statistics.median(c / b for c, b in zip(ceilings, bounds, strict=False))
        of_ceiling = statistics.median(p / c for p, c in zip(plain_rates, ceilings, strict=False))
        print(f"raw rclpy pub/sub round trips (2 processes, Int64, reliable): {bound:,.0f}/s "
              f"({1000 / bound:.3f} ms each; median of {args.repeats})")
        print(f"lockstep transport ceiling (same message types, QoS, executor; 2 agents answering at once): "
              f"{statistics.median(ceilings):,.0f} steps/s = {100 * ceiling_ratio:.0f}% of the round-trip rate")
        print(f"distributed box pushing, 2 JAL-AD agents (4 processes): {plain:,.0f} joint steps/s "
              f"(median of {args.repeats} runs of {steps} steps) = {100 * ratio:.0f}% of the round-trip rate "
              f"measured before each run (target >= 60%), {100 * of_ceiling:.0f}% of the ceiling measured "
              f"in the same repeat (median of the per-repeat ratios; issue #19's target >= 85%)")
        print(f"  the same runs while recording to MCAP: {statistics.median(recorded_rates):,.0f} joint steps/s, "
              f"{100 * recording_cost:+.1f}% slower (median of the per-repeat ratios; target <= 5%)")
        process_cost = statistics.median(1 - r / p for r, p in zip(process_rates, plain_rates, strict=False))
        print(f"  the same, the recording written by a writer process (ADRL_RECORDING_WRITER=process): "
              f"{statistics.median(process_rates):,.0f} joint steps/s, {100 * process_cost:+.1f}% slower")
        print(f"  recording and served live to one Foxglove viewer subscribed to every topic: "
              f"{statistics.median(live_rates):,.0f} joint steps/s, {100 * live_cost:+.1f}% slower")
        if args.only == "distributed":
            return
        for name, ms in service_round_trips(args.calls).items():
            print(f"cost service round trip, {name}: {ms:.3f} ms")
    finally:
        rclpy.shutdown()


if __name__ == "__main__":
    main()
