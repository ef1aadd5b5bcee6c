"""The environment's move on the compiled step: the environment node (and any Environment built with
``engine: compiled``) executes a joint action with the function the in-process team kernel executes it
with (``world.transition``), so both runtimes move the agent or the box with one implementation;
``Environment.transition``'s own code stays the reference (tests hold the two equal).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..geometry import State
from ..maps import TileMap
from ..worlds.tasks import JointAction, Task
from .base import njit
from .world import new_world, transition, world_struct


@njit
def step(world: Any, s: Any, joint: Any) -> Any:
    return transition(world, s, joint)


REMEMBERED = 1 << 16
"""How many moves a CompiledMove keeps (a few MB): room for every (corner, joint action) a box9 run tries."""


class CompiledMove:
    """(state, joint action) -> (next state, reward, distance), compiled, and remembered: a move is a pure
    function of the map, and looking one up takes ~0.4 us where the call into compiled code takes ~3 us
    (measured alone; several times that right after a message woke the environment node)."""

    def __init__(self, tile_map: TileMap, task: Task) -> None:
        obst = np.array([[ch == "#" for ch in row] for row in tile_map.rows], dtype=np.bool_)
        self.world = world_struct(new_world(task, tile_map.width, tile_map.height, obst))
        self._stride = tile_map.height + 1
        self._joint = np.zeros((task.num_agents, 2), np.int64)
        self._known: dict[tuple[State, JointAction], tuple[State, float, float]] = {}
        step(self.world, 0, self._joint)  # loaded (or compiled) now, not at the run's first step

    def __call__(self, state: State, joint: JointAction) -> tuple[State, float, float]:
        known = self._known.get((state, joint))
        if known is not None:
            return known
        out = self._joint
        for j, component in enumerate(joint):
            out[j, 0] = component[0]
            out[j, 1] = component[1] if len(component) > 1 else 0
        t, reward, distance = step(self.world, state[0] * self._stride + state[1], out)
        moved = (int(t) // self._stride, int(t) % self._stride), float(reward), float(distance)
        if len(self._known) < REMEMBERED:
            self._known[(state, joint)] = moved
        return moved
