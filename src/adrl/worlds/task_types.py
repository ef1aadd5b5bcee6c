"""The words of tasks: components, joint actions, displacements, and what the rules of one kind of task
must say (``TaskRules``). Apart from ``tasks.py`` so that the rules' modules (``task_rules/``) and the
registry (``tasks.py``) import one way."""

from __future__ import annotations

from typing import Protocol

__all__ = ["Component", "Displacement", "JointAction", "TaskRules"]

Component = tuple[int, ...]
JointAction = tuple[Component, ...]
Displacement = tuple[int, int]


class TaskRules(Protocol):
    """The rules of one kind of task (one module in ``task_rules/``)."""

    @property
    def name(self) -> str: ...

    @property
    def agents(self) -> tuple[int, int]:
        """Accepted team sizes, inclusive."""
        ...

    @property
    def component_length(self) -> int: ...

    @property
    def blocked_reward(self) -> float:
        """Reward when the joint action is infeasible and nothing moves."""
        ...

    @property
    def mover(self) -> str:
        """What the state is the position of: ``agent`` (navigation) or ``box`` (the viewers' frames, adrl/views.py)."""
        ...

    def initial_components(self, agent: int) -> tuple[Component, ...]:
        """A0 of one agent (the same in every state)."""
        ...

    def displacement(self, joint: JointAction) -> Displacement:
        """Where the joint action means to move the agent or the box."""
        ...

    def combine(self, first: JointAction, second: JointAction, displacement: Displacement) -> JointAction | None:
        """The joint action a_{s1 s3} for a displacement made by two joint actions, or None when the
        task's components cannot express it."""
        ...

    def well_formed(self, component: Component) -> bool:
        """A component of the right shape (its length is checked by Task)."""
        ...
