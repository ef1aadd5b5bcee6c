"""One agent's JAL, JAL-AD or independent Sarsa on the compiled learners: the learner contract, one
compiled call per step.

The agent node (and an in-process launch with ``engine: compiled``) hosts this class where the reference
hosts ``JointActionLearner`` or ``IndependentSarsa``: the calls are the compiled functions the in-process
team kernel runs (adrl/kernels/learners.py), so both paths share one implementation, and tests hold
both to the reference's numbers. c(s, s') is the agent's cost function (its oracle client), called back
from compiled code and remembered there: the agent still knows the map only through the oracle.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import ProtocolError
from ..geometry import State
from ..rng import RandomStream
from ..worlds.environment import Discovery, StateObservation
from ..worlds.tasks import Component, JointAction, Task
from . import learners as cl
from .base import njit
from .choice import greedy_component
from .geometry import register_oracle
from .tables import Learners, Member, arrays_of, found_of, learners_state, learners_struct, new_learners, restore_learners
from .world import World, new_world, world_struct

TRAJECTORY = 1024
"""Room for one episode's states to start with (doubled when an episode runs longer)."""


@njit
def step_learn(world: Any, ls: Any, joint: Any) -> Any:
    ls.n_found[0] = 0
    cl.learn(world, ls, 0, joint)


@njit
def step_finish(world: Any, ls: Any, s: Any, reward: Any, terminal: Any, relay_s: Any, relay_j: Any, n_relay: Any) -> Any:
    ls.n_found[0] = 0
    cl.finish(world, ls, 0, s, reward, terminal, relay_s, relay_j, n_relay)


@njit
def step_apply(world: Any, ls: Any, s: Any, joint: Any) -> Any:
    cl.apply(world, ls, 0, s, joint)


@njit
def step_act_component(world: Any, ls: Any, s: Any, reward: Any, relay_s: Any, relay_j: Any, n_relay: Any) -> Any:
    k = cl.act(world, ls, 0, s, reward, relay_s, relay_j, n_relay)
    return ls.comps[0, s, ls.agent[0], k, 0], ls.comps[0, s, ls.agent[0], k, 1]


