"""The world in compiled code: what the learners know of it (``World``), the task's rules, c(s, s') with
its dense table of short moves, Phi, and the environment's move of the agent or the box.

Each function is the twin of a readable one (Task's rules, the cost oracle, Environment.step's move),
written to round exactly as it does (docs/design.md, "Compiled kernels"). The task's rules are the
compiled rules its own module names (``TaskRules.compiled``, adrl/worlds/task_rules/): ``World.rules``
carries the task as a numba type, so each task's kernels are compiled with its own rules.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numba.experimental import structref

from ..worlds.tasks import Task
from .base import Struct, inline, njit
from .geometry import COMPILED, cost as segment_cost, new_cost_cache, phi
from .rules import combine_rule, displacement_rule, rules_of

NEAR = 4
"""Moves of at most NEAR along each axis have their cost in a dense table (NaN: not asked yet)."""


class World(NamedTuple):
    """What the learners know of the world: the goal, the task's rules and the cost oracle c(s, s')."""

    obst: np.ndarray
    """Obstacle tiles (rows x columns); empty when c(s, s') comes from an oracle handle."""
    width: int
    height: int
    stride: int
    """Corner (x, y) is the index x * stride + y."""
    goal: int
    rules: object
    """The task as a numba type (adrl/kernels/rules.py): its kernels are compiled with its rules."""
    num_agents: int
    a0: np.ndarray
    """A0 of every agent, (|A0|, 2)."""
    cache: object
    """numba typed Dict: c(s, s') by corner pair."""
    near: np.ndarray
    """(S, 2 NEAR + 1, 2 NEAR + 1): c(s, s + (dx, dy)) for short moves, NaN until asked."""
    oracle: int
    """geometry.COMPILED, or the handle of the cost function to call back."""
    blocked_reward: float
    """The task's reward for a joint action that cannot move (TaskRules.blocked_reward)."""


@structref.register
class WorldType(Struct):
    pass


class WorldStruct(structref.StructRefProxy):
    pass


structref.define_proxy(WorldStruct, WorldType, list(World._fields))


# Made in compiled code, this is cached on disk like every kernel; made from Python (a StructRefProxy
# called from Python), numba compiles its constructor anew in every process: ~1 s of each agent node's
# start-up and of each worker's (docs/design.md, "Compiled kernels").
@njit
def _world_struct(fields: Any) -> Any:
    return WorldStruct(*fields)


def world_struct(world: World) -> Any:
    """The compiled view of a World (the same arrays: changes made through it show in the bundle)."""
    return _world_struct(tuple(world))


def new_world(task: Task, width: int, height: int, obst: np.ndarray | None, oracle: int = COMPILED) -> World:
    """The learners' view of a world; ``obst`` only with the compiled oracle (the map at hand)."""
    stride = height + 1
    a0 = np.array([c + (0,) * (2 - len(c)) for c in task.initial_components(0)], np.int64)
    cache = new_cost_cache()
    grid = obst if obst is not None else np.zeros((0, 0), np.bool_)
    near = np.full(((width + 1) * stride, 2 * NEAR + 1, 2 * NEAR + 1), np.nan)
    return World(grid, width, height, stride, task.goal[0] * stride + task.goal[1], rules_of(task),
                 task.num_agents, a0, cache, near, oracle, task.blocked_reward)


# --- the task's rules --------------------------------------------------------------------------


@inline
def displacement(world: Any, joint: Any) -> Any:
    return displacement_rule(world.rules, joint)


@inline
def duration(dx: Any, dy: Any) -> Any:
    return math.sqrt(dx * dx + dy * dy)



@inline
def combine(world: Any, first: Any, second: Any, dx: Any, dy: Any, out: Any) -> Any:
    """Task.combine: the joint action s1 -> s3 into ``out``; False when the components cannot express it."""
    return combine_rule(world.rules, first, second, dx, dy, out)


@inline
def c(world: Any, a: Any, b: Any) -> Any:
    """c(s, s'): short moves from the dense ``near`` table, the rest from the pair cache."""
    stride = world.stride
    dx, dy = b // stride - a // stride, b % stride - a % stride
    if -NEAR <= dx <= NEAR and -NEAR <= dy <= NEAR:
        value = world.near[a, dx + NEAR, dy + NEAR]
        if value != value:
            value = segment_cost(world.obst, world.width, world.height, world.cache, a, b, stride, world.oracle)
            world.near[a, dx + NEAR, dy + NEAR] = value
        return value
    return segment_cost(world.obst, world.width, world.height, world.cache, a, b, stride, world.oracle)


@inline
def potential(world: Any, s: Any) -> Any:
    return phi(s // world.stride, s % world.stride, world.goal // world.stride, world.goal % world.stride)


@inline
def moved(world: Any, s: Any, dx: Any, dy: Any) -> Any:
    """The corner s + (dx, dy) when that move is feasible, else -1."""
    x, y = s // world.stride + dx, s % world.stride + dy
    if not (0 <= x <= world.width and 0 <= y <= world.height):
        return -1
    t = x * world.stride + y
    return t if c(world, s, t) < math.inf else -1


@inline
def intended_end(world: Any, s: Any, dx: Any, dy: Any) -> Any:
    """JointActionLearner.intended_end: s + (dx, dy) when that move is feasible, else s."""
    if dx != 0 or dy != 0:
        t = moved(world, s, dx, dy)
        if t >= 0:
            return t
    return s


@inline
def taken_duration(world: Any, start: Any, reached: Any, dx: Any, dy: Any) -> Any:
    """tasks.taken_duration: the length of the move made, or the intended one's when nothing moved."""
    if reached == start:
        return duration(dx, dy)
    stride = world.stride
    return duration(reached // stride - start // stride, reached % stride - start % stride)


@inline
def transition(world: Any, s: Any, joint: Any) -> Any:
    """Environment.step's move of the agent or the box: (next corner, reward, distance). Both runtimes step
    with it: the in-process team run and the environment node (adrl/kernels/move.py)."""
    dx, dy = displacement(world, joint)
    if dx == 0 and dy == 0:
        return s, 0.0, 0.0
    t = moved(world, s, dx, dy)
    if t < 0:
        return s, world.blocked_reward, 0.0
    return t, 1.0 if t == world.goal else 0.0, duration(dx, dy)


