"""The environment of both runtimes: steps a world and keeps the figures of merit.

The in-process runner and the ROS environment node drive this same object, so
the two paths cannot differ in anything but transport.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from ..errors import ProtocolError
from ..geometry import CostOracle, State
from ..maps import TileMap
from ..rng import RandomStream, env_seeds
from .action_sets import ActionSets
from .greedy import NOT_EVALUATED, Rollout
from .slip import GREEDY_ROLLOUTS, NO_SLIP, Outcome, Slip, slipped
from .tasks import Component, JointAction, Task, duration

Move = Callable[[State, JointAction], "tuple[State, float, float]"]
"""(state, joint action) -> (next state, reward, distance moved): ``Environment.transition``'s answer."""


class Discovery(NamedTuple):
    """A joint action a_{s1 s3} that passed the discovery test."""

    agent: int
    episode: int
    step: int
    state: State
    joint: JointAction


class StateObservation(NamedTuple):
    """What every agent is told at one step (the StepState message)."""

    episode: int
    step: int
    state: State
    reward: float
    terminal: bool
    truncated: bool
    discoveries: tuple[Discovery, ...]
    greedy: bool = False
    """A state of a greedy rollout (adrl/worlds/greedy.py): answer with the greedy component, learn nothing."""


MAX_DECISIONS = 1000
"""The episode cap on decisions when none is given: ExperimentConfig, the launch file's world (and from it the
env node) take it."""


@dataclass
class EpisodeMetrics:
    """The per-episode figures of merit (docs/design.md and docs/results.md)."""

    episode: int
    path_length: float = 0.0
    decisions: int = 0
    sample_complexity: int = 0
    new_actions: int = 0
    episode_return: float = 0.0
    steps: int = 0
    truncated: bool = False
    greedy_path_length: float = 0.0
    """The greedy rollout after this episode: its path length (0 without one; adrl/worlds/greedy.py)."""
    greedy_reached: int = NOT_EVALUATED
    """-1: no rollout after this episode; 0: the rollout did not reach the goal; 1: it did (under noise: any
    of the evaluation's rollouts did, and ``greedy_path_length`` is the mean of those)."""
    greedy_success: float = float(NOT_EVALUATED)
    """The fraction of the evaluation's rollouts that reached the goal (-1: no evaluation after this episode)."""

    def as_row(self) -> dict[str, float | int | bool]:
        return {name: getattr(self, name) for name in METRIC_FIELDS}


METRIC_FIELDS: tuple[str, ...] = (
    "episode", "path_length", "decisions", "sample_complexity", "new_actions",
    "episode_return", "steps", "truncated", "greedy_path_length", "greedy_reached", "greedy_success",
)
METRIC_TYPES: dict[str, type] = {
    f.name: {"int": int, "float": float, "bool": bool}[str(f.type)] for f in dataclasses.fields(EpisodeMetrics)
}
"""Each metric's Python type, from the dataclass: how a table column or an array cell reads back."""


def array_metric_rows(table: np.ndarray) -> list[tuple[Any, ...]]:
    """A compiled run's episodes x METRIC_FIELDS float array as the runner's rows, each value of its metric's
    type. Column by column through numpy: a Python conversion per cell cost ~3 us an episode, as much as a
    short episode's learning in the navigation kernel (docs/performance.md, "In-process speed")."""
    columns = []
    for i, name in enumerate(METRIC_FIELDS):
        kind, column = METRIC_TYPES[name], table[:, i]
        columns.append((column.astype(np.int64) if kind is int else column != 0 if kind is bool else column).tolist())
    return list(zip(*columns, strict=True))


