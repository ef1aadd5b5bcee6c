"""The world the environment node hosts, from its parameters: a tile task's ``Environment`` and the tile codec, or
a continuous task's ``PlaneEnvironment`` (adrl/continuous/environment.py) and the plane codec (``PlaneWire``, its
messages in metres), with the frame viewers draw it in. One place decides it, so the node stays an adapter."""

from __future__ import annotations

from typing import NamedTuple

from ..continuous.environment import PlaneEnvironment, PlaneTeamEnvironment
from ..continuous.plane import Plane
from ..continuous.plane_task import PlaneTask, plane_task
from ..learners.registry import build_environment
from ..maps import TileMap
from ..messages import PlaneWire, Wire
from ..rng import run_seed_of
from ..views import MapFrame, tile_frame
from ..worlds.environment import Environment
from ..worlds.slip import check_slip
from ..worlds.tasks import Task
from .node_configs import EnvNodeConfig


class NodeWorld(NamedTuple):
    task: Task | PlaneTask
    environment: Environment | PlaneEnvironment
    wire: Wire
    frame: MapFrame
    """Where viewers draw the map, the start and the goal."""


def plane_view(plane: Plane, kind: str, num_agents: int) -> tuple[PlaneTask, PlaneWire, MapFrame]:
    """What every party and viewer of a run on ``plane`` shares: its task, its codec, its frame."""
    return (plane_task(plane, kind, num_agents), PlaneWire(),
            MapFrame(plane.tile, plane.origin, plane.start, plane.goal))


def node_world(config: EnvNodeConfig, tile_map: TileMap,
               resumed: Environment | PlaneEnvironment | None = None) -> NodeWorld:
    """The task, the environment (``resumed``: the one a checkpoint holds), the codec and the view frame of the
    run ``config`` describes."""
    if config.continuous:
        plane = config.plane(tile_map)
        task, wire, frame = plane_view(plane, config.task, len(config.agent_ids))
        kind = PlaneTeamEnvironment if task.team else PlaneEnvironment
        env = resumed or kind(plane, task, config.max_decisions, config.action_scope == "everywhere")
        return NodeWorld(task, env, wire, frame)
    tile_task = Task(config.task, tile_map.goal, len(config.agent_ids))  # type: ignore[arg-type]
    env = resumed or build_environment(tile_map, tile_task, config.max_decisions, config.engine,
                                       check_slip(config.slip, config.slip_model, config.task),
                                       run_seed_of(config.seed, config.run), config.greedy_rollouts)
    return NodeWorld(tile_task, env, Wire(), tile_frame(tile_map))
