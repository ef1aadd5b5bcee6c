"""The rules of each kind of task, one module each (registered in ``adrl.worlds.tasks``)."""

__all__ = [
    "box_pushing", "box_pushing_n", "navigation"
]
