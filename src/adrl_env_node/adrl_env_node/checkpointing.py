"""The environment node's checkpoints (adrl/runtime/run_checkpoints.py): what it keeps at a boundary.

At a boundary the episode (and its greedy rollout) is closed and the next episode's first state is built
but not yet sent: the snapshot holds the environment (its ledger, counters and the relays the next state
carries), that state, how many episodes are finished, what the node has published and how many messages
of each topic the recording holds (all flushed). A run going on from it keeps that many rows of
episodes.csv (written and flushed row by row) and exactly those messages of the recording, and sends that
state first; so a snapshot's size does not grow with the run's length.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from adrl.auth import PartyKeys
from adrl.checkpoint_files import CheckpointRefused
from adrl.errors import AdrlError
from adrl.runtime.node_configs import EnvNodeConfig
from adrl.runtime.run_checkpoints import ENV_NODE, NodeCheckpoints, checkpoint_due
from adrl.worlds.environment import Environment, EpisodeMetrics, StateObservation


@dataclass(frozen=True)
class EnvSnapshot:
    environment: Environment
    observation: StateObservation
    """The next episode's first state, to be sent."""
    episodes: int
    """Episodes finished: the rows of episodes.csv that stay."""
    made: dict[str, int]
    """Messages per topic the run made (EnvNode.made)."""
    sent: dict[str, int]
    """Those of them published (EnvNode.sent)."""
    recorded: dict[str, int] | None
    """Messages per topic in the recording (None: the run records nothing)."""


class EnvCheckpoints:
    def __init__(self, config: EnvNodeConfig, keys: PartyKeys | None) -> None:
        """``keys``: the environment's (its own key is its checkpoints' MAC); a config with checkpoint_dir has
        a key file (EnvNodeConfig)."""
        self.config = config
        self.store = NodeCheckpoints(Path(config.checkpoint_dir), ENV_NODE, config.checkpoint_hash, keys.own,
                                     config.allow_other_version) if config.checkpoint_dir and keys else None
        self._closes_to_stop: int | None = None
        """After stop_soon: episode ends still to close before the checkpoint the run stops at."""

    def stop_soon(self) -> None:
        """SIGUSR1 (its launcher got SIGTERM): checkpoint at the second episode end from now and stop there. The
        agents, signalled first, checkpoint at every episode end from then on, so they all have that one (an
        agent may have answered the first end before its signal)."""
        if self.store is not None and self._closes_to_stop is None:
            self._closes_to_stop = 2

    @property
    def stopped(self) -> bool:
        return self._closes_to_stop == 0

    def at_end(self, finished: EpisodeMetrics | None, goes_on: bool) -> tuple[bool, bool]:
        """After a step: (checkpoint now, then stop) when it closed an episode the run goes on after."""
        if finished is None or not goes_on or self.store is None:
            return False, False
        if self._closes_to_stop is not None:
            self._closes_to_stop -= 1
        due = checkpoint_due(finished.episode, self.config.episodes, self.config.checkpoint_every)
        return due or self.stopped, self.stopped

    def save(self, snapshot: EnvSnapshot) -> None:
        assert self.store is not None
        self.store.save(snapshot.episodes, snapshot)

    def resumed(self) -> EnvSnapshot | None:
        """The snapshot to go on from (``resume_from``); None: a fresh start. Its episodes stay in episodes.csv
        (EpisodeTable keeps them, and says so in one line when the table lacks some)."""
        if not self.config.resume_from:
            return None
        if self.store is None:
            raise AdrlError(f"resume_from={self.config.resume_from} needs checkpoint_dir (the run folder)")
        try:
            snapshot: EnvSnapshot = self.store.load(self.config.resume_from)
        except CheckpointRefused as err:
            raise AdrlError(str(err)) from None
        return snapshot
