"""The words of tasks: components, joint actions, displacements, and what the rules of one kind of task
must say (``TaskRules``). Apart from ``tasks.py`` so that the rules' modules (``task_rules/``) and the
registry (``tasks.py``) import one way."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple, Protocol

__all__ = ["CompiledRules", "Component", "Displacement", "JointAction", "TaskRules"]

Component = tuple[int, ...]
JointAction = tuple[Component, ...]
Displacement = tuple[int, int]


class CompiledRules(NamedTuple):
    """A task's rules over arrays, for the compiled engine: plain functions numba compiles into each kernel
    (adrl/kernels/rules.py). A joint action is an (N, 2) int array (a one-int component as (d, 0));
    ``rules`` is the task's numba type and is not read. Each mirrors the readable method of its name, and
    tests hold the two equal (tests/core/test_task_rules.py)."""

    displacement: Callable[[Any, Any], tuple[int, int]]
    """(rules, joint) -> (dx, dy)."""
    combine: Callable[[Any, Any, Any, int, int, Any], bool]
    """(rules, first, second, dx, dy, out) -> whether the components can express (dx, dy); the joint
    action into ``out``."""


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

    @property
    def compiled(self) -> CompiledRules | None:
        """The same rules over arrays for the compiled engine, or None (the task then runs on the reference
        engine only)."""
        ...
