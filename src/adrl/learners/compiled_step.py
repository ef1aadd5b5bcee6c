"""The environment's move on the compiled step: the environment node (and any Environment built with
``engine: fast`` for a box-pushing task) executes a joint action with the function the in-process team
kernel executes it with (team_tables.box_move), so both runtimes move the box with one implementation;
``Environment.step``'s own code stays the reference (tests hold the two equal).
"""

from __future__ import annotations

import numpy as np

from ..geometry import State
from ..maps import TileMap
from ..worlds.tasks import JointAction, Task
from . import team_arrays as ta, team_tables as tt
from .kernel_parts import njit


@njit
def step_box(world, s, joint):
    return tt.box_move(world, s, joint)


REMEMBERED = 1 << 16
"""How many moves a CompiledMove keeps (a few MB): room for every (corner, joint action) a box9 run tries."""


def compiled_move(tile_map: TileMap, task: Task) -> CompiledMove | None:
    """The environment's compiled move for a task the compiled kernels cover (``Environment.compiled_move``)."""
    from .fast_team_run import supports

    return CompiledMove(tile_map, task) if supports(task, ()) else None


class CompiledMove:
    """(state, joint action) -> (next state, reward, distance), compiled, and remembered: a move is a pure
    function of the map, and looking one up takes ~0.4 us where the call into compiled code takes ~3 us
    (measured alone; several times that right after a message woke the environment node)."""

    def __init__(self, tile_map: TileMap, task: Task) -> None:
        from .fast_team_run import new_world

        obst = np.array([[ch == "#" for ch in row] for row in tile_map.rows], dtype=np.bool_)
        self.world = ta.struct(new_world(task, tile_map.width, tile_map.height, obst))
        self._stride = tile_map.height + 1
        self._joint = np.zeros((task.num_agents, 2), np.int64)
        self._known: dict[tuple[State, JointAction], tuple[State, float, float]] = {}
        step_box(self.world, 0, self._joint)  # loaded (or compiled) now, not at the run's first step

    def __call__(self, state: State, joint: JointAction) -> tuple[State, float, float]:
        known = self._known.get((state, joint))
        if known is not None:
            return known
        out = self._joint
        for j, component in enumerate(joint):
            out[j, 0] = component[0]
            out[j, 1] = component[1] if len(component) > 1 else 0
        t, reward, distance = step_box(self.world, state[0] * self._stride + state[1], out)
        moved = (int(t) // self._stride, int(t) % self._stride), float(reward), float(distance)
        if len(self._known) < REMEMBERED:
            self._known[(state, joint)] = moved
        return moved
