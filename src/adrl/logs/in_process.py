"""Recording an in-process run: the same topics and the same message bytes a distributed run records.

The messages come from the one codec (``adrl.messages``) the nodes publish, so
this needs no ROS runtime and cannot drift from what the nodes write.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Sequence

from ..maps import TileMap
from ..messages import Wire
from ..names import DISCOVERIES_TOPIC, EPISODE_TOPIC, JOINT_ACTION_TOPIC, MAP_TOPIC, PATH_TOPIC, RUN_CONFIG_TOPIC, STATE_TOPIC
from ..worlds.environment import Discovery, EpisodeMetrics, StateObservation
from ..worlds.tasks import Component, JointAction
from .recorder import McapRecorder


class LogTap:
    """An EpisodeTap that writes every would-be message to an McapRecorder."""

    def __init__(self, recorder: McapRecorder, tile_map: TileMap, agent_ids: Sequence[str]) -> None:
        self.recorder = recorder
        self.agent_ids = list(agent_ids)
        self.wire = Wire()
        recorder.add_run_topics()
        self._path: list[tuple[int, int]] = []
        self._write(MAP_TOPIC, self.wire.occupancy_grid(tile_map))

    def write_run_config(self, payload: str) -> None:
        self._write(RUN_CONFIG_TOPIC, self.wire.run_config(payload))

    # --- EpisodeTap --------------------------------------------------------------------

    def state(self, obs: StateObservation, previous: JointAction | None) -> None:
        if obs.step == 0:
            self._path = []
        self._path.append(obs.state)
        self._write(STATE_TOPIC, self.wire.state(obs, previous, self.agent_ids))

    def answer(self, agent: int, obs: StateObservation, component: Component | None, found: list[Discovery]) -> None:
        if found:
            self._write(DISCOVERIES_TOPIC, self.wire.discoveries(self.agent_ids[agent], obs.episode, obs.step, found,
                                                                 self.agent_ids))

    def transition(self, before: StateObservation, joint: JointAction, after: StateObservation,
                   distance: float) -> None:
        self._write(JOINT_ACTION_TOPIC, self.wire.transition(before, joint, after, distance))

    def episode(self, m: EpisodeMetrics) -> None:
        self._write(EPISODE_TOPIC, self.wire.episode_summary(m))
        self._write(PATH_TOPIC, self.wire.path_markers(self._path, m.episode))

    def _write(self, topic: str, raw: bytes) -> None:
        now = time.time_ns()
        self.recorder.write(topic, raw, now, now)


def record_in_process(config: Any, path: Path) -> list[EpisodeMetrics]:
    """Run a LaunchConfig in this process and record it like a distributed run."""
    import json

    from ..maps import resolve_map
    from ..runtime.in_process import run_in_process

    with McapRecorder(path) as recorder:
        recorder.add_run_metadata({"launch": config.to_dict(), "runtime": "in-process"}, config.seed)
        tap = LogTap(recorder, resolve_map(config.world.map), config.agent_ids)
        tap.write_run_config(json.dumps({"config": {"launch": config.to_dict()}, "seed": config.seed},
                                        sort_keys=True))
        return run_in_process(config, tap=tap)
