"""Tasks: who the agents are, what each may do, and how their components combine.

A task is the map-free knowledge every party shares (the environment and each
agent): the goal, each agent's atomic component set A0, how a joint action
becomes a displacement of the agent or the box, and how a displacement found by
the discovery test splits back into one component per agent. The map itself is
known only to the environment and to the cost oracle.

Each kind of task is one module in ``task_rules/`` with a ``TaskRules`` object,
registered here with ``register_task``: adding a task is that module plus one
line below (docs/design.md, "Box pushing", for the shipped kinds).

A component is a tuple of ints; a joint action is a tuple of components, one
per agent, in agent order.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

from ..errors import ConfigError
from ..geometry import State
from .task_rules import box_pushing, box_pushing_n, navigation
from .task_types import Component, Displacement, JointAction, TaskRules

__all__ = ["TASKS", "TASK_KINDS", "Component", "Displacement", "JointAction", "Task", "TaskRules", "duration",
           "register_task", "taken_duration"]

TASKS: dict[str, TaskRules] = {}
"""Every kind of task by name."""


def register_task(rules: TaskRules) -> TaskRules:
    TASKS[rules.name] = rules
    return rules


@dataclass(frozen=True)
class Task:
    """The shared, map-free description of one run's task: its kind, goal and team size."""

    kind: str
    goal: State
    num_agents: int = 1
    extent: tuple[int, int] | None = field(default=None, compare=False)
    """The map's width and height (states are the corners 0..W x 0..H), when known: the size of the state
    space, not the map (the compiled learners index their tables by corner)."""
    rules: TaskRules = field(init=False, repr=False, compare=False)
    number: ClassVar[type] = int
    """How a component's and a state's values read (a continuous task's are floats: adrl/continuous/plane_task.py)."""

    def __post_init__(self) -> None:
        rules = TASKS.get(self.kind)
        if rules is None:
            raise ConfigError(f"task kind {self.kind!r} is unknown; accepted are {', '.join(TASKS)}")
        low, high = rules.agents
        if not low <= self.num_agents <= high:
            raise ConfigError(f"task {self.kind!r} takes {low}..{high} agents, got num_agents={self.num_agents}")
        object.__setattr__(self, "rules", rules)

    @property
    def component_length(self) -> int:
        return self.rules.component_length

    @property
    def blocked_reward(self) -> float:
        return self.rules.blocked_reward

    def initial_components(self, agent: int) -> tuple[Component, ...]:
        return self.rules.initial_components(agent)

    def displacement(self, joint: JointAction) -> Displacement:
        return self.rules.displacement(joint)

    def combine(self, first: JointAction, second: JointAction, displacement: Displacement) -> JointAction | None:
        return self.rules.combine(first, second, displacement)

    @property
    def mover(self) -> str:
        """What a joint action moves: 'agent' (navigation) or 'box'."""
        return self.rules.mover

    def component_of(self, values: Sequence[int]) -> Component:
        return tuple(int(v) for v in values)

    def off_map(self, state: Sequence[int]) -> str | None:
        """Why ``state`` is not a corner of the map (when its extent is known), or None."""
        extent = self.extent
        if extent is None or (len(state) == 2 and 0 <= state[0] <= extent[0] and 0 <= state[1] <= extent[1]):
            return None
        return f"{list(state)} is not a corner of the {extent[0]} x {extent[1]} map"

    def contains(self, joint: JointAction) -> bool:
        """True when the joint action has one well-formed component per agent."""
        if len(joint) != self.num_agents:
            return False
        length, well_formed = self.rules.component_length, self.rules.well_formed
        return all(len(component) == length and well_formed(component) for component in joint)


def duration(displacement: Displacement) -> float:
    """Execution time of an action for SMDP discounting: its nominal length.

    Equal to c(s, s') when the move is feasible; for a blocked move the agent
    stays, and the duration stays the nominal length (docs/design.md, "Moves, rewards and discounting").
    """
    return math.sqrt(displacement[0] ** 2 + displacement[1] ** 2)


def taken_duration(start: State, reached: State, displacement: Displacement) -> float:
    """The duration a decision really took (SMDP under noise, adrl/worlds/slip.py): the length of the move
    made when the agent or the box moved, else the nominal length of the intended displacement (a blocked
    move's rule above; 0 for a no-op). Without noise this is ``duration(displacement)`` to the last bit, and
    a learner computes it from what it sees: where the decision started and where it ended."""
    if reached == start:
        return duration(displacement)
    return duration((reached[0] - start[0], reached[1] - start[1]))


register_task(navigation.RULES)
register_task(box_pushing.RULES)
register_task(box_pushing_n.RULES)
TASK_KINDS: tuple[str, ...] = tuple(TASKS)
