"""Navigation (section 4.1): one agent, components (dx, dy), A0 = the 8 atomic moves.

Reward 1 on reaching the goal, 0 otherwise; a blocked move earns 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ...maps import ATOMIC_MOVES
from ..task_types import CompiledRules, Component, Displacement, JointAction


@dataclass(frozen=True)
class Navigation:
    name: str = "navigation"
    agents: tuple[int, int] = (1, 1)
    component_length: int = 2
    mover: str = "agent"
    blocked_reward: float = 0.0
    compiled: CompiledRules | None = None

    def initial_components(self, agent: int) -> tuple[Component, ...]:
        return ATOMIC_MOVES

    def displacement(self, joint: JointAction) -> Displacement:
        (dx, dy), = joint
        return dx, dy

    def combine(self, first: JointAction, second: JointAction, displacement: Displacement) -> JointAction | None:
        return (displacement,)

    def well_formed(self, component: Component) -> bool:
        return True


def _displacement(rules: Any, joint: Any) -> tuple[int, int]:
    return joint[0, 0], joint[0, 1]


def _combine(rules: Any, first: Any, second: Any, dx: int, dy: int, out: Any) -> bool:
    out[0, 0], out[0, 1] = dx, dy
    return True


RULES = Navigation(compiled=CompiledRules(_displacement, _combine))
