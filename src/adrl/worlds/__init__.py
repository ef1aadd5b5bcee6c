"""Worlds: tasks (task_rules/ holds one module per kind), action sets, the environment and its
metrics, the greedy rollout.

Each module is public API; ``__all__`` names them (import what you use, e.g.
``from adrl.worlds.environment import ...``: importing the package alone loads nothing heavy)."""

__all__ = [
    "action_sets",
    "environment",
    "greedy",
    "task_rules",
    "task_types",
    "tasks"
]
