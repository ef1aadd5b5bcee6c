"""What a run shows to viewers (Foxglove, RViz, ``ros2 bag play``): frames, the clock, the map and paths.

Built once here for both runtimes: the environment node publishes and records
these bytes, the in-process recorder records the same ones, and a live
Foxglove server is fed from either (docs/design.md, "Frames and the clock").

Frames: ``map`` is the root (on a tile task one metre per tile, corner (0, 0) at the origin; on a continuous
task the plane's own metres, its map's resolution and origin: ``MapFrame``).
``/tf_static`` holds map -> ``goal`` and map -> ``start``. ``/tf`` holds, at
every step, map -> ``agent_<id>`` in navigation, and map -> ``box`` with
box -> ``agent_<id>`` in box pushing: each agent stands on the side of the box
it last pushed from (a ring around the box until it pushes). When decisions can
slip, map -> ``intended`` is where the last joint action aimed (its end without the
slip), so a viewer shows the intended end beside where the agent or the box is.

Clock: every message of a step carries the step's time, taken once when the
environment produced the state (``Wire.begin_step``); ``/clock`` carries the
same time, so a player can run on sim time.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

from .geometry import State
from .maps import TileMap
from .messages import Wire
from .names import CLOCK_TOPIC, MAP_FRAME, MAP_TOPIC, PATH_TOPIC, TF_STATIC_TOPIC, TF_TOPIC
from .worlds.environment import EpisodeMetrics, StateObservation
from .worlds.tasks import JointAction, Task

GOAL_FRAME = "goal"
START_FRAME = "start"
INTENDED_FRAME = "intended"
"""Under noise, where the last joint action aimed the agent or the box (beside where it is: adrl/worlds/slip.py)."""
BOX_FRAME = "box"
PUSH_OFFSET = 0.35
"""How far (in tiles) an agent's frame stands from the box it pushes."""


def agent_frame(agent_id: str) -> str:
    return f"agent_{agent_id}"


class Transform(NamedTuple):
    """A child frame's position in its parent frame (no rotation: the grid has none); a tuple, built per step."""

    parent: str
    child: str
    x: float
    y: float


class MapFrame(NamedTuple):
    """Where the map sits in frame ``map`` and where its start and goal are: a tile task's grid at one metre per
    tile from (0, 0), a continuous task's plane in metres at its map's own resolution and origin."""

    tile: float
    origin: tuple[float, float]
    start: tuple[float, float]
    goal: tuple[float, float]


def tile_frame(tile_map: TileMap) -> MapFrame:
    return MapFrame(1.0, (0.0, 0.0), (float(tile_map.start[0]), float(tile_map.start[1])),
                    (float(tile_map.goal[0]), float(tile_map.goal[1])))


def static_frames(frame: MapFrame) -> list[Transform]:
    return [Transform(MAP_FRAME, GOAL_FRAME, *frame.goal), Transform(MAP_FRAME, START_FRAME, *frame.start)]


class BodyFrames:
    """The moving frames of a run, step by step; remembers where each box pusher stands."""

    def __init__(self, task: Task, agent_ids: Sequence[str]) -> None:
        self.task = task
        self.frames = [agent_frame(a) for a in agent_ids]
        n = len(self.frames)
        self._ring = [(PUSH_OFFSET * math.cos(math.pi * (1.25 + 2 * i / n)),
                       PUSH_OFFSET * math.sin(math.pi * (1.25 + 2 * i / n))) for i in range(n)]
        self._sides = list(self._ring)
        self._side_of: dict[tuple[int, tuple[int, ...]], tuple[float, float] | None] = {}
        """(agent, component) -> where the agent stands after pushing with it (None: it did not push)."""
        self._moves_agent = task.mover == "agent"

    def at(self, state: State, previous: JointAction | None) -> list[Transform]:
        x, y = float(state[0]), float(state[1])
        if self._moves_agent:
            return [Transform(MAP_FRAME, frame, x, y) for frame in self.frames]
        if previous is None:
            self._sides = list(self._ring)
        else:
            for agent, component in enumerate(previous):
                key = (agent, component)
                side = self._side_of[key] if key in self._side_of else self._side_of.setdefault(
                    key, self._side(agent, previous))
                if side is not None:
                    self._sides[agent] = side
        return [Transform(MAP_FRAME, BOX_FRAME, x, y)] + [
            Transform(BOX_FRAME, frame, *side) for frame, side in zip(self.frames, self._sides, strict=False)]

    def _side(self, agent: int, joint: JointAction) -> tuple[float, float] | None:
        """Opposite the agent's own share of the box's displacement (the joint action with the others idle)."""
        idle = (0,) * self.task.component_length
        push = self.task.displacement(tuple(c if i == agent else idle for i, c in enumerate(joint)))
        length = math.hypot(*push)
        return (-PUSH_OFFSET * push[0] / length + 0.0, -PUSH_OFFSET * push[1] / length + 0.0) if length else None


