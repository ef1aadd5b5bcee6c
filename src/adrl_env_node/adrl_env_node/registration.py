"""The environment node's team: who registered, under which session and from which host (Register.srv).

With keys (adrl/auth/tags.py), joining takes two rounds: a request without the run's nonce is answered with
it (tagged over the agent's session, so the agent knows it is this run's), and the registration itself must
carry the nonce and its tag. A registration recorded in another run carries another nonce and is refused
(``stale_nonce``) without taking the id, so a replay cannot lock the real agent out.
"""

from __future__ import annotations

import secrets
from typing import Any

from adrl.auth import NONCE_LENGTH, PartyKeys, agent_party, registered_tag, registration_tag_problem, session_key
from adrl.maps import TileMap
from adrl.runtime.node_configs import EnvNodeConfig


class Team:
    """Answers Register requests: an agent id of the run's, tagged with the key it shares with the environment
    when the run has keys, and once per session (a repeat from the same session, whose answer was lost, is
    answered again)."""

    def __init__(self, config: EnvNodeConfig, tile_map: TileMap, keys: PartyKeys | None,
                 rejections: Any, log: Any, frame: tuple[float, ...] = ()) -> None:
        self.config, self.tile_map, self.keys, self.rejections, self.log = config, tile_map, keys, rejections, log
        self.frame = frame
        """A continuous task's frame (PlaneTask.frame), told to every agent; empty on a tile task."""
        self.nonce = secrets.token_bytes(NONCE_LENGTH) if keys is not None else b""
        """This run's nonce: every registration and every session key of the run covers it."""
        self.registered: dict[str, str] = {}
        """Each registered agent's learner."""
        self.sessions: dict[str, str] = {}
        """Each registered agent's session token: a repeat from it is answered again."""
        self.session_keys: dict[str, bytes] = {}
        """Each registered agent's session key (with keys): its answers' tags and its tag on every state."""
        self.hosts: dict[str, str] = {}
        """Each registered agent's host, to name it when it falls silent."""

    def complete(self) -> bool:
        return len(self.registered) == len(self.config.agent_ids)

    def state_keys(self) -> list[bytes] | None:
        """The session keys a state is tagged with, in agent order (None: a run without keys)."""
        return None if self.keys is None else [self.session_keys[a] for a in self.config.agent_ids]

    def register(self, request: Any, response: Any) -> Any:
        config, agent_id = self.config, request.agent_id
        pair = self.keys.with_peer(agent_party(agent_id)) if self.keys is not None and agent_id in \
            config.agent_ids else None
        repeated = bool(request.session) and self.sessions.get(agent_id) == request.session
        nonce = bytes(request.nonce)
        problem = None
        if pair is not None and nonce != self.nonce:
            problem = "stale_nonce" if nonce else None
        elif pair is not None:
            problem = registration_tag_problem(pair, bytes(request.tag), nonce, agent_id, request.learner,
                                               request.session, request.host)
        response.accepted = False
        if agent_id not in config.agent_ids:
            response.message = f"agent id {agent_id!r} is not configured; configured ids are {list(config.agent_ids)}"
        elif pair is not None and not nonce:
            response.message = "this run's nonce: register again with it"
        elif problem is not None:
            response.message = (f"registration of {agent_id!r} refused ({problem}): it must carry this run's nonce "
                                f"and the tag of the key agent {agent_id!r} shares with the environment")
        elif agent_id in self.registered and not repeated:
            response.message = f"agent id {agent_id!r} is already registered (duplicate agent)"
        else:
            self.registered[agent_id] = request.learner
            self.sessions[agent_id] = request.session
            self.hosts[agent_id] = request.host or "an unnamed host"
            if pair is not None:
                self.session_keys[agent_id] = session_key(pair, self.nonce, request.session)
            response.accepted = True
            response.message = f"{config.task} on {self.tile_map.name}, {config.episodes} episodes"
            response.index = config.agent_ids.index(agent_id)
        response.agent_ids = list(config.agent_ids)
        response.task = config.task
        response.goal = list(self.tile_map.goal)
        response.extent = [self.tile_map.width, self.tile_map.height]
        response.frame = list(self.frame)
        response.episodes = config.episodes
        response.greedy_every = config.greedy_every
        if pair is not None:
            response.nonce = list(self.nonce)
            response.tag = list(registered_tag(pair, self.nonce, request.session, response))
        if not response.accepted and not (pair is not None and not nonce):
            self.rejections.reject(problem or "registration", response.message)
        elif response.accepted and not repeated:
            self.log.info(f"agent {agent_id!r} ({request.learner}) registered from {self.hosts[agent_id]}")
        return response
