"""Checkpoints of distributed runs: every node's state at the same episode boundaries.

After episode e with ``checkpoint_due(e, ...)`` (every ``checkpoint_every`` episodes, default 100), each node writes
``RUNDIR/checkpoints/<node>/<episodes>.ckpt`` at the same point of the step protocol: the environment
once the episode (and its greedy rollout) is closed and the next episode's first state is built, before
it goes out; each agent once it has answered the episode's last state. All random streams are in them,
so a run that goes on from a boundary every node reached (``common_boundary``) gives the numbers of an
undisturbed run, whenever the fault came (docs/design.md, "Faults and restarts"). The oracle keeps no
state. Each node keeps its newest KEEP files, each with a MAC by the node's own key (adrl/auth/keys.py,
``PartyKeys.own``; the launcher, which made the keys, verifies them all); a refused one
(adrl/checkpoint_files.py) is named in one line and an older boundary is used.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..checkpoint_files import CheckpointRefused, read_checkpoint, write_checkpoint

FOLDER = "checkpoints"
CHECKPOINT_EVERY = 100
"""The launch files' default: about 1% of a run's time, from the measured cost (benchmarks/bench_faults.py:
+2.4% of a box9 run with one every 50 episodes, +8.9% with one every 10; 12-16 ms each in the lockstep)."""
KEEP = 3
"""Boundaries each node keeps: a node that died just after its write, or just before it, still shares one."""
ENV_NODE = "env"


def agent_node(agent_id: str) -> str:
    """The checkpoint folder of an agent."""
    return f"agent_{agent_id}"


def checkpoint_due(episode: int, episodes: int, every: int) -> bool:
    """True when a checkpoint follows episode ``episode`` (0-based) of a run of ``episodes`` (none after the last)."""
    return every > 0 and (episode + 1) % every == 0 and episode + 1 < episodes


class NodeCheckpoints:
    """One node's checkpoints in a run folder, with a MAC by ``key`` (the node's own); with
    ``allow_other_version``, those another version of adrl wrote are read too."""

    def __init__(self, run_dir: Path, node: str, config_hash: str, key: bytes, allow_other_version: bool = False
                 ) -> None:
        self.folder = Path(run_dir) / FOLDER / node
        self.node, self.hash, self.key, self.allow_other_version = node, config_hash, key, allow_other_version

    def path(self, episodes: int) -> Path:
        return self.folder / f"{episodes:09d}.ckpt"

    def save(self, episodes: int, payload: Any, externals: dict[str, Any] | None = None) -> int:
        """The state after ``episodes`` finished episodes; the oldest beyond KEEP are removed. Its size in bytes."""
        size = write_checkpoint(self.path(episodes), {"config": self.hash, "node": self.node, "episodes": episodes},
                                payload, self.key, externals)
        for old in self.boundaries()[KEEP:]:
            self.path(old).unlink(missing_ok=True)
        return size

    def boundaries(self) -> list[int]:
        """The boundaries this node has files for, newest first (not yet verified)."""
        if not self.folder.is_dir():
            return []
        return sorted((int(p.stem) for p in self.folder.glob("*.ckpt") if p.stem.isdigit()), reverse=True)

    def _expect(self, episodes: int) -> dict[str, Any]:
        return {"config": self.hash, "node": self.node, "episodes": episodes}

    def load(self, episodes: int, externals: dict[str, Any] | None = None) -> Any:
        return read_checkpoint(self.path(episodes), self._expect(episodes), self.key, externals,
                               allow_other_version=self.allow_other_version)[1]

    def verified(self, episodes: int) -> str | None:
        """None when the file at ``episodes`` is whole and this run's (its MAC matches); else why not, in one
        line. Nothing is unpickled."""
        try:
            read_checkpoint(self.path(episodes), self._expect(episodes), self.key, unpickle=False,
                            allow_other_version=self.allow_other_version)
        except CheckpointRefused as err:
            return str(err)
        return None


def common_boundary(run_dir: Path, node_keys: Mapping[str, bytes], config_hash: str,
                    allow_other_version: bool = False) -> tuple[int, list[str]]:
    """The newest boundary at which every node (``node_keys``: each node's own key) has a good checkpoint (0:
    none, start over), and one line for each file refused on the way."""
    stores = [NodeCheckpoints(run_dir, node, config_hash, key, allow_other_version)
              for node, key in node_keys.items()]
    refused: list[str] = []
    candidates = set.intersection(*(set(s.boundaries()) for s in stores)) if stores else set()
    for episodes in sorted(candidates, reverse=True):
        problems = [p for p in (s.verified(episodes) for s in stores) if p is not None]
        if not problems:
            return episodes, refused
        refused += [f"{p}; using an older boundary" for p in problems]
    return 0, refused
