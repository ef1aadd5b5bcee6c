"""``adrl/ContinuousNavigation-v0``: navigation on a continuous plane (the paper's section 6) as a Gymnasium
environment, with action discovery inside it (adrl/continuous/world.py).

Observation: ``{"position": float64[2], "action_mask": int8[max_actions]}``: the robot's centre (x, y) in
metres of the map frame, and which actions are available there. Action: an index into the environment's action
library (``env.unwrapped.library``), a growing list of displacements (dx, dy): the K headings first (in
``Plane.atomic_actions`` order, heading 0 along +x), then every discovered displacement in the order found.
A library slot keeps its number for good; a displacement found again elsewhere (equal to the micrometre,
``moves.point_key``) reuses its number. Available at a position are the headings and what discovery has added
in its region (a square one step length wide; with ``action_scope="everywhere"``, anywhere); the same mask is in
``info["action_mask"]``. A masked-out action stays put and spends the decision (``info["invalid_action"]``).
A move that meets the goal disc stops where it enters it; one that is not feasible for the robot's disc stays
put (adrl/continuous/moves.py). Reward: 1 on reaching the goal (terminated), else 0; truncated after
``max_decisions`` decisions. ``info["duration"]`` is the displacement's length (at the goal: the distance
moved; a masked-out action: 0), for SMDP discounting (gamma ** duration).
Discovery tests every window of the episode's last three positions s1 -> s2 -> s3 but the one ending at the
goal (Algorithm 1); a displacement s3 - s1 it accepts becomes an action of s1's region and is listed in
``info["discovered"]``; when the library holds ``max_actions`` already, a new one is dropped and counted in
``info["dropped"]`` (a running total). ``reset(seed=...)`` starts afresh (nothing discovered); a reset without
a seed keeps what was discovered.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..continuous.moves import point_key
from ..continuous.oracle import SegmentOracle
from ..continuous.plane import GOAL_RADIUS, HEADINGS, ROBOT_RADIUS, Point, plane_of
from ..continuous.world import ActionLibrary, Displacement, discover, move
from ..errors import ConfigError, ProtocolError
from ..learners.config import ACTION_SCOPES, DISCOVERY_MODES, LEARNER_RANGES
from ..maps import TileMap, resolve_map
from ..ranges import check_choice, check_range


class ContinuousNavigationEnv(gym.Env):
    """One robot on a continuous plane, and action discovery (kwargs: map, max_decisions, discovery, delta,
    gamma, start_xy, goal_xy, goal_radius, robot_radius, headings, step_length, action_scope, max_actions)."""

    metadata = {"render_modes": ["ansi"], "render_fps": 4}  # noqa: RUF012 - Gymnasium's class attribute

    def __init__(self, map: str | Path | TileMap = "g1", max_decisions: int = 1000, discovery: str = "potential",
                 delta: float = 0.0, gamma: float = 0.9, start_xy: Point | None = None, goal_xy: Point | None = None,
                 goal_radius: float = GOAL_RADIUS, robot_radius: float = ROBOT_RADIUS, headings: int = HEADINGS,
                 step_length: float | None = None, action_scope: str = "region", max_actions: int = 256,
                 render_mode: str | None = None) -> None:
        check_options(discovery, action_scope, render_mode, self.metadata, max_decisions, gamma, delta)
        self.tile_map = _tile_map(map)
        self.plane = plane_of(self.tile_map, start_xy, goal_xy, goal_radius, robot_radius, headings, step_length)
        _whole("max_actions", max_actions, self.plane.headings)
        self.oracle = SegmentOracle(self.plane)
        self.discovery, self.delta, self.gamma = discovery, float(delta), float(gamma)
        self.max_decisions, self.max_actions = max_decisions, max_actions
        self.everywhere = action_scope == "everywhere"
        self.render_mode = render_mode
        x0, y0, x1, y1 = self.plane.bounds
        self.action_space = spaces.Discrete(max_actions)
        self.observation_space = spaces.Dict({
            "position": spaces.Box(low=np.array([x0, y0]), high=np.array([x1, y1]), shape=(2,), dtype=np.float64),
            "action_mask": spaces.MultiBinary(max_actions),
        })
        self._forget()
        self.position: Point = self.plane.start
        self.decisions = 0
        self._window: list[Point] = [self.position]

    def _forget(self) -> None:
        """Nothing discovered: the library holds the headings alone."""
        self.library: list[Displacement] = [(float(dx), float(dy)) for dx, dy in self.plane.atomic_actions.tolist()]
        self.action_sets = ActionLibrary(self.plane, self.everywhere)
        self._numbers: dict[int, int] = {}
        """The library's numbers by point_key (the headings are numbers 0..K-1)."""
        for number, (dx, dy) in enumerate(self.library):
            self._numbers.setdefault(point_key(dx, dy), number)
        self.dropped = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict, dict]:
        super().reset(seed=seed)  # the seed seeds sampling of the spaces; the world itself has no chance
        if seed is not None:  # a seeded reset starts afresh: nothing discovered yet
            self._forget()
        self.position = self.plane.start
        self.decisions = 0
        self._window = [self.position]
        observation = self._observation()
        return observation, {"action_mask": observation["action_mask"]}

    def step(self, action: int) -> tuple[dict, float, bool, bool, dict]:
        index = int(action)
        if not 0 <= index < self.max_actions:
            raise ProtocolError(f"action={action!r} is out of range; accepted is a whole number 0..{self.max_actions - 1}")
        invalid = self.action_mask()[index] == 0
        if invalid:
            point, duration, reached = self.position, 0.0, False
        else:
            d = self.library[index]
            outcome = move(self.oracle, self.position, d)
            point, reached = outcome.point, outcome.reached
            duration = outcome.distance if reached else math.hypot(d[0], d[1])
        self.position = point
        self.decisions += 1
        self._window = [*self._window[-2:], point]
        found = [] if reached else self._discover()
        observation = self._observation()
        truncated = not reached and self.decisions >= self.max_decisions
        info = {"action_mask": observation["action_mask"], "duration": duration, "invalid_action": bool(invalid),
                "discovered": found, "dropped": self.dropped}
        return observation, 1.0 if reached else 0.0, reached, truncated, info

    def _discover(self) -> list[Displacement]:
        if len(self._window) < 3:
            return []
        s1, s2, s3 = self._window
        d = discover(self.oracle.feasible, self.action_sets, self.discovery, self.gamma, self.delta, s1, s2, s3)
        if d is None:
            return []
        key = point_key(d[0], d[1])
        if key not in self._numbers:
            if len(self.library) >= self.max_actions:
                self.dropped += 1
                return []
            self._numbers[key] = len(self.library)
            self.library.append(d)
        self.action_sets.add(s1, d)
        return [d]

    def index_of(self, d: Displacement) -> int:
        """The library number of a displacement (equal to the micrometre); KeyError when it has none."""
        return self._numbers[point_key(d[0], d[1])]

    def action_mask(self, position: Point | None = None) -> np.ndarray:
        """The actions available at ``position`` (default: the robot's), as int8[max_actions]."""
        p = self.position if position is None else position
        mask = np.zeros(self.max_actions, dtype=np.int8)
        mask[:self.plane.headings] = 1
        for d in self.action_sets.found.get(self.action_sets.region(p), []):
            mask[self._numbers[point_key(d[0], d[1])]] = 1
        return mask

    def render(self) -> str | None:
        if self.render_mode != "ansi":
            return None
        (x, y), (gx, gy) = self.position, self.plane.goal
        return (f"{self.plane.name}: robot at ({x:.3f}, {y:.3f}), goal ({gx:g}, {gy:g}) radius "
                f"{self.plane.goal_radius:g}, decision {self.decisions}/{self.max_decisions}, "
                f"{len(self.library)} actions ({self.dropped} dropped)\n")

    def _observation(self) -> dict[str, np.ndarray]:
        return {"position": np.array(self.position, dtype=np.float64), "action_mask": self.action_mask()}


def _tile_map(spec: str | Path | TileMap) -> TileMap:
    if isinstance(spec, TileMap):
        return spec
    if isinstance(spec, (str, Path)):
        return resolve_map(str(spec))
    raise ConfigError(f"map={spec!r} is not accepted; use a shipped map's name, a map file's path or a TileMap")


def check_options(discovery: str, action_scope: str, render_mode: str | None, metadata: dict[str, Any],
                  max_decisions: int, gamma: float, delta: float) -> None:
    """The keyword arguments both continuous worlds take, each refused in one line naming it."""
    check_choice("discovery", discovery, DISCOVERY_MODES)
    check_choice("action_scope", action_scope, ACTION_SCOPES)
    if render_mode not in (None, *metadata["render_modes"]):
        raise ConfigError(f"render_mode={render_mode!r} is not accepted; use None or 'ansi'")
    _whole("max_decisions", max_decisions, 1)
    check_range("gamma", gamma, LEARNER_RANGES["gamma"])
    check_range("delta", delta, LEARNER_RANGES["delta"])


def _whole(name: str, value: int, low: int) -> None:
    if not (isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= low):
        raise ConfigError(f"{name}={value!r} is out of range; accepted is a whole number >= {low}")
