"""Tasks: who the agents are, what each may do, and how their components combine.

A task is the map-free knowledge every party shares (the environment and each
agent): the goal, each agent's atomic component set A0, how a joint action
becomes a displacement of the agent or the box, and how a displacement found by
the discovery test splits back into one component per agent. The map itself is
known only to the environment and to the cost oracle.

A component is a tuple of ints; a joint action is a tuple of components, one
per agent, in agent order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from ..errors import ConfigError
from ..geometry import State
from ..maps import ATOMIC_MOVES

Component = tuple[int, ...]
JointAction = tuple[Component, ...]
Displacement = tuple[int, int]
TaskKind = Literal["navigation", "box-pushing", "box-pushing-n"]
TASK_KINDS: tuple[str, ...] = ("navigation", "box-pushing", "box-pushing-n")
ORIENTED_PUSHES: tuple[Component, ...] = ((0, 0), (1, 0), (-1, 0), (0, 1), (0, -1))


@dataclass(frozen=True)
class Task:
    """The shared, map-free description of a task.

    Kinds:
        navigation: one agent, components (dx, dy), A0 = the 8 atomic moves;
            reward 1 on reaching the goal, 0 otherwise (a blocked move gives 0).
        box-pushing: the paper's section 4.3; agent 0 pushes along x and agent 1
            along y, components (d,), A0 = {-1, 0, +1}; +1 at the goal, -1 when
            the box is blocked, 0 otherwise.
        box-pushing-n: the paper's section 6 plan; n agents, each pushes along x
            or along y per step, components (px, py) with at most one non-zero,
            A0 = {(0,0), (+-1,0), (0,+-1)}; the box moves by the vector sum.
    """

    kind: TaskKind
    goal: State
    num_agents: int = 1

    def __post_init__(self) -> None:
        if self.kind not in TASK_KINDS:
            raise ConfigError(f"task kind {self.kind!r} is unknown; accepted are {', '.join(TASK_KINDS)}")
        expected = {"navigation": (1, 1), "box-pushing": (2, 2), "box-pushing-n": (1, 16)}[self.kind]
        if not expected[0] <= self.num_agents <= expected[1]:
            raise ConfigError(
                f"task {self.kind!r} takes {expected[0]}..{expected[1]} agents, got num_agents={self.num_agents}"
            )

    @property
    def component_length(self) -> int:
        return 1 if self.kind == "box-pushing" else 2

    @property
    def blocked_reward(self) -> float:
        """Reward when the joint action is infeasible and nothing moves."""
        return 0.0 if self.kind == "navigation" else -1.0

    def initial_components(self, agent: int) -> tuple[Component, ...]:
        """A0 of one agent (the same in every state)."""
        if self.kind == "navigation":
            return ATOMIC_MOVES
        if self.kind == "box-pushing":
            return ((-1,), (0,), (1,))
        return ORIENTED_PUSHES

    def displacement(self, joint: JointAction) -> Displacement:
        """Where the joint action means to move the agent or the box."""
        if self.kind == "navigation":
            (dx, dy), = joint
            return dx, dy
        if self.kind == "box-pushing":
            return joint[0][0], joint[1][0]
        return sum(c[0] for c in joint), sum(c[1] for c in joint)

    def combine(self, first: JointAction, second: JointAction, displacement: Displacement) -> JointAction | None:
        """The joint action a_{s1 s3} for a displacement made by two joint actions.

        None when it cannot be expressed in the task's components (section 6: an
        agent's two pushes must share an orientation, or one must be zero, and
        the per-agent sums must add up to the displacement actually made).
        """
        if self.kind == "navigation":
            return (displacement,)
        if self.kind == "box-pushing":
            return ((displacement[0],), (displacement[1],))
        joint = tuple((a[0] + b[0], a[1] + b[1]) for a, b in zip(first, second))
        if any(px != 0 and py != 0 for px, py in joint):
            return None
        if self.displacement(joint) != displacement:
            return None
        return joint

    def contains(self, joint: JointAction) -> bool:
        """True when the joint action has one well-formed component per agent."""
        if len(joint) != self.num_agents:
            return False
        for component in joint:
            if len(component) != self.component_length:
                return False
            if self.kind == "box-pushing-n" and component[0] != 0 and component[1] != 0:
                return False
        return True


def duration(displacement: Displacement) -> float:
    """Execution time of an action for SMDP discounting: its nominal length.

    Equal to c(s, s') when the move is feasible; for a blocked move the agent
    stays, and the duration stays the nominal length (docs/design.md, "Moves, rewards and discounting").
    """
    return math.sqrt(displacement[0] ** 2 + displacement[1] ** 2)
