"""Navigation (section 4.1): one agent, components (dx, dy), A0 = the 8 atomic moves.

Reward 1 on reaching the goal, 0 otherwise; a blocked move earns 0.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...maps import ATOMIC_MOVES
from ..task_types import Component, Displacement, JointAction


@dataclass(frozen=True)
class Navigation:
    name: str = "navigation"
    agents: tuple[int, int] = (1, 1)
    component_length: int = 2
    mover: str = "agent"
    blocked_reward: float = 0.0

    def initial_components(self, agent: int) -> tuple[Component, ...]:
        return ATOMIC_MOVES

    def displacement(self, joint: JointAction) -> Displacement:
        (dx, dy), = joint
        return dx, dy

    def combine(self, first: JointAction, second: JointAction, displacement: Displacement) -> JointAction | None:
        return (displacement,)

    def well_formed(self, component: Component) -> bool:
        return True


RULES = Navigation()
