"""The continuous tasks by name: each kind's team sizes (docs/design.md, "Continuous maps"). Apart from the tile
tasks' registry (adrl/worlds/tasks.py): their states are corners, these are points, and only the compiled runs
and the Gymnasium world step them."""

from __future__ import annotations

from ..errors import ConfigError

CONTINUOUS_TASKS: dict[str, tuple[int, int]] = {"continuous-navigation": (1, 1), "continuous-box-pushing": (2, 4)}
"""Each continuous task's accepted team sizes, inclusive: one robot (run.py), or a team pushing a box (team.py)."""
NAVIGATION_TASK = "continuous-navigation"
TEAM_TASK = "continuous-box-pushing"


def check_continuous_task(kind: str, num_agents: int) -> None:
    """ConfigError in one line for a team size the task does not take."""
    low, high = CONTINUOUS_TASKS[kind]
    if not low <= num_agents <= high:
        raise ConfigError(f"task {kind!r} takes {low}..{high} agents, got num_agents={num_agents}")
