"""A world that discovers on its agents' behalf: the core Environment plus the discovery rule.

Gymnasium and PettingZoo expect action spaces that never change, so each agent
gets one fixed Discrete space of components (``ComponentSpace``) and a mask of
the components available at the current state. Learners of other libraries do
not discover, so the world runs Algorithm 1's test (adrl.worlds.discovery,
the same rule and oracle as the core learners) on every window of three states
and grows the action sets; a discovered component appears in the mask.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ..learners.config import DiscoveryMode
from ..maps import TileMap, resolve_map
from ..worlds.discovery import discover_joint
from ..worlds.environment import Discovery, Environment, StateObservation
from ..worlds.slip import SLIP, check_slip
from ..worlds.tasks import Component, JointAction, Task, taken_duration


class ComponentSpace:
    """One agent's fixed, ordered table of components: its initial set A0 first (in the task's order),
    then every other well-formed component with entries in [-reach, reach], in lexicographic order."""

    def __init__(self, task: Task, agent: int, reach: int) -> None:
        initial = list(task.initial_components(agent))
        rest = [c for c in itertools.product(range(-reach, reach + 1), repeat=task.component_length)
                if c not in initial and task.rules.well_formed(c)]
        self.components: tuple[Component, ...] = tuple(initial) + tuple(sorted(rest))
        self._index = {c: i for i, c in enumerate(self.components)}

    def __len__(self) -> int:
        return len(self.components)

    def index(self, component: Component) -> int:
        return self._index[component]

    def mask(self, available: list[Component]) -> np.ndarray:
        mask = np.zeros(len(self.components), dtype=np.int8)
        mask[[self._index[c] for c in available if c in self._index]] = 1
        return mask


@dataclass(frozen=True)
class WorldOptions:
    """What a discovering world is made of (the keyword arguments of the environments)."""

    task: str
    map: str | TileMap
    num_agents: int = 1
    max_decisions: int = 1000
    discovery: DiscoveryMode = "potential"
    delta: float = 0.0
    gamma: float = 0.9
    slip: float = SLIP
    """Probability that a decision slips (adrl/worlds/slip.py); the slips come from the seed of the reset."""
    slip_model: str = ""
    """drift or stall (navigation), push (box pushing); empty: the task's default."""
    seed: int | None = None
    """The seed the slips are drawn from (the environments' ``reset(seed=...)``); None: fresh entropy."""


class DiscoveringWorld:
    """The core Environment stepped with fixed-space actions, discovering as Algorithm 1 does."""

    def __init__(self, options: WorldOptions) -> None:
        self.options = options
        self.tile_map = options.map if isinstance(options.map, TileMap) else resolve_map(options.map)
        self.task = Task(options.task, self.tile_map.goal, options.num_agents)  # type: ignore[arg-type]
        slip = check_slip(options.slip, options.slip_model, options.task)
        self.env = Environment(self.tile_map, self.task, options.max_decisions, slip,
                               np.random.SeedSequence(options.seed))
        reach = max(self.tile_map.width, self.tile_map.height)
        self.spaces = [ComponentSpace(self.task, i, reach) for i in range(options.num_agents)]
        self.obs: StateObservation | None = None
        self._states: list = []
        self._joints: list[JointAction] = []

    def reset(self) -> StateObservation:
        if self.obs is not None:
            self.env.end_episode()
        self.obs = self.env.reset()
        self._states, self._joints = [self.obs.state], []
        return self.obs

    def masks(self) -> list[np.ndarray]:
        sets = self.env.sets.get(self.env.state)
        return [space.mask(own) for space, own in zip(self.spaces, sets, strict=False)]

    def step(self, indices: list[int]) -> tuple[StateObservation, float, list[bool], list[Discovery]]:
        """(observation, the duration the decision took for SMDP discounting (gamma ** c: the move's length, or
        under a slip the length of the move made, ``tasks.taken_duration``), per agent whether its index was
        unavailable, discoveries). Where it aimed is ``self.env.last_intended``.

        An unavailable index (masked out) counts as the all-zero component ("do not push", or for
        navigation "stay"): the decision is spent and that agent adds nothing to the move.
        """
        sets = self.env.sets.get(self.env.state)
        chosen, invalid = [], []
        for space, own, index in zip(self.spaces, sets, indices, strict=False):
            component = space.components[int(index)]
            invalid.append(component not in own)
            chosen.append(component if component in own else None)
        stay = (0,) * self.task.component_length
        joint: JointAction = tuple(stay if c is None else c for c in chosen)
        start = self.env.state
        obs = self.env.step(joint)
        self._joints.append(joint)
        self._states.append(obs.state)
        found = self._discover(obs)
        self.obs = obs
        return obs, taken_duration(start, obs.state, self.task.displacement(joint)), invalid, found

    def _discover(self, obs: StateObservation) -> list[Discovery]:
        if len(self._states) < 3 or len(self._joints) < 2:
            return []
        o = self.options
        found = discover_joint(self.task, self.env.sets, self.env.oracle, o.discovery, o.gamma, o.delta,
                               tuple(self._states[-3:]), tuple(self._joints[-2:]))  # type: ignore[arg-type]
        if found is None:
            return []
        discovery = Discovery(0, obs.episode, obs.step, self._states[-3], found[0])
        self.env.report([discovery])
        return [discovery]