@dataclass
class Environment:
    """A tile map, a task and the cost oracle, stepped one joint action at a time.

    Episode: starts at the map's start corner; ends when the goal corner is
    reached (terminal) or after ``max_decisions`` joint actions (truncated).
    Reward: ``Task.blocked_reward`` for an infeasible joint action (nothing
    moves), 1 for the action that reaches the goal, 0 otherwise. Under a
    ``slip`` a decision may end elsewhere than it aimed (adrl/worlds/slip.py):
    all of this then holds of where it really ended.
    """

    tile_map: TileMap
    task: Task
    max_decisions: int
    slip: Slip = NO_SLIP
    """The run's noise, its model resolved (``slip.check_slip``); none by default."""
    seed: np.random.SeedSequence | None = None
    """The run's seed: the environment's own streams (``rng.env_seeds``) come from it. Needed under noise."""
    greedy_rollouts: int = GREEDY_ROLLOUTS
    """Rollouts per greedy evaluation under noise (one without: it is deterministic)."""
    oracle: CostOracle = field(init=False)
    """c(s, s') of this world: whether a joint action or a reported discovery is feasible."""
    sets: ActionSets = field(init=False)
    episode: int = field(init=False, default=-1)
    state: State = field(init=False)
    metrics: EpisodeMetrics = field(init=False)
    total_steps: int = field(init=False, default=0)
    last_distance: float = field(init=False, default=0.0)
    """Distance moved by the last step (0 when blocked or not moving)."""
    _pending: list[Discovery] = field(init=False, default_factory=list)
    compiled_move: Callable[[TileMap, Task], Move | None] | None = None
    """Builds the compiled move the in-process kernel uses (``adrl.kernels.move.CompiledMove``,
    handed in by ``adrl.learners.registry.build_environment`` for the compiled engine), or gives None for a
    task it does not cover; None: the readable code of ``transition`` below. Same numbers."""
    move: Move | None = field(init=False, default=None)
    last_intended: State = field(init=False)
    """Where the last step aimed (its end without a slip): the intended end beside the reached ``state``."""
    streams: tuple[RandomStream, RandomStream] | None = field(init=False, default=None)
    """The slip streams of the learning steps and of the greedy rollouts (None without noise: no draws)."""

    def __post_init__(self) -> None:
        self.oracle = CostOracle(self.tile_map)
        self.sets = ActionSets(self.task)
        self.state = self.last_intended = self.tile_map.start
        self.move = self._compiled_move()
        if self.slip.on:
            if self.seed is None:
                raise ValueError("an Environment with a slip needs the run's seed for its slip streams")
            learning, greedy = env_seeds(self.seed)
            self.streams = (RandomStream(learning), RandomStream(greedy))

    @property
    def rollouts(self) -> int:
        """Rollouts per greedy evaluation: several under noise, one without."""
        return self.greedy_rollouts if self.slip.on else 1

    def _compiled_move(self) -> Move | None:
        return self.compiled_move(self.tile_map, self.task) if self.compiled_move is not None else None

    def __getstate__(self) -> dict[str, Any]:
        """Pickled (checkpoints) without the compiled move, whose numba handles do not pickle; built again."""
        return {**self.__dict__, "move": None}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self.move = self._compiled_move()

    def reset(self) -> StateObservation:
        """Start the next episode; relays discoveries reported since the last step."""
        self.episode += 1
        self.state = self.tile_map.start
        self.metrics = EpisodeMetrics(self.episode)
        return self._observe(0.0, terminal=False, truncated=False)

    def check_component(self, agent: int, component: Component, granted: Sequence[Discovery] = (),
                        state: State | None = None) -> None:
        """Refuse a component that is not in the agent's set at ``state`` (default: the current one), nor in
        ``granted`` (discoveries reported with the same answer, not yet in the ledger)."""
        if not 0 <= agent < self.task.num_agents:
            raise ProtocolError(f"agent index {agent} is unknown; this run has agents 0..{self.task.num_agents - 1}")
        at = self.state if state is None else state
        own = self.sets.get(at)[agent]
        if component not in own and not any(d.state == at and d.joint[agent] == component for d in granted):
            raise ProtocolError(
                f"action {list(component)} of agent {agent} is not in its set at state {at}; "
                f"accepted are {[list(c) for c in own]}"
            )

    def step(self, joint: JointAction) -> StateObservation:
        """Execute a joint action chosen at the current state (checked by the step protocol, which
        is the only caller: adrl.protocol.env_side)."""
        m = self.metrics
        m.decisions += 1
        m.sample_complexity += self.sets.size(self.state)
        if self.streams is None:
            self.state, reward, self.last_distance = self.transition(self.state, joint)
            self.last_intended = self.state
        else:
            self.last_intended, self.state, reward, self.last_distance = slipped(
                self.slip, self.task, self.oracle, self.transition, self.state, joint, self.streams[0])
        m.path_length += self.last_distance
        m.episode_return += reward
        self.total_steps += 1
        terminal = self.state == self.tile_map.goal
        truncated = not terminal and m.decisions >= self.max_decisions
        return self._observe(reward, terminal, truncated)

    def transition(self, state: State, joint: JointAction) -> tuple[State, float, float]:
        """Where ``joint`` at ``state`` leads, its reward and the distance moved, changing nothing (``step``
        and the greedy rollouts use it)."""
        if self.move is not None:
            return self.move(state, joint)  # the compiled step (same numbers)
        dx, dy = self.task.displacement(joint)
        if (dx, dy) == (0, 0):
            return state, 0.0, 0.0
        target = (state[0] + dx, state[1] + dy)
        if math.isfinite(self.oracle(state, target)):
            return target, 1.0 if target == self.tile_map.goal else 0.0, duration((dx, dy))
        return state, self.task.blocked_reward, 0.0

    def rollout_move(self, state: State, joint: JointAction) -> Outcome:
        """A greedy rollout's step: ``transition``, under noise slipped with draws from the rollouts' own
        stream (so evaluating never changes what the learners see)."""
        if self.streams is None:
            reached, reward, distance = self.transition(state, joint)
            return Outcome(reached, reached, reward, distance)
        return slipped(self.slip, self.task, self.oracle, self.transition, state, joint, self.streams[1])

    def new_rollout(self) -> Rollout:
        """A greedy rollout from the start (the step protocol's, adrl/protocol/env_side.py)."""
        return Rollout(self.tile_map.start, self.tile_map.goal, self.max_decisions, not self.slip.on)

    def at_goal(self, outcome: Outcome) -> bool | None:
        """Whether a rollout's move ended at the goal, where its end alone does not say; None: it did when it is
        the goal corner (a continuous task's goal is a disc: adrl/continuous/environment.py)."""
        return None

    def off_map(self, state: Sequence[int]) -> str | None:
        """Why a reported state is not a corner of the map, or None."""
        if len(state) == 2 and 0 <= state[0] <= self.tile_map.width and 0 <= state[1] <= self.tile_map.height:
            return None
        return f"{list(state)} is not a map corner"

    def feasible_discovery(self, state: State, joint: JointAction) -> bool:
        """Whether a reported discovery at ``state`` is a move: not zero, and feasible for the oracle."""
        dx, dy = self.task.displacement(joint)
        return (dx, dy) != (0, 0) and math.isfinite(self.oracle(state, (state[0] + dx, state[1] + dy)))

    def report(self, discoveries: list[Discovery]) -> None:
        """Take the agents' discoveries: grow the ledger and relay them at the next step."""
        for discovery in discoveries:
            self.sets.add(discovery.state, discovery.joint)
            self._pending.append(discovery)

    def end_episode(self) -> EpisodeMetrics:
        """Close the episode's metrics (after the agents' final discoveries are reported)."""
        m = self.metrics
        m.truncated = self.state != self.tile_map.goal
        m.new_actions = self.sets.new_total
        m.steps = self.total_steps
        return m

    def _observe(self, reward: float, terminal: bool, truncated: bool) -> StateObservation:
        relay, self._pending = tuple(self._pending), []
        return StateObservation(
            self.episode, self.metrics.decisions, self.state, reward, terminal, truncated, relay
        )
