"""The pushing team on a continuous plane (task ``continuous-box-pushing``, the paper's section 6): n agents push a
box, a disc of ``world.robot_radius``, each with a force of one step length along x or along y, or not at all.

A component is an agent's push, a whole number of step lengths along one axis, kept as (axis, count) with axis
0 = x, 1 = y (count 0: no push). The box moves by the sum of the team's pushes under the moves' rule (moves.py:
clipped at the goal disc, blocked in place); the team is paid 1 at the goal, the box tasks' -1 when the box is
blocked, 0 otherwise. A discovered displacement splits per agent as the sum of the agent's own two pushes when they
share an axis (or one is no push), else it is not expressible: the rule of the tile task box-pushing-n
(adrl/worlds/task_rules/box_pushing_n.py), over real pushes (docs/design.md, "A pushing team on continuous maps").
"""

from __future__ import annotations

PUSHES: tuple[tuple[int, int], ...] = ((0, 0), (0, 1), (0, -1), (1, 1), (1, -1))
"""A0 of every agent as (axis, count): no push, +x, -x, +y, -y."""
BLOCKED_REWARD = -1.0
"""The team's reward when the box is blocked (the tile box tasks')."""
NO_PUSH = (0, 0)
PUSH_SLOTS = 8
"""Most pushes one agent may hold in one region (A0's five and three discovered); beyond, dropped and counted."""


def combine(first: tuple[int, int], second: tuple[int, int]) -> tuple[int, int] | None:
    """One agent's part of a discovered displacement: the sum of its two pushes when they share an axis or one is
    no push (a sum of zero is no push), else None."""
    if first[1] == 0:
        return second
    if second[1] == 0:
        return first
    if first[0] != second[0]:
        return None
    total = first[1] + second[1]
    return (first[0], total) if total else NO_PUSH


def push_vector(pushes: list[tuple[int, int]] | tuple[tuple[int, int], ...], step_length: float) -> tuple[float, float]:
    """The box's displacement under the team's pushes, summed in agent order (every runtime sums it so: the
    same bits)."""
    dx, dy = 0.0, 0.0
    for axis, count in pushes:
        if axis == 0:
            dx += count * step_length
        else:
            dy += count * step_length
    return dx, dy


def team_reward(reached: bool, displacement: tuple[float, float], distance: float) -> float:
    """1 at the goal, BLOCKED_REWARD when the pushes would move the box and it stays, else 0."""
    moved = displacement[0] != 0.0 or displacement[1] != 0.0
    return 1.0 if reached else (BLOCKED_REWARD if moved and distance == 0.0 else 0.0)
