"""The environment node's team: who registered, under which session and from which host (Register.srv)."""

from __future__ import annotations

from typing import Any

from adrl.auth import registration_tag_problem
from adrl.maps import TileMap
from adrl.runtime.node_configs import EnvNodeConfig


class Team:
    """Answers Register requests: an agent id of the run's, tagged with its key when the run has a secret,
    and once per session (a repeat from the same session, whose answer was lost, is answered again)."""

    def __init__(self, config: EnvNodeConfig, tile_map: TileMap, keys: dict[str, bytes] | None,
                 rejections: Any, log: Any) -> None:
        self.config, self.tile_map, self.keys, self.rejections, self.log = config, tile_map, keys, rejections, log
        self.registered: dict[str, str] = {}
        """Each registered agent's learner."""
        self.sessions: dict[str, str] = {}
        """Each registered agent's session token: a repeat from it is answered again."""
        self.hosts: dict[str, str] = {}
        """Each registered agent's host, to name it when it falls silent."""

    def complete(self) -> bool:
        return len(self.registered) == len(self.config.agent_ids)

    def register(self, request: Any, response: Any) -> Any:
        config, agent_id = self.config, request.agent_id
        repeated = bool(request.session) and self.sessions.get(agent_id) == request.session
        problem = None
        if self.keys is not None and agent_id in self.keys:
            problem = registration_tag_problem(self.keys[agent_id], bytes(request.tag), agent_id, request.learner,
                                               request.session, request.host)
        if agent_id not in config.agent_ids:
            response.accepted = False
            response.message = f"agent id {agent_id!r} is not configured; configured ids are {list(config.agent_ids)}"
        elif problem is not None:
            response.accepted = False
            response.message = (f"registration of {agent_id!r} refused ({problem}): it must carry the tag of the "
                                f"agent's key, derived from the run's secret")
        elif agent_id in self.registered and not repeated:
            response.accepted = False
            response.message = f"agent id {agent_id!r} is already registered (duplicate agent)"
        else:
            self.registered[agent_id] = request.learner
            self.sessions[agent_id] = request.session
            self.hosts[agent_id] = request.host or "an unnamed host"
            response.accepted = True
            response.message = f"{config.task} on {self.tile_map.name}, {config.episodes} episodes"
            response.index = config.agent_ids.index(agent_id)
        response.agent_ids = list(config.agent_ids)
        response.task = config.task
        response.goal = list(self.tile_map.goal)
        response.extent = [self.tile_map.width, self.tile_map.height]
        response.episodes = config.episodes
        response.greedy_every = config.greedy_every
        if not response.accepted:
            self.rejections.reject(problem or "registration", response.message)
        elif not repeated:
            self.log.info(f"agent {agent_id!r} ({request.learner}) registered from {self.hosts[agent_id]}")
        return response
