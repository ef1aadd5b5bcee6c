"""The pushing team on a continuous plane (task ``continuous-box-pushing``, the paper's section 6) as a PettingZoo
ParallelEnv, with action discovery inside it on the team's behalf (adrl/continuous/team.py).

``parallel_env(num_agents=2, map="box9", ...)``: agents ``agent_0`` ... ``agent_{n-1}`` (2..4) push a box, a disc
of ``robot_radius``, each with a force of one step length along x or along y, or not at all.

Observation (per agent): ``{"position": float64[2], "action_mask": int8[max_pushes]}``: the box's centre (x, y)
in metres of the map frame, and which of the agent's pushes are available there (also in ``info["action_mask"]``).
Action (per agent): an index into the agent's own push library (``env.library(agent)``), a growing list of pushes
(axis, count), count step lengths along x (axis 0) or y (axis 1): A0's five first (``team.PUSHES``: no push, +x,
-x, +y, -y), then the agent's discovered pushes in the order found; a slot keeps its number for good. Available
at a position are A0 and what discovery has added to the agent's set in its region (a square one step length
wide; with ``action_scope="everywhere"``, anywhere). A masked-out push counts as no push
(``info["invalid_action"]``).
The box moves by the sum of the team's pushes (adrl/continuous/moves.py: a move that meets the goal disc stops
where it enters it, one that is not feasible for the box's disc stays put). Reward, shared: 1 on reaching the goal
(terminated, for every agent), ``team.BLOCKED_REWARD`` (-1) when the pushes sum to a displacement and the box did
not move, else 0; truncated after ``max_decisions`` decisions.
Info (per agent): ``"duration"`` the joint displacement's length (gamma ** duration for SMDP discounting; 0 when
nobody pushes), ``"action_mask"``, ``"invalid_action"`` (this agent's push was masked out), ``"discovered"`` the
pushes added to this agent's set this step (a list of (axis, count)) and ``"dropped"`` the running total of
discoveries dropped because an agent's library held ``max_pushes`` pushes already.
Discovery (team_kernel.team_discover's rule): after each step the window s1 -> s2 -> s3 ending at the previous
state is tested, never the one ending at the goal (Algorithm 1). Each agent's part is ``team.combine`` of its two
pushes (not expressible: nothing); the parts' sum must make s3 - s1 (within ``moves.SAME_ACTION`` step lengths:
a blocked step does not), s1 -> s3 must be feasible, some agent's part must be new to its set at s1's region, and
with ``discovery="potential"`` the potential test must pass; then every agent's part joins its set there.
``reset(seed=...)`` starts afresh (nothing discovered); a reset without a seed keeps what was discovered.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from ..continuous.moves import SAME_ACTION, point_key
from ..continuous.oracle import SegmentOracle
from ..continuous.plane import GOAL_RADIUS, ROBOT_RADIUS, Point, plane_of
from ..continuous.tasks import TEAM_TASK, check_continuous_task
from ..continuous.team import BLOCKED_REWARD, NO_PUSH, PUSHES, combine
from ..continuous.world import ActionLibrary, move
from ..errors import ConfigError, ProtocolError
from ..maps import TileMap, potential
from ..worlds.discovery import passes_potential_test
from .continuous_navigation import _tile_map, _whole, check_options

Push = tuple[int, int]


def parallel_env(num_agents: int = 2, map: str | Path | TileMap = "box9", max_decisions: int = 1000,
                 discovery: str = "potential", delta: float = 0.1, gamma: float = 0.9, start_xy: Point | None = None,
                 goal_xy: Point | None = None, goal_radius: float = GOAL_RADIUS, robot_radius: float = ROBOT_RADIUS,
                 step_length: float | None = None, action_scope: str = "region", max_pushes: int = 16,
                 render_mode: str | None = None) -> ContinuousBoxPushingParallelEnv:
    return ContinuousBoxPushingParallelEnv(num_agents, map, max_decisions, discovery, delta, gamma, start_xy, goal_xy,
                                           goal_radius, robot_radius, step_length, action_scope, max_pushes,
                                           render_mode)


class ContinuousBoxPushingParallelEnv(ParallelEnv):
    """n agents pushing a box on a continuous plane, and action discovery (the module docstring says how)."""

    metadata: dict[str, Any] = {  # noqa: RUF012 - PettingZoo's class attribute
        "name": "adrl_continuous_box_pushing_v0", "render_modes": ["ansi"], "is_parallelizable": True}

    def __init__(self, num_agents: int = 2, map: str | Path | TileMap = "box9", max_decisions: int = 1000,
                 discovery: str = "potential", delta: float = 0.1, gamma: float = 0.9, start_xy: Point | None = None,
                 goal_xy: Point | None = None, goal_radius: float = GOAL_RADIUS, robot_radius: float = ROBOT_RADIUS,
                 step_length: float | None = None, action_scope: str = "region", max_pushes: int = 16,
                 render_mode: str | None = None) -> None:
        if not (isinstance(num_agents, (int, np.integer)) and not isinstance(num_agents, bool)):
            raise ConfigError(f"num_agents={num_agents!r} is not accepted; accepted is a whole number 2..4")
        check_continuous_task(TEAM_TASK, int(num_agents))
        check_options(discovery, action_scope, render_mode, self.metadata, max_decisions, gamma, delta)
        _whole("max_pushes", max_pushes, len(PUSHES))
        self.tile_map = _tile_map(map)
        self.plane = plane_of(self.tile_map, start_xy, goal_xy, goal_radius, robot_radius, step_length=step_length)
        self.oracle = SegmentOracle(self.plane)
        self.regions = ActionLibrary(self.plane, action_scope == "everywhere")
        """Only for its ``region``: the square (or, everywhere, the one region) a position's sets belong to."""
        self.n = int(num_agents)
        self.discovery, self.delta, self.gamma = discovery, float(delta), float(gamma)
        self.max_decisions, self.max_pushes = int(max_decisions), int(max_pushes)
        self.render_mode = render_mode
        self.possible_agents = [f"agent_{i}" for i in range(self.n)]
        self.agents: list[str] = []
        self._forget()
        self.position: Point = self.plane.start
        self.decisions = 0
        self._states: list[Point] = [self.position]
        self._pushes: list[list[Push]] = []
        """The pushes taken (a masked-out one as no push) at each state of the episode but the last."""

    def _forget(self) -> None:
        """Nothing discovered: every agent's library holds A0 alone."""
        self._libraries: list[list[Push]] = [list(PUSHES) for _ in range(self.n)]
        self._numbers: list[dict[Push, int]] = [{push: i for i, push in enumerate(PUSHES)} for _ in range(self.n)]
        self._found: dict[int, list[list[int]]] = {}
        """Per region, each agent's discovered library numbers there, in the order found (A0 is in every set)."""
        self.dropped = 0

    def library(self, agent: str) -> tuple[Push, ...]:
        """``agent``'s pushes by number (A0 first, then its discoveries in the order found)."""
        return tuple(self._libraries[self._agent(agent)])

    def index_of(self, agent: str, push: Push) -> int:
        """The number of ``push`` in ``agent``'s library; KeyError when it has none."""
        return self._numbers[self._agent(agent)][push]

    def action_mask(self, agent: str, position: Point | None = None) -> np.ndarray:
        """``agent``'s pushes available at ``position`` (default: the box's), as int8[max_pushes]."""
        return self._mask(self._agent(agent), self.position if position is None else position)

    @functools.cache  # noqa: B019 - PettingZoo's idiom: one space object per agent
    def action_space(self, agent: str) -> spaces.Discrete:
        return spaces.Discrete(self.max_pushes)

    @functools.cache  # noqa: B019
    def observation_space(self, agent: str) -> spaces.Dict:
        x0, y0, x1, y1 = self.plane.bounds
        return spaces.Dict({
            "position": spaces.Box(low=np.array([x0, y0]), high=np.array([x1, y1]), shape=(2,), dtype=np.float64),
            "action_mask": spaces.MultiBinary(self.max_pushes),
        })

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict, dict]:
        if seed is not None:  # a seeded reset starts afresh; the world itself has no chance
            self._forget()
        self.position = self.plane.start
        self.decisions = 0
        self._states = [self.position]
        self._pushes = []
        self.agents = list(self.possible_agents)
        observations = self._observations()
        return observations, {a: {"action_mask": observations[a]["action_mask"]} for a in self.agents}

    def step(self, actions: dict[str, int]) -> tuple[dict, dict, dict, dict, dict]:
        if not self.agents:
            raise ProtocolError("step() after the episode ended; accepted is a reset() first")
        pushes: list[Push] = []
        invalid: list[bool] = []
        for i, agent in enumerate(self.possible_agents):
            if agent not in actions:
                raise ProtocolError(f"actions={actions!r} has no action of {agent!r}; accepted is one per agent")
            index = int(actions[agent])
            if not 0 <= index < self.max_pushes:
                raise ProtocolError(f"{agent} action={actions[agent]!r} is out of range; accepted is a whole number "
                                    f"0..{self.max_pushes - 1}")
            available = bool(self._mask(i, self.position)[index])
            pushes.append(self._libraries[i][index] if available else NO_PUSH)
            invalid.append(not available)
        d = self._vector(pushes)
        outcome = move(self.oracle, self.position, d)
        pushed = d[0] != 0.0 or d[1] != 0.0
        reward = 1.0 if outcome.reached else (BLOCKED_REWARD if pushed and outcome.distance == 0.0 else 0.0)
        self.position = outcome.point
        self._states.append(outcome.point)
        self._pushes.append(pushes)
        self.decisions += 1
        found = self._discover()
        truncated = not outcome.reached and self.decisions >= self.max_decisions
        observations = self._observations()
        duration = math.hypot(d[0], d[1])
        agents = self.agents
        infos = {a: {"action_mask": observations[a]["action_mask"], "duration": duration, "invalid_action": invalid[i],
                     "discovered": found[i], "dropped": self.dropped} for i, a in enumerate(agents)}
        rewards = dict.fromkeys(agents, reward)
        terminations = dict.fromkeys(agents, outcome.reached)
        truncations = dict.fromkeys(agents, truncated)
        if outcome.reached or truncated:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def _discover(self) -> list[list[Push]]:
        """The window ending at the previous state (team_kernel.team_discover's rule): each agent's pushes added."""
        added: list[list[Push]] = [[] for _ in range(self.n)]
        if self.discovery == "none" or len(self._states) < 4:
            return added
        s1, s2, s3 = self._states[-4:-1]
        first, second = self._pushes[-3], self._pushes[-2]
        d = (s3[0] - s1[0], s3[1] - s1[1])
        if point_key(d[0], d[1]) == 0:
            return added
        parts = [combine(a, b) for a, b in zip(first, second, strict=True)]
        if any(part is None for part in parts):
            return added  # some agent's two pushes do not add up to one push
        combined: list[Push] = [part for part in parts if part is not None]
        sx, sy = self._vector(combined)
        step = self.plane.step_length
        if (sx - d[0]) ** 2 + (sy - d[1]) ** 2 >= (SAME_ACTION * step) ** 2:
            return added  # a blocked (or clipped) step: the pushes do not make the displacement
        if not self.oracle.feasible(s1, s3):
            return added
        c1 = self.regions.region(s1)
        new = [not self._in_set(i, c1, push) for i, push in enumerate(combined)]
        if not any(new):
            return added
        goal = self.plane.goal
        if self.discovery == "potential" and not passes_potential_test(
                self.gamma, self.delta, math.hypot(d[0], d[1]), potential(s3, goal), math.dist(s1, s2),
                potential(s2, goal)):
            return added
        if any(new[i] and push not in self._numbers[i] and len(self._libraries[i]) >= self.max_pushes
               for i, push in enumerate(combined)):
            self.dropped += 1  # an agent's library is full: the team's discovery is dropped whole
            return added
        sets = self._found.setdefault(c1, [[] for _ in range(self.n)])
        for i, push in enumerate(combined):
            if not new[i]:
                continue
            if push not in self._numbers[i]:
                self._numbers[i][push] = len(self._libraries[i])
                self._libraries[i].append(push)
            sets[i].append(self._numbers[i][push])
            added[i].append(push)
        return added

    def _in_set(self, agent: int, region: int, push: Push) -> bool:
        number = self._numbers[agent].get(push)
        if number is None:
            return False
        return number < len(PUSHES) or number in self._found.get(region, [[]] * self.n)[agent]

    def _mask(self, agent: int, position: Point) -> np.ndarray:
        mask = np.zeros(self.max_pushes, dtype=np.int8)
        mask[:len(PUSHES)] = 1
        found = self._found.get(self.regions.region(position))
        if found is not None:
            mask[found[agent]] = 1
        return mask

    def _vector(self, pushes: list[Push]) -> tuple[float, float]:
        dx, dy = 0.0, 0.0
        for axis, count in pushes:
            if axis == 0:
                dx += count * self.plane.step_length
            else:
                dy += count * self.plane.step_length
        return dx, dy

    def _agent(self, agent: str) -> int:
        try:
            return self.possible_agents.index(agent)
        except ValueError:
            raise ProtocolError(f"agent={agent!r} is unknown; accepted are {self.possible_agents}") from None

    def _observations(self) -> dict[str, dict[str, np.ndarray]]:
        position = np.array(self.position, dtype=np.float64)
        return {a: {"position": position.copy(), "action_mask": self._mask(i, self.position)}
                for i, a in enumerate(self.possible_agents)}

    def render(self) -> str | None:
        if self.render_mode != "ansi":
            return None
        (x, y), (gx, gy) = self.position, self.plane.goal
        sizes = ", ".join(str(len(library)) for library in self._libraries)
        return (f"{self.plane.name}: box at ({x:.3f}, {y:.3f}), goal ({gx:g}, {gy:g}) radius "
                f"{self.plane.goal_radius:g}, decision {self.decisions}/{self.max_decisions}, pushes per agent "
                f"[{sizes}] ({self.dropped} dropped)\n")

    def close(self) -> None:
        pass
