"""Q(s, .) over joint actions as a dense array, one axis per agent.

Axis a is indexed by agent a's component set in its append-only order, so a
discovery that grows a set appends a slice along that axis. The expected value
of each own component under independent models of the other agents is then
one tensor contraction (JAL's action selection), whatever the number of agents.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from itertools import product

import numpy as np

from ..worlds.tasks import Component, JointAction

InitFn = Callable[[JointAction], float]


class JointTable:
    """A mapping joint action -> value backed by an n-dimensional array."""

    def __init__(self, sets: Sequence[Sequence[Component]], init: InitFn) -> None:
        self._index: list[dict[Component, int]] = [{c: k for k, c in enumerate(own)} for own in sets]
        self._components: list[list[Component]] = [list(own) for own in sets]
        self.values = np.empty(tuple(len(own) for own in sets))
        for cell in np.ndindex(self.values.shape):
            self.values[cell] = init(self._joint(cell))

    def _cell(self, joint: JointAction) -> tuple[int, ...]:
        index = self._index
        if len(joint) == 1:
            return (index[0][joint[0]],)
        if len(joint) == 2:
            return index[0][joint[0]], index[1][joint[1]]
        return tuple(i[c] for i, c in zip(index, joint, strict=False))

    def _joint(self, cell: tuple[int, ...]) -> JointAction:
        return tuple(own[k] for own, k in zip(self._components, cell, strict=False))

    def __getitem__(self, joint: JointAction) -> float:
        return float(self.values[self._cell(joint)])

    def __setitem__(self, joint: JointAction, value: float) -> None:
        self.values[self._cell(joint)] = value

    def __len__(self) -> int:
        return int(self.values.size)

    def grow(self, sets: Sequence[Sequence[Component]], init: InitFn) -> None:
        """Take the components appended to ``sets`` since the last call; new cells get ``init``."""
        old_shape = self.values.shape
        for axis, own in enumerate(sets):
            for component in own[len(self._components[axis]):]:
                self._index[axis][component] = len(self._components[axis])
                self._components[axis].append(component)
        new_shape = tuple(len(own) for own in self._components)
        if new_shape == old_shape:
            return
        grown = np.empty(new_shape)
        grown[tuple(slice(0, n) for n in old_shape)] = self.values
        for cell in product(*(range(n) for n in new_shape)):
            if any(k >= n for k, n in zip(cell, old_shape, strict=False)):
                grown[cell] = init(self._joint(cell))
        self.values = grown

    def expected_values(self, agent: int, marginals: Sequence[np.ndarray]) -> list[float]:
        """For each component of ``agent``: sum over the others' components of Q times their probabilities.

        ``marginals`` holds one probability vector per other agent, in agent order. The others' axes are
        summed out from the last to the first, each term by term in component order (``contract``): one
        fixed order of roundings, so the numbers do not depend on the BLAS build, and the compiled kernel
        (adrl/kernels/choice.py) sums in the same order to the same bits.
        """
        values = self.values
        others = [a for a in range(values.ndim) if a != agent]
        for axis, probabilities in zip(reversed(others), reversed(list(marginals)), strict=False):
            values = contract(values, axis, probabilities)
        return values.tolist()  # type: ignore[no-any-return]


def contract(values: np.ndarray, axis: int, probabilities: np.ndarray) -> np.ndarray:
    """sum_k values[..., k, ...] * p[k] along ``axis``, added k = 0, 1, ... in order."""
    moved = np.moveaxis(values, axis, 0)
    total = moved[0] * probabilities[0]
    for k in range(1, len(probabilities)):
        total = total + moved[k] * probabilities[k]
    return total
