"""A caching client of the cost-oracle service, callable like the core's CostOracle.

The first answer for any pair comes from the service; the oracle is
deterministic, so answers are cached. The client runs on its own node and
executor thread, so the learner can call it synchronously from inside a
subscription callback of the agent node. With the key the agent shares with the
oracle, every question carries a fresh challenge and only an answer with the
oracle's tag over it is taken (adrl/auth/tags.py); any other is counted and
waited past, so a forger cannot hide or invent feasible moves.
"""

from __future__ import annotations

import math
import secrets
import threading
from typing import Any

from adrl_ros.checked_client import check_answers
from adrl_ros.lifecycle import StopRequest, wait_until
from adrl_ros.service_calls import call_patiently
from adrl_ros.startup import Stopped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.task import Future

from adrl.auth import NONCE_LENGTH, cost_tag_problem
from adrl.errors import AdrlError
from adrl.geometry import State
from adrl.names import COST_BATCH_SERVICE, PLANE_COST_BATCH_SERVICE
from adrl_interfaces.srv import CostBatch, PlaneCostBatch


class OracleUnavailable(AdrlError):
    """The cost-oracle service did not answer in time."""


class OracleClient:
    """c(s, s') over ROS, with a cache; call ``close`` when done."""

    def __init__(self, name: str, agent_id: str = "", key: bytes | None = None, rejections: Any = None,
                 timeout: float = 10.0, stop: StopRequest | None = None) -> None:
        self.node = Node(name)
        self.agent_id, self.key, self.rejections = agent_id, key, rejections
        """Who asks, the key it shares with the oracle (None: untagged answers are taken) and where refused
        answers are counted (a RejectionCounter)."""
        self.timeout = timeout
        self.stop = stop
        """A stop request ends a wait for an answer at once (Stopped)."""
        self._kinds = {False: (CostBatch, "i"), True: (PlaneCostBatch, "d")}
        """The service type and the tag's packing of states: tile corners, or a continuous task's points."""
        self._clients = {plane: self.node.create_client(kind, COST_BATCH_SERVICE if not plane else
                                                        PLANE_COST_BATCH_SERVICE) for plane, (kind, _) in self._kinds.items()}
        self._plane = False
        self._client = self._clients[False]
        self._asked: Any = None
        """The question being asked (one at a time): its challenge is what the answer's tag must cover."""
        if key is not None:
            for client in self._clients.values():
                check_answers(client, self._check, self._refused)
        self._executor = SingleThreadedExecutor()  # thread-safe hand-off of call_async; the EventsExecutor is not
        self._executor.add_node(self.node)
        self._closing = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()
        self._cache: dict[tuple[State, State], float] = {}
        self.service_calls = 0
        self.retries = 0

    def on_plane(self) -> None:
        """Ask for a continuous task's costs from now on (points in metres: PlaneCostBatch); registration says so."""
        self._plane, self._client = True, self._clients[True]

    def wait(self, timeout: float) -> None:
        if not wait_until(lambda t: self._client.wait_for_service(timeout_sec=t), timeout, self.stop):
            if self.stop is not None and self.stop.requested:
                raise Stopped(self.stop.reason or "stopped")
            raise OracleUnavailable(f"cost oracle service {COST_BATCH_SERVICE} not available after {timeout} s")

    def __call__(self, start: State, end: State) -> float:
        key = (start, end) if start <= end else (end, start)
        cost = self._cache.get(key)
        if cost is None:
            (cost,) = self.query([key])
        return cost

    def query(self, pairs: list[tuple[State, State]]) -> list[float]:
        """Ask the service for several pairs in one call, and cache the answers."""
        request = self._kinds[self._plane][0].Request(dim=2, from_states=[v for a, _ in pairs for v in a],
                                                      to_states=[v for _, b in pairs for v in b])
        if self.key is not None:
            request.agent_id, request.challenge = self.agent_id, list(secrets.token_bytes(NONCE_LENGTH))
        response = self._call(request)
        costs = list(response.costs)
        if len(costs) != len(pairs) or any(c != c or c < 0 for c in costs):
            raise OracleUnavailable(f"cost oracle answered {costs!r} for {len(pairs)} pairs")
        self.service_calls += 1
        for (a, b), cost in zip(pairs, costs, strict=False):
            self._cache[(a, b) if a <= b else (b, a)] = cost if math.isfinite(cost) else math.inf
        return costs

    def _check(self, response: Any) -> str | None:
        asked = self._asked
        if asked is None or self.key is None:
            return "unasked"
        return cost_tag_problem(self.key, bytes(response.tag), self.agent_id, bytes(asked.challenge), asked.dim,
                                list(asked.from_states), list(asked.to_states), list(response.costs),
                                self._kinds[self._plane][1])

    def _refused(self, problem: str, response: Any) -> None:
        if self.rejections is not None:
            self.rejections.reject(f"cost_{problem}", f"a cost answer without the oracle's tag for agent "
                                   f"{self.agent_id!r}: {list(response.costs)}")

    def _call(self, request: Any) -> Any:
        """One answer, asking again when one is overdue (adrl_ros.service_calls); queries are pure."""
        def wait_done(future: Future, slice_: float) -> bool:  # the executor thread completes the future
            if future.done():
                return True
            done = threading.Event()
            future.add_done_callback(lambda _: done.set())
            return done.wait(slice_)

        self._asked = request
        response, retries = call_patiently(self._client, request, self.timeout, self.stop, wait_done)
        self.retries += retries
        if response is not None:
            return response
        if self.stop is not None and self.stop.requested:
            raise Stopped(self.stop.reason or "stopped")  # the oracle may be gone already
        raise OracleUnavailable(f"cost oracle did not answer within {self.timeout} s")

    def _spin(self) -> None:
        while not self._closing.is_set():
            self._executor.spin_once(timeout_sec=0.1)

    def close(self) -> None:
        """Stop the executor thread, then the executor, then the node (a live thread at exit aborts the
        process, and an executor shut down under a spinning thread fails in that thread)."""
        self._closing.set()
        self._thread.join(timeout=2.0)
        self._executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
