"""Recording an in-process run: the same topics and messages a distributed run records.

Messages are CDR-encoded in pure Python (mcap-ros2-support's encoder) from the
installed message definitions, so this needs no ROS runtime.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Callable, Sequence

from mcap_ros2._dynamic import serialize_dynamic

from ..maps import TileMap
from ..names import (
    DISCOVERIES_TOPIC, EPISODE_TOPIC, JOINT_ACTION_TOPIC, MAP_FRAME, MAP_TOPIC, PATH_TOPIC, RECORDED_TOPICS,
    RUN_CONFIG_TOPIC, RUN_CONFIG_TYPE, STATE_TOPIC,
)
from ..worlds.environment import Discovery, EpisodeMetrics, StateObservation
from ..worlds.tasks import Component, JointAction
from .msgdefs import full_definition
from .recorder import McapRecorder


def _flat(joint: JointAction | None) -> tuple[list[int], int]:
    if not joint:
        return [], 0
    return [v for c in joint for v in c], len(joint[0])


class LogTap:
    """An EpisodeTap that writes every would-be message to an McapRecorder."""

    def __init__(self, recorder: McapRecorder, tile_map: TileMap, agent_ids: Sequence[str]) -> None:
        self.recorder = recorder
        self.agent_ids = list(agent_ids)
        self._encoders: dict[str, Callable[[Any], bytes]] = {}
        recorder.add_run_topics()
        self._path: list[tuple[int, int]] = []
        self._write(MAP_TOPIC, {
            "header": self._header(), "info": {
                "map_load_time": {"sec": 0, "nanosec": 0}, "resolution": 1.0, "width": tile_map.width,
                "height": tile_map.height, "origin": {"position": {"x": 0.0, "y": 0.0, "z": 0.0},
                                                      "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}},
            "data": [100 if ch == "#" else 0 for row in tile_map.rows for ch in row],
        })

    def write_run_config(self, payload: str) -> None:
        self._write(RUN_CONFIG_TOPIC, {"data": payload})

    # --- EpisodeTap --------------------------------------------------------------------

    def state(self, obs: StateObservation, previous: JointAction | None) -> None:
        if obs.step == 0:
            self._path = []
        self._path.append(obs.state)
        flat, length = _flat(previous)
        self._write(STATE_TOPIC, {
            "header": self._header(), "episode": obs.episode, "step": obs.step, "state": list(obs.state),
            "reward": float(obs.reward), "terminal": obs.terminal, "truncated": obs.truncated,
            "joint_action": flat, "component_length": length,
            "discoveries": [self._discovery(d) for d in obs.discoveries],
        })

    def answer(self, agent: int, obs: StateObservation, component: Component | None, found: list[Discovery]) -> None:
        if found:
            self._write(DISCOVERIES_TOPIC, {"header": self._header(), "agent_id": self.agent_ids[agent],
                                            "episode": obs.episode, "step": obs.step,
                                            "actions": [self._discovery(d) for d in found]})

    def transition(self, before: StateObservation, joint: JointAction, after: StateObservation,
                   distance: float) -> None:
        flat, length = _flat(joint)
        self._write(JOINT_ACTION_TOPIC, {
            "header": self._header(), "episode": before.episode, "step": before.step, "state": list(before.state),
            "joint_action": flat, "component_length": length, "reward": float(after.reward),
            "next_state": list(after.state), "terminal": after.terminal, "distance": float(distance),
        })

    def episode(self, m: EpisodeMetrics) -> None:
        self._write(EPISODE_TOPIC, {
            "header": self._header(), "episode": m.episode, "path_length": float(m.path_length),
            "decisions": m.decisions, "sample_complexity": m.sample_complexity, "new_actions": m.new_actions,
            "episode_return": float(m.episode_return), "steps": m.steps, "truncated": m.truncated,
        })
        header = self._header()
        self._write(PATH_TOPIC, {"markers": [{
            "header": header, "ns": "adrl_path", "id": 0, "type": 4, "action": 0,
            "pose": {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
            "scale": {"x": 0.1, "y": 0.0, "z": 0.0}, "color": {"r": 0.1, "g": 0.4, "b": 0.9, "a": 1.0},
            "lifetime": {"sec": 0, "nanosec": 0}, "frame_locked": False,
            "points": [{"x": float(x), "y": float(y), "z": 0.05} for x, y in self._path], "colors": [],
            "texture_resource": "", "texture": {"header": header, "format": "", "data": []},
            "uv_coordinates": [], "text": f"episode {m.episode}", "mesh_resource": "",
            "mesh_file": {"filename": "", "data": []}, "mesh_use_embedded_materials": False,
        }]})

    # --- helpers -----------------------------------------------------------------------

    def _discovery(self, d: Discovery) -> dict[str, Any]:
        flat, length = _flat(d.joint)
        agent = self.agent_ids[d.agent] if 0 <= d.agent < len(self.agent_ids) else ""
        return {"agent_id": agent, "episode": d.episode, "step": d.step, "state": list(d.state),
                "joint_action": flat, "component_length": length}

    @staticmethod
    def _header() -> dict[str, Any]:
        now = time.time_ns()
        return {"stamp": {"sec": now // 10**9, "nanosec": now % 10**9}, "frame_id": MAP_FRAME}

    def _write(self, topic: str, message: dict[str, Any]) -> None:
        type_name = RECORDED_TOPICS[topic][0] if topic in RECORDED_TOPICS else RUN_CONFIG_TYPE
        encoder = self._encoders.get(type_name)
        if encoder is None:
            encoder = serialize_dynamic(type_name, full_definition(type_name))[type_name]
            self._encoders[type_name] = encoder
        now = time.time_ns()
        self.recorder.write(topic, encoder(message), now, now)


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