class RunViews:
    """The viewer messages of one run, as (topic, CDR bytes), in the order they are published."""

    def __init__(self, wire: Wire, tile_map: TileMap, task: Task, agent_ids: Sequence[str], noisy: bool = False,
                 frame: MapFrame | None = None) -> None:
        self.wire = wire
        self.tile_map = tile_map
        self.frame = frame if frame is not None else tile_frame(tile_map)
        self.bodies = BodyFrames(task, agent_ids)
        self.noisy = noisy
        """Decisions can slip: every step also shows the ``intended`` frame."""
        self._aimed: State | None = None
        self.path: list[State] = []
        """The corners of the current episode so far."""
        self._episode = -1
        self._previous: tuple[int, list[State]] = (-1, [])
        """The episode before and its corners: its end is sent after the next episode's first state."""

    def latched(self) -> list[tuple[str, bytes]]:
        """Sent once at the start, kept for late joiners: the map and the static frames."""
        return [(MAP_TOPIC, self.wire.occupancy_grid(self.tile_map, self.frame.tile, self.frame.origin)),
                (TF_STATIC_TOPIC, self.wire.tf(static_frames(self.frame)))]

    def step(self, obs: StateObservation, previous: JointAction | None) -> list[tuple[str, bytes]]:
        """A new state: ``begin`` and then its ``frames``."""
        self.begin(obs)
        return self.frames(obs, previous)

    def begin(self, obs: StateObservation) -> None:
        """A new state: starts the step's time (every message until the next state carries it). A greedy
        rollout's states move the frames but are not the episode's path."""
        self.wire.begin_step()
        if obs.episode != self._episode:
            self._previous = (self._episode, self.path)
            self._episode, self.path = obs.episode, []
        if not obs.greedy:
            self.path.append(obs.state)

    def aimed(self, intended: State) -> None:
        """The joint action just executed aimed at ``intended``: the next state's ``intended`` frame."""
        self._aimed = intended

    def frames(self, obs: StateObservation, previous: JointAction | None) -> list[tuple[str, bytes]]:
        """The clock and the moving frames of the state ``begin`` started (the environment node sends them
        after the state itself, while the agents think)."""
        frames = self.bodies.at(obs.state, previous)
        if self.noisy:
            aimed = self._aimed if previous is not None and self._aimed is not None and not obs.greedy else obs.state
            frames = [*frames, Transform(MAP_FRAME, INTENDED_FRAME, float(aimed[0]), float(aimed[1]))]
        self._aimed = None
        return [(CLOCK_TOPIC, self.wire.clock()), (TF_TOPIC, self.wire.tf(frames))]

    def path_of(self, episode: int) -> list[State]:
        """The corners of the current or the previous episode."""
        return self.path if episode == self._episode else self._previous[1] if episode == self._previous[0] else []

    def episode_end(self, metrics: EpisodeMetrics) -> tuple[str, bytes]:
        """The path of a finished episode, a line strip in the map."""
        return PATH_TOPIC, self.wire.path_markers(self.path_of(metrics.episode), metrics.episode)
