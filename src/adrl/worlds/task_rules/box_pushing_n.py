"""Box pushing with n agents and overlapping action spaces (the paper's section 6 plan).

Each agent pushes with magnitude 1 along x or along y per step, or not at all:
components (px, py) with at most one non-zero, A0 = {(0,0), (+-1,0), (0,+-1)};
the box moves by the vector sum. A discovered displacement splits per agent as
the sum of the agent's own two pushes when they share an orientation (or one is
zero), and otherwise is not expressible (docs/design.md, "Box pushing").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..task_types import CompiledRules, Component, Displacement, JointAction

ORIENTED_PUSHES: tuple[Component, ...] = ((0, 0), (1, 0), (-1, 0), (0, 1), (0, -1))


@dataclass(frozen=True)
class BoxPushingN:
    name: str = "box-pushing-n"
    agents: tuple[int, int] = (1, 16)
    component_length: int = 2
    mover: str = "box"
    blocked_reward: float = -1.0
    compiled: CompiledRules | None = None

    def initial_components(self, agent: int) -> tuple[Component, ...]:
        return ORIENTED_PUSHES

    def displacement(self, joint: JointAction) -> Displacement:
        return sum(c[0] for c in joint), sum(c[1] for c in joint)

    def combine(self, first: JointAction, second: JointAction, displacement: Displacement) -> JointAction | None:
        joint = tuple((a[0] + b[0], a[1] + b[1]) for a, b in zip(first, second, strict=False))
        if any(not self.well_formed(c) for c in joint) or self.displacement(joint) != displacement:
            return None
        return joint

    def well_formed(self, component: Component) -> bool:
        return component[0] == 0 or component[1] == 0


def _displacement(rules: Any, joint: Any) -> tuple[int, int]:
    dx, dy = 0, 0
    for j in range(joint.shape[0]):
        dx += joint[j, 0]
        dy += joint[j, 1]
    return dx, dy


def _combine(rules: Any, first: Any, second: Any, dx: int, dy: int, out: Any) -> bool:
    sx, sy = 0, 0
    for j in range(first.shape[0]):
        out[j, 0] = first[j, 0] + second[j, 0]
        out[j, 1] = first[j, 1] + second[j, 1]
        if out[j, 0] != 0 and out[j, 1] != 0:  # well_formed: along one axis
            return False
        sx += out[j, 0]
        sy += out[j, 1]
    return sx == dx and sy == dy


RULES = BoxPushingN(compiled=CompiledRules(_displacement, _combine))
