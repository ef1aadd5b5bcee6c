"""What every party of a continuous run shares, and no obstacle: the environment, each agent and the cost oracle
know the plane's extent, the goal disc and the atomic headings; the obstacles stay with the environment and the
oracle (as a tile task's map does: adrl/worlds/tasks.py).

``PlaneTask`` is the step protocol's task for the continuous tasks (adrl/protocol/env_side.py, agent_side.py):
a component is a displacement (dx, dy) in metres (the team's: a push (axis, count), team.py), a state a point
(x, y), both of floats; the agent node builds
one from its registration's answer (docs/design.md, "Continuous maps in the distributed runtime").
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..errors import ConfigError, ProtocolError
from .plane import Plane, Point
from .tasks import CONTINUOUS_TASKS, TEAM_TASK, check_continuous_task
from .team import PUSHES, push_vector

Component = tuple[float, ...]
JointAction = tuple[Component, ...]
FRAME_FIELDS = ("origin_x", "origin_y", "width", "height", "goal_x", "goal_y", "goal_radius", "step_length",
                "headings")
"""The numbers of ``PlaneTask.frame``, in order (the registration's answer carries them: Register.srv)."""


@dataclass(frozen=True)
class PlaneTask:
    """The shared, obstacle-free description of one continuous run: kind, team size, extent, goal, headings."""

    kind: str
    num_agents: int
    origin: Point
    width: float
    height: float
    goal: Point
    goal_radius: float
    step_length: float
    headings: int

    number: ClassVar[type] = float
    """How a component's and a state's values read (the tile tasks' are ints)."""
    component_length: ClassVar[int] = 2

    def __post_init__(self) -> None:
        if self.kind not in CONTINUOUS_TASKS:
            raise ConfigError(f"task kind {self.kind!r} is not a continuous task; accepted are "
                              f"{', '.join(CONTINUOUS_TASKS)}")
        check_continuous_task(self.kind, self.num_agents)

    @property
    def team(self) -> bool:
        """The pushing team (team.py): a component is a push (axis, count), the box moves by their sum."""
        return self.kind == TEAM_TASK

    @property
    def mover(self) -> str:
        """What a joint action moves: the robot, or the team's box."""
        return "box" if self.team else "agent"

    @property
    def atomic_actions(self) -> np.ndarray:
        """The K headings at the step length (Plane.atomic_actions, computed the same way: the same bits)."""
        angles = 2.0 * math.pi * np.arange(self.headings) / self.headings
        return np.stack([self.step_length * np.cos(angles), self.step_length * np.sin(angles)], axis=1)

    @property
    def frame(self) -> tuple[float, ...]:
        """The task's numbers in FRAME_FIELDS order."""
        return (*self.origin, self.width, self.height, *self.goal, self.goal_radius, self.step_length,
                float(self.headings))

    @classmethod
    def of_frame(cls, kind: str, num_agents: int, frame: Sequence[float]) -> PlaneTask:
        """The task a registration's answer describes; ProtocolError naming what is wrong with ``frame``."""
        if len(frame) != len(FRAME_FIELDS) or not all(math.isfinite(v) for v in frame):
            raise ProtocolError(f"a continuous task's frame is {len(FRAME_FIELDS)} finite numbers "
                                f"({', '.join(FRAME_FIELDS)}), got {list(frame)}")
        ox, oy, width, height, gx, gy, radius, step, headings = (float(v) for v in frame)
        return cls(kind, num_agents, (ox, oy), width, height, (gx, gy), radius, step, int(headings))

    def initial_components(self, agent: int) -> tuple[Component, ...]:
        if self.team:
            return PUSHES  # type: ignore[return-value]
        return tuple((float(dx), float(dy)) for dx, dy in self.atomic_actions.tolist())

    def component_of(self, values: Sequence[float]) -> Component:
        return tuple(float(v) for v in values)

    def displacement(self, joint: JointAction) -> tuple[float, float]:
        if self.team:
            return push_vector(joint, self.step_length)  # type: ignore[arg-type]
        return joint[0][0], joint[0][1]

    def contains(self, joint: JointAction) -> bool:
        """True when the joint action has one finite displacement per agent."""
        return len(joint) == self.num_agents and all(
            len(c) == self.component_length and all(math.isfinite(v) for v in c) for c in joint)

    def off_map(self, point: Sequence[float]) -> str | None:
        """Why ``point`` is not a point of the plane, or None."""
        x0, y0 = self.origin
        if len(point) == 2 and all(math.isfinite(v) for v in point) and \
                x0 <= point[0] <= x0 + self.width and y0 <= point[1] <= y0 + self.height:
            return None
        return (f"{list(point)} is not a point of the plane [{x0}, {x0 + self.width}] x "
                f"[{y0}, {y0 + self.height}]")


def plane_task(plane: Plane, kind: str, num_agents: int) -> PlaneTask:
    """The shared part of ``plane`` for a run of ``kind``."""
    return PlaneTask(kind, num_agents, plane.origin, plane.width, plane.height, plane.goal, plane.goal_radius,
                     plane.step_length, plane.headings)
