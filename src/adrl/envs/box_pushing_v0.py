"""Box pushing (sections 4.2-4.3, and section 6's n agents) as a PettingZoo ParallelEnv.

``parallel_env(num_agents=2, map="box9", ...)``: agents ``agent_0`` ... ; with two
agents the task is the paper's (agent_0 pushes along x, agent_1 along y,
components (d,)), with more it is section 6's (each pushes one tile along x or y,
components (px, py) with one of them 0). Each agent's action is an index into its
own fixed Discrete table (``env.components(agent)``: its initial components first,
then every other well-formed one within the map's size); its observation is
``{"box": [x, y], "action_mask": int8[n]}`` (the mask is also in its info). All
agents share the reward (+1 at the goal, -1 when the box is blocked). Discovery
runs inside the environment on the joint trajectory (the core's rule and oracle).
With ``slip`` > 0 each agent's push fails with that probability (adrl/worlds/slip.py):
``info["intended"]`` is where the pushes aimed the box; ``reset(seed=...)`` seeds the slips.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from ..maps import TileMap
from .world import DiscoveringWorld, WorldOptions


def parallel_env(num_agents: int = 2, map: str | TileMap = "box9", max_decisions: int = 1000,
                 discovery: str = "potential", delta: float = 0.1, gamma: float = 0.9,
                 render_mode: str | None = None, slip: float = 0.0, slip_model: str = "") -> BoxPushingParallelEnv:
    return BoxPushingParallelEnv(num_agents, map, max_decisions, discovery, delta, gamma, render_mode, slip, slip_model)


class BoxPushingParallelEnv(ParallelEnv):
    metadata = {"name": "adrl_box_pushing_v0", "render_modes": ["ansi"], "is_parallelizable": True}  # noqa: RUF012

    def __init__(self, num_agents: int = 2, map: str | TileMap = "box9", max_decisions: int = 1000,
                 discovery: str = "potential", delta: float = 0.1, gamma: float = 0.9,
                 render_mode: str | None = None, slip: float = 0.0, slip_model: str = "") -> None:
        task = "box-pushing" if num_agents == 2 else "box-pushing-n"
        self.options = WorldOptions(task, map, num_agents, max_decisions, discovery, delta, gamma,  # type: ignore[arg-type]
                                    slip, slip_model)
        self.world = DiscoveringWorld(self.options)
        self.possible_agents = [f"agent_{i}" for i in range(num_agents)]
        self.agents: list[str] = []
        self.render_mode = render_mode

    def components(self, agent: str) -> tuple[tuple[int, ...], ...]:
        return self.world.spaces[self.possible_agents.index(agent)].components

    @functools.cache  # noqa: B019 - PettingZoo's idiom: one space object per agent
    def action_space(self, agent: str) -> spaces.Discrete:
        return spaces.Discrete(len(self.components(agent)))

    @functools.cache  # noqa: B019
    def observation_space(self, agent: str) -> spaces.Dict:
        tile_map = self.world.tile_map
        return spaces.Dict({
            "box": spaces.Box(low=0, high=np.array([tile_map.width, tile_map.height]), shape=(2,), dtype=np.int64),
            "action_mask": spaces.MultiBinary(len(self.components(agent))),
        })

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict, dict]:
        if seed is not None:  # a seed starts afresh, and seeds the slips
            self.world = DiscoveringWorld(dataclasses.replace(self.options, seed=seed))
        obs = self.world.reset()
        self.agents = list(self.possible_agents)
        observations = self._observations(obs.state)
        return observations, {a: {"action_mask": observations[a]["action_mask"]} for a in self.agents}

    def step(self, actions: dict[str, int]) -> tuple[dict, dict, dict, dict, dict]:
        indices = [int(actions[a]) for a in self.possible_agents]
        obs, duration, invalid, found = self.world.step(indices)
        observations = self._observations(obs.state)
        rewards = {a: float(obs.reward) for a in self.agents}
        terminations = {a: bool(obs.terminal) for a in self.agents}
        truncations = {a: bool(obs.truncated) for a in self.agents}
        intended = np.array(self.world.env.last_intended, dtype=np.int64)
        infos = {a: {"action_mask": observations[a]["action_mask"], "duration": duration,
                     "invalid_action": invalid[i], "discovered": [d.joint[i] for d in found], "intended": intended}
                 for i, a in enumerate(self.agents)}
        if obs.terminal or obs.truncated:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def render(self) -> str | None:
        if self.render_mode != "ansi":
            return None
        x, y = self.world.env.state
        return "\n".join(reversed(self.world.tile_map.rows)) + f"\nbox at ({x}, {y}), goal {self.world.tile_map.goal}\n"

    def close(self) -> None:
        pass

    def _observations(self, state: tuple[int, int]) -> dict[str, dict[str, np.ndarray]]:
        masks = self.world.masks()
        return {a: {"box": np.array(state, dtype=np.int64), "action_mask": masks[i]}
                for i, a in enumerate(self.possible_agents)}
