"""The environment of a continuous navigation run in the step protocol: a plane and its task, stepped one joint
action at a time (what adrl/worlds/environment.py's ``Environment`` is for tiles).

The step protocol's environment side (adrl/protocol/env_side.py) drives it from the agents' answers, in-process
(``ReadableRun``, learner.py) and in the environment node alike. It moves the robot by the moves' rule with the
shapely oracle (world.move), keeps the ledger of what each state offers (world.ActionLibrary: the headings and
the discoveries of the state's region, or of the whole plane), grown by the discoveries the agents report, and
the figures of merit, counted as the compiled run counts them (kernel.py; tests hold the two equal).
"""

from __future__ import annotations

from collections.abc import Sequence

from ..errors import ProtocolError
from ..worlds.environment import Discovery, EpisodeMetrics, StateObservation
from ..worlds.greedy import Rollout
from ..worlds.slip import Outcome
from .moves import point_key
from .oracle import SegmentOracle
from .plane import Plane, Point
from .plane_task import Component, JointAction, PlaneTask
from .world import ActionLibrary, move


class PlaneEnvironment:
    """One robot on ``plane``: an episode starts at the start point and ends when a move enters the goal disc
    (terminal) or after ``max_decisions`` decisions (truncated); reward 1 on reaching the goal, else 0."""

    rollouts = 1
    """Rollouts per greedy evaluation: moves on a plane are deterministic."""

    def __init__(self, plane: Plane, task: PlaneTask, max_decisions: int, everywhere: bool = False) -> None:
        self.plane, self.task, self.max_decisions = plane, task, max_decisions
        self.oracle = SegmentOracle(plane)
        self.library = ActionLibrary(plane, everywhere)
        """The ledger: what each state offers (``everywhere``: a discovery applies on the whole plane)."""
        self.episode = -1
        self.state: Point = plane.start
        self.metrics = EpisodeMetrics(-1)
        self.total_steps = 0
        self.last_distance = 0.0
        self.last_intended: Point = plane.start
        self._reached = False
        self._pending: list[Discovery] = []

    def reset(self) -> StateObservation:
        """Start the next episode; relays discoveries reported since the last step."""
        self.episode += 1
        self.state = self.last_intended = self.plane.start
        self._reached = False
        self.metrics = EpisodeMetrics(self.episode)
        return self._observe(0.0, False, False)

    def check_component(self, agent: int, component: Component, granted: Sequence[Discovery] = (),
                        state: Point | None = None) -> None:
        """Refuse a displacement that is not one of the agent's actions at ``state`` (default: the current one),
        nor in ``granted`` (discoveries reported with the same answer, not yet in the ledger, found in the
        state's region)."""
        at = self.state if state is None else state
        own, region = self.library.actions(at), self.library.region(at)
        if component not in own and not any(self.library.region(d.state) == region and d.joint[agent] == component
                                            for d in granted):
            raise ProtocolError(f"action {list(component)} of agent {agent} is not one of its {len(own)} actions at "
                                f"{list(at)} (the {self.plane.headings} headings and the discoveries offered there)")

    def step(self, joint: JointAction) -> StateObservation:
        """Execute a joint action chosen at the current state (checked by the step protocol)."""
        m = self.metrics
        m.decisions += 1
        m.sample_complexity += self.library.size(self.state)
        outcome = move(self.oracle, self.state, joint[0])  # type: ignore[arg-type]
        self.state = self.last_intended = outcome.point
        self.last_distance, self._reached = outcome.distance, outcome.reached
        reward = 1.0 if outcome.reached else 0.0
        m.path_length += outcome.distance
        m.episode_return += reward
        self.total_steps += 1
        truncated = not outcome.reached and m.decisions >= self.max_decisions
        return self._observe(reward, outcome.reached, truncated)

    def rollout_move(self, state: Point, joint: JointAction) -> Outcome:
        """A greedy rollout's step: the move, changing nothing."""
        outcome = move(self.oracle, state, joint[0])  # type: ignore[arg-type]
        return Outcome(outcome.point, outcome.point, 1.0 if outcome.reached else 0.0, outcome.distance)  # type: ignore[arg-type]

    def at_goal(self, outcome: Outcome) -> bool:
        """Whether a rollout's move entered the goal disc: the one move paid 1."""
        return outcome.reward == 1.0

    def new_rollout(self) -> Rollout:
        """A greedy rollout from the start: points the same to a micrometre are one (``point_key``)."""
        return Rollout(self.plane.start, self.plane.goal, self.max_decisions, True, key=lambda p: point_key(*p))  # type: ignore[arg-type]

    def off_map(self, state: Sequence[float]) -> str | None:
        return self.task.off_map(state)

    def feasible_discovery(self, state: Point, joint: JointAction) -> bool:
        """Whether a reported discovery at ``state`` is a move: not zero, and feasible for the oracle."""
        dx, dy = joint[0]
        return point_key(dx, dy) != 0 and self.oracle.feasible(state, (state[0] + dx, state[1] + dy))

    def report(self, discoveries: list[Discovery]) -> None:
        """Take the agents' discoveries: grow the ledger and relay them at the next step."""
        for discovery in discoveries:
            self.library.add(discovery.state, discovery.joint[0])  # type: ignore[arg-type]
            self._pending.append(discovery)

    def end_episode(self) -> EpisodeMetrics:
        m = self.metrics
        m.truncated = not self._reached
        m.new_actions = self.library.total
        m.steps = self.total_steps
        return m

    def _observe(self, reward: float, terminal: bool, truncated: bool) -> StateObservation:
        relay, self._pending = tuple(self._pending), []
        return StateObservation(self.episode, self.metrics.decisions, self.state, reward, terminal, truncated, relay)  # type: ignore[arg-type]
