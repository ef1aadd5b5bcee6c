"""Per-state action sets A_t(s) of every agent, grown by discoveries.

Both the environment (to count sample complexity and to validate actions) and
every learner keep one; since every discovery is relayed to every party, the
copies stay equal without anyone reading another's memory.
"""

from __future__ import annotations

from ..geometry import State
from .tasks import Component, JointAction, Task


class ActionSets:
    """A_t(s) per agent; a state gets A_0 the first time it is seen."""

    def __init__(self, task: Task) -> None:
        self._task = task
        self._initial = [task.initial_components(i) for i in range(task.num_agents)]
        self._sets: dict[State, list[list[Component]]] = {}
        self.new_total = 0
        """Sum over seen states and agents of |A_t(s) - A_0(s)|."""

    def __contains__(self, state: State) -> bool:
        return state in self._sets

    def get(self, state: State) -> list[list[Component]]:
        sets = self._sets.get(state)
        if sets is None:
            sets = [list(a0) for a0 in self._initial]
            self._sets[state] = sets
        return sets

    def size(self, state: State) -> int:
        """Sum over agents of |A_t(s)|: one decision's contribution to sample complexity."""
        return sum(len(s) for s in self.get(state))

    def has_joint(self, state: State, joint: JointAction) -> bool:
        sets = self.get(state)
        return all(component in own for component, own in zip(joint, sets, strict=False))

    def add(self, state: State, joint: JointAction) -> list[int]:
        """Append each agent's component to its set at state; returns the agents whose set grew."""
        grown = []
        for agent, (component, own) in enumerate(zip(joint, self.get(state), strict=False)):
            if component not in own:
                own.append(component)
                grown.append(agent)
        self.new_total += len(grown)
        return grown

    def states(self) -> list[State]:
        return list(self._sets)