class CompiledLearner:
    """The learner contract (docs/agent-contract.md) over one compiled learner."""

    def __init__(self, task: Task, member: Member, cost: Any, rng: RandomStream) -> None:
        if task.extent is None:
            raise ValueError("the compiled learners need the task's extent (the map's width and height)")
        self.task, self.member, self.agent, self.cost = task, member, member.agent, cost
        world = self._world()
        self._build(world, learners_struct(new_learners(world, task, [member], [rng], TRAJECTORY)))
        self._where = (0, 0)

    def _world(self) -> World:
        """What the learner knows of the world: the task, the map's size, the oracle called back from compiled code."""
        width, height = self.task.extent  # type: ignore[misc]  # checked in __init__
        return new_world(self.task, width, height, None, register_oracle(self.cost))

    def _build(self, world: World, struct: Any) -> None:
        """The handles around the world and the learner's arrays."""
        task = self.task
        height = task.extent[1]  # type: ignore[index]
        self.world = world
        self.world_struct = world_struct(world)
        self.struct = struct
        self.found_s, self.found_j, self.n_found = found_of(self.struct)
        self._stride, self._length = height + 1, task.component_length
        self._joint = np.zeros((task.num_agents, 2), np.int64)
        self._no_relay = (np.zeros(0, np.int64), np.zeros((0, task.num_agents, 2), np.int64))

    def __getstate__(self) -> dict[str, Any]:
        """A checkpoint of the learner: its arrays (tables, sets, counts, random stream); the cost oracle is
        the loader's (adrl/checkpoint_files.py, externals), and remembered costs are asked again."""
        return {"task": self.task, "member": self.member, "cost": self.cost, "where": self._where,
                "learners": learners_state(Learners(*arrays_of(self.struct)))}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.task, self.member, self.cost = state["task"], state["member"], state["cost"]
        self.agent = self.member.agent
        self._build(self._world(), learners_struct(restore_learners(state["learners"])))
        self._where = state["where"]

    # --- the step protocol -----------------------------------------------------------------

    def act(self, obs: StateObservation) -> Component:
        relay_s, relay_j = self._relays(obs.discoveries)
        self._where = (obs.episode, obs.step)
        component = step_act_component(self.world_struct, self.struct, self._index(obs.state), obs.reward, relay_s,
                                       relay_j, len(relay_s))
        return tuple(int(v) for v in component[:self._length])

    def learn(self, joint: JointAction) -> list[Discovery]:
        step_learn(self.world_struct, self.struct, self._array(joint))
        return self._found()

    def finish(self, obs: StateObservation) -> list[Discovery]:
        relay_s, relay_j = self._relays(obs.discoveries)
        self._where = (obs.episode, obs.step)
        step_finish(self.world_struct, self.struct, self._index(obs.state), obs.reward, obs.terminal, relay_s,
                    relay_j, len(relay_s))
        return self._found()

    def apply(self, discovery: Discovery) -> None:
        step_apply(self.world_struct, self.struct, self._index(discovery.state), self._array(discovery.joint))

    def answered(self, episode: int, step: int) -> list[Discovery]:
        """The compiled step (adrl/kernels/wire.py) learned and acted at (episode, step): what it
        found, tagged as ``learn`` tags it (with the step the learner last acted at); then the learner is there."""
        found = self._found()
        self.acted_at(episode, step)
        return found

    def acted_at(self, episode: int, step: int) -> None:
        """The compiled step acted at (episode, step): later discoveries are tagged as ``learn`` tags them."""
        self._where = (episode, step)

    @property
    def no_relay(self) -> tuple[np.ndarray, np.ndarray]:
        """The empty relay arrays a step without relayed discoveries passes to compiled code."""
        return self._no_relay

    def greedy_component(self, state: State) -> Component:
        component = greedy_component(self.world_struct, self.struct, 0, self._index(state))
        return tuple(int(v) for v in component[:self._length])

    # --- internals ---------------------------------------------------------------------------

    def _index(self, state: State) -> int:
        """The state's corner index; a state off the map (a forged message) is refused before any compiled
        code could index with it."""
        x, y = int(state[0]), int(state[1])
        width, height = self.task.extent  # type: ignore[misc]
        if not (0 <= x <= width and 0 <= y <= height):
            raise ProtocolError(f"state {[x, y]} is not a corner of the {width} x {height} map (0..{width}, "
                                f"0..{height})")
        return x * self._stride + y

    def _state(self, s: int) -> State:
        return (s // self._stride, s % self._stride)

    def _array(self, joint: JointAction) -> np.ndarray:
        out = self._joint
        for j, component in enumerate(joint):
            out[j, 0] = component[0]
            out[j, 1] = component[1] if len(component) > 1 else 0
        return out

    def _joint_of(self, rows: np.ndarray) -> JointAction:
        return tuple(tuple(int(v) for v in row[:self._length]) for row in rows)

    def _relays(self, discoveries: Sequence[Discovery]) -> tuple[np.ndarray, np.ndarray]:
        if not discoveries:  # nearly every step: no relay, no new arrays
            return self._no_relay
        relay_s = np.array([self._index(d.state) for d in discoveries], np.int64)
        relay_j = np.zeros((len(discoveries), self.task.num_agents, 2), np.int64)
        for r, discovery in enumerate(discoveries):
            relay_j[r] = self._array(discovery.joint)
        return relay_s, relay_j

    def _found(self) -> list[Discovery]:
        if not self.n_found[0]:
            return []
        episode, step = self._where
        return [Discovery(self.agent, episode, step, self._state(int(self.found_s[0, f])),
                          self._joint_of(self.found_j[0, f])) for f in range(int(self.n_found[0]))]

