"""``adrl/Navigation-v0``: Sarsa-AD's grid navigation (section 4.1) as a Gymnasium environment.

Observation: ``{"corner": [x, y], "action_mask": int8[n]}``. Action: an index
into one fixed Discrete(n) table of displacements (``env.unwrapped.displacements``):
the 8 atomic moves first, in ``adrl.maps.ATOMIC_MOVES`` order, then every other
(dx, dy) with |dx|, |dy| <= max(width, height) in lexicographic order. Only the
atomic moves and what discovery has added at the corner are available; the same
mask is in ``info["action_mask"]``. A masked-out action stays put and spends the
decision (``info["invalid_action"]``). Reward: 1 on reaching the goal, else 0;
``info["duration"]`` is the move's length c, for SMDP discounting (gamma ** c).
With ``slip`` > 0 a move may end elsewhere than it aimed (``slip_model`` drift or
stall: adrl/worlds/slip.py): ``info["intended"]`` is where it aimed, and
``info["duration"]`` the length of the move made; ``reset(seed=...)`` seeds the slips.
Discovery runs inside the environment with the core's oracle and test; new
displacements are listed in ``info["discovered"]``.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..maps import TileMap
from .world import DiscoveringWorld, WorldOptions


class NavigationEnv(gym.Env):
    """One agent, a tile map, and action discovery (kwargs: map, max_decisions, discovery, delta, gamma, slip,
    slip_model)."""

    metadata = {"render_modes": ["ansi"], "render_fps": 4}  # noqa: RUF012 - Gymnasium's class attribute

    def __init__(self, map: str | TileMap = "g1", max_decisions: int = 1000, discovery: str = "potential",
                 delta: float = 0.0, gamma: float = 0.9, render_mode: str | None = None, slip: float = 0.0,
                 slip_model: str = "") -> None:
        self.world = DiscoveringWorld(WorldOptions("navigation", map, 1, max_decisions, discovery,  # type: ignore[arg-type]
                                                   delta, gamma, slip, slip_model))
        self.render_mode = render_mode
        tile_map = self.world.tile_map
        self.displacements = self.world.spaces[0].components
        self.action_space = spaces.Discrete(len(self.displacements))
        self.observation_space = spaces.Dict({
            "corner": spaces.Box(low=0, high=np.array([tile_map.width, tile_map.height]), shape=(2,), dtype=np.int64),
            "action_mask": spaces.MultiBinary(len(self.displacements)),
        })

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict, dict]:
        super().reset(seed=seed)  # the seed seeds sampling of the spaces, and the slips
        if seed is not None:  # a seeded reset starts afresh: nothing discovered yet
            self.world = DiscoveringWorld(dataclasses.replace(self.world.options, seed=seed))
        obs = self.world.reset()
        observation = self._observation(obs.state)
        return observation, {"action_mask": observation["action_mask"]}

    def step(self, action: int) -> tuple[dict, float, bool, bool, dict]:
        obs, duration, invalid, found = self.world.step([int(action)])
        observation = self._observation(obs.state)
        info = {"action_mask": observation["action_mask"], "duration": duration, "invalid_action": invalid[0],
                "discovered": [d.joint[0] for d in found],
                "intended": np.array(self.world.env.last_intended, dtype=np.int64)}
        return observation, float(obs.reward), bool(obs.terminal), bool(obs.truncated), info

    def render(self) -> str | None:
        if self.render_mode != "ansi":
            return None
        rows = [list(row) for row in self.world.tile_map.rows]
        x, y = self.world.env.state
        lines = ["".join(row) for row in reversed(rows)]
        return "\n".join(lines) + f"\nagent at corner ({x}, {y}), goal {self.world.tile_map.goal}\n"

    def _observation(self, state: tuple[int, int]) -> dict[str, np.ndarray]:
        return {"corner": np.array(state, dtype=np.int64), "action_mask": self.world.masks()[0]}
