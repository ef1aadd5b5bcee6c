"""Box pushing with two agents (section 4.3): agent 0 pushes along x, agent 1 along y.

Components (d,), A0 = {-1, 0, +1}; the joint action (dx, dy) is the box's
displacement; +1 at the goal, -1 when the box is blocked, 0 otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..task_types import CompiledRules, Component, Displacement, JointAction


@dataclass(frozen=True)
class BoxPushing:
    name: str = "box-pushing"
    agents: tuple[int, int] = (2, 2)
    component_length: int = 1
    mover: str = "box"
    blocked_reward: float = -1.0
    compiled: CompiledRules | None = None

    def initial_components(self, agent: int) -> tuple[Component, ...]:
        return ((-1,), (0,), (1,))

    def displacement(self, joint: JointAction) -> Displacement:
        return joint[0][0], joint[1][0]

    def combine(self, first: JointAction, second: JointAction, displacement: Displacement) -> JointAction | None:
        return ((displacement[0],), (displacement[1],))

    def well_formed(self, component: Component) -> bool:
        return True


def _displacement(rules: Any, joint: Any) -> tuple[int, int]:
    return joint[0, 0], joint[1, 0]


def _combine(rules: Any, first: Any, second: Any, dx: int, dy: int, out: Any) -> bool:
    out[0, 0], out[0, 1], out[1, 0], out[1, 1] = dx, 0, dy, 0
    return True


RULES = BoxPushing(compiled=CompiledRules(_displacement, _combine))
