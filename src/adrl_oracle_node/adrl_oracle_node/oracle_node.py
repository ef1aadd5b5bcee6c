"""The cost oracle c(s, s') as ROS 2 services: one query, or a batch of them.

Given the run's ``episodes``, it leaves (exit 0) once the environment reports the last
one, so a host that serves only the oracle ends with the run (``adrl launch --only oracle``).
"""

from __future__ import annotations

import math
from typing import Any

from adrl_ros.environment import ensure_ros_environment

ensure_ros_environment()

from adrl_ros.diagnostics import RejectionCounter  # noqa: E402
from adrl_ros.executors import spin_until_shutdown  # noqa: E402
from adrl_ros.lifecycle import STOPPED_EXIT_CODE, StopRequest  # noqa: E402
from adrl_ros.params import declare_config  # noqa: E402
from adrl_ros.startup import run_node  # noqa: E402
from rclpy.node import Node  # noqa: E402

from adrl.auth import ORACLE, agent_party, cost_tag, read_keys  # noqa: E402
from adrl.continuous.oracle import SegmentOracle  # noqa: E402
from adrl.geometry import CostOracle  # noqa: E402
from adrl.maps import resolve_map  # noqa: E402
from adrl.names import COST_BATCH_SERVICE, COST_SERVICE, PLANE_COST_BATCH_SERVICE, RUN_END_TOPIC  # noqa: E402
from adrl.runtime.node_configs import RANGES, OracleNodeConfig  # noqa: E402
from adrl_interfaces.msg import EpisodeSummary  # noqa: E402
from adrl_interfaces.srv import Cost, CostBatch, PlaneCostBatch  # noqa: E402
from adrl_ros import qos  # noqa: E402


def check_state(values: list[int]) -> tuple[int, int]:
    """A state from a request, or ValueError naming what is accepted.

    Only the shape is checked: a corner off the map is a fair question, and the
    core's c(s, s') answers it (+inf), as it does in-process (adrl.geometry).
    """
    if len(values) != 2:
        raise ValueError(f"a state has 2 coordinates (x, y), got {len(values)}: {values}")
    return int(values[0]), int(values[1])


class OracleNode(Node):
    """Answers c(s, s') for the configured map; deterministic, so clients may cache."""

    def __init__(self) -> None:
        super().__init__("adrl_oracle")
        self.config = declare_config(self, OracleNodeConfig, RANGES[OracleNodeConfig])
        self.tile_map = resolve_map(self.config.map)
        self.oracle = CostOracle(self.tile_map)
        self.keys = read_keys(self.config.key_file, ORACLE) if self.config.key_file else None
        """The keys the oracle shares with each agent: it tags its answers to each (adrl/auth/tags.py)."""
        self.rejections = RejectionCounter(self)
        self.create_service(Cost, COST_SERVICE, self.cost_callback)
        self.create_service(CostBatch, COST_BATCH_SERVICE, self.cost_batch_callback)
        self.segments = SegmentOracle(self.config.plane(self.tile_map)) if self.config.continuous else None
        """A continuous task's c(p, q): the swept segment against the obstacles (adrl/continuous/oracle.py)."""
        if self.segments is not None:
            self.create_service(PlaneCostBatch, PLANE_COST_BATCH_SERVICE, self.plane_cost_batch_callback)
        self.run_over = False
        if self.config.episodes:
            self.create_subscription(EpisodeSummary, RUN_END_TOPIC, self.run_end_callback, qos.LATCHED)
        self.get_logger().info(f"serving c(s, s') on {COST_SERVICE} for map {self.tile_map.name}")

    def run_end_callback(self, summary: EpisodeSummary) -> None:
        """The environment's last summary (adrl.names.RUN_END_TOPIC), not one per episode: the oracle would
        otherwise cost the run a send and a wake-up at every episode's first step."""
        if summary.episode + 1 >= self.config.episodes:
            self.get_logger().info(f"the environment finished episode {summary.episode + 1} of "
                                   f"{self.config.episodes}: the run is over")
            self.run_over = True

    def cost_callback(self, request: Cost.Request, response: Cost.Response) -> Cost.Response:
        try:
            cost = self.oracle(check_state(list(request.from_state)), check_state(list(request.to_state)))
        except ValueError as err:
            self.rejections.reject("bad_state", str(err))
            cost = math.inf
        response.cost, response.feasible = cost, math.isfinite(cost)
        return response

    def cost_batch_callback(self, request: CostBatch.Request, response: CostBatch.Response) -> CostBatch.Response:
        return self._answer(request, response, self.oracle, "i")

    def plane_cost_batch_callback(self, request: PlaneCostBatch.Request,
                                  response: PlaneCostBatch.Response) -> PlaneCostBatch.Response:
        starts, ends = list(request.from_states), list(request.to_states)
        if not all(math.isfinite(v) for v in starts + ends):
            self.rejections.reject("bad_batch", f"a point's coordinates are finite numbers, got {starts} -> {ends}")
            return response
        assert self.segments is not None
        return self._answer(request, response, self.segments, "d")

    def _answer(self, request: Any, response: Any, cost: Any, code: str) -> Any:
        """The costs of a batch, tagged for the agent that asks (``code``: how its states pack, adrl/auth/tags.py)."""
        starts, ends = list(request.from_states), list(request.to_states)
        if request.dim != 2 or len(starts) != len(ends) or len(starts) % 2:
            self.rejections.reject(
                "bad_batch", f"dim must be 2 and both state lists of equal even length, got dim={request.dim}, "
                f"{len(starts)} and {len(ends)} values")
            return response
        costs = [cost((starts[i], starts[i + 1]), (ends[i], ends[i + 1])) for i in range(0, len(starts), 2)]
        response.costs = costs
        key = self.keys.peers.get(agent_party(request.agent_id)) if self.keys is not None else None
        if key is not None:  # an agent of the run asks: the answer is tagged for it alone
            response.tag = list(cost_tag(key, request.agent_id, bytes(request.challenge), request.dim, starts, ends,
                                         costs, code))
        return response


def main(args: list[str] | None = None) -> None:
    def serve(node: OracleNode, stop: StopRequest) -> int:
        """Until the run is over (or, with episodes=0, until stopped)."""
        spin_until_shutdown(node, stop, until=lambda: node.run_over)
        return STOPPED_EXIT_CODE if stop.requested else 0

    run_node("adrl_oracle", lambda stop: OracleNode(), serve, args)


if __name__ == "__main__":
    main()
