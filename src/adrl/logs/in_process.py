"""Recording an in-process run: the same topics and the same message bytes a distributed run records.

The messages come from the one codec (``adrl.messages``) the nodes publish, so
this needs no ROS runtime and cannot drift from what the nodes write.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from contextlib import closing
from pathlib import Path
from typing import Any

from ..geometry import State
from ..json_files import dumps
from ..maps import TileMap
from ..messages import Wire
from ..names import DISCOVERIES_TOPIC, EPISODE_TOPIC, JOINT_ACTION_TOPIC, RUN_CONFIG_TOPIC, STATE_TOPIC
from ..views import MapFrame, RunViews
from ..worlds.environment import Discovery, EpisodeMetrics, StateObservation
from ..worlds.tasks import Component, JointAction, Task
from .live import LiveServer
from .recorder import McapRecorder
from .sinks import MessageSink, add_run_topics, joined


class LogTap:
    """An EpisodeTap that writes every would-be message to a sink (the recording, a live server, or both)."""

    def __init__(self, sink: MessageSink, tile_map: TileMap, task: Any, agent_ids: Sequence[str],
                 noisy: bool = False, wire: Wire | None = None, frame: MapFrame | None = None) -> None:
        self.sink = sink
        self.agent_ids = list(agent_ids)
        self.wire = wire if wire is not None else Wire()
        """The codec (a continuous task's: PlaneWire) and the view frame (adrl/runtime/node_worlds.py)."""
        self.views = RunViews(self.wire, tile_map, task, agent_ids, noisy, frame)
        add_run_topics(sink, self.wire.topic_types)
        for topic, raw in self.views.latched():
            self._write(topic, raw)

    def write_run_config(self, payload: str) -> None:
        self._write(RUN_CONFIG_TOPIC, self.wire.run_config(payload))

    # --- EpisodeTap --------------------------------------------------------------------

    def state(self, obs: StateObservation, previous: JointAction | None) -> None:
        for topic, raw in self.views.step(obs, previous):
            self._write(topic, raw)
        self._write(STATE_TOPIC, self.wire.state(obs, previous, self.agent_ids))

    def answer(self, agent: int, obs: StateObservation, component: Component | None, found: list[Discovery]) -> None:
        if found:
            self._write(DISCOVERIES_TOPIC, self.wire.discoveries(self.agent_ids[agent], obs.episode, obs.step, found,
                                                                 self.agent_ids))

    def transition(self, before: StateObservation, joint: JointAction, after: StateObservation,
                   distance: float, intended: State) -> None:
        self.views.aimed(intended)
        self._write(JOINT_ACTION_TOPIC, self.wire.transition(before, joint, after, distance, intended))

    def episode(self, m: EpisodeMetrics) -> None:
        self._write(EPISODE_TOPIC, self.wire.episode_summary(m))
        self._write(*self.views.episode_end(m))

    def _write(self, topic: str, raw: bytes) -> None:
        now = time.time_ns()
        self.sink.write(topic, raw, now, now)


def record_in_process(config: Any, path: Path | None, foxglove: str = "") -> list[EpisodeMetrics]:
    """Run a LaunchConfig in this process and record it like a distributed run (to ``path``, and live to a
    Foxglove server on ``foxglove``, [HOST:]PORT, when given)."""

    from ..maps import resolve_map
    from ..runtime.in_process import run_in_process
    from ..runtime.node_worlds import plane_view

    tile_map = resolve_map(config.world.map)
    task: Any
    wire: Wire
    frame: MapFrame | None
    if config.continuous:
        task, wire, frame = plane_view(config.world.plane(tile_map), config.world.task, len(config.agent_ids))
    else:
        task, wire, frame = Task(config.world.task, tile_map.goal, len(config.agent_ids)), Wire(), None
    sinks: list[MessageSink] = []
    if path is not None:
        recorder = McapRecorder(path)
        recorder.add_run_metadata({"launch": config.to_dict(), "runtime": "in-process"}, config.seed)
        sinks.append(recorder)
    if foxglove:
        live = LiveServer(foxglove, wire.topic_types)
        print(f"serving Foxglove on {live.url}", flush=True)
        sinks.append(live)
    with closing(joined(sinks)) as sink:
        tap = LogTap(sink, tile_map, task, config.agent_ids, config.slip.on, wire, frame)
        tap.write_run_config(dumps({"config": {"launch": config.to_dict()}, "seed": config.seed},
                                   sort_keys=True))
        return run_in_process(config, tap=tap)
