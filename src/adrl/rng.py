"""Explicit, reproducible randomness.

Every stochastic part takes a ``RandomStream`` built on a ``numpy.random.Generator``;
parallel runs and agents get independent streams from ``SeedSequence.spawn``
(never ``seed + i``). Uniforms are drawn in blocks, which keeps the per-step cost
low and gives the same sequence whatever consumes it.
"""

from __future__ import annotations

import numpy as np

BLOCK = 4096
ROOT_SEED = 0
"""The root seed when none is given: ExperimentConfig and LaunchConfig (and from it every node) take it."""


class RandomStream:
    """Uniform draws in [0, 1) from a seeded Generator, drawn a block at a time."""

    def __init__(self, seed: np.random.SeedSequence) -> None:
        self._generator = np.random.Generator(np.random.PCG64(seed))
        self._block: list[float] = []
        self._pos = 0

    def uniform(self) -> float:
        if self._pos == len(self._block):
            self._block = self._generator.random(BLOCK).tolist()
            self._pos = 0
        value = self._block[self._pos]
        self._pos += 1
        return value

    @property
    def generator(self) -> np.random.Generator:
        return self._generator

    @property
    def unread(self) -> int:
        """Draws the generator made ahead (the rest of the block) that ``uniform`` has not returned yet."""
        return len(self._block) - self._pos

    def index(self, n: int) -> int:
        """A uniformly random index in range(n)."""
        return min(int(self.uniform() * n), n - 1)


def run_seeds(root_seed: int, runs: int) -> list[np.random.SeedSequence]:
    """One independent seed sequence per run, from one root seed."""
    return np.random.SeedSequence(root_seed).spawn(runs)


def agent_seeds(run_seed: np.random.SeedSequence, num_agents: int) -> list[np.random.SeedSequence]:
    """One independent stream per agent of a run.

    Rebuilt from the run seed's entropy and spawn key so that a process holding
    only (root seed, run index, agent index) derives the same stream.
    """
    fresh = np.random.SeedSequence(run_seed.entropy, spawn_key=run_seed.spawn_key)
    return fresh.spawn(num_agents)


ENV_STREAMS = 1 << 20
"""The environment's streams are children ENV_STREAMS (slips) and ENV_STREAMS + 1 (greedy rollouts) of a
run's seed, far above the agents' children 0..n-1: independent of every agent's, whatever the team size."""


def env_seeds(run_seed: np.random.SeedSequence) -> tuple[np.random.SeedSequence, np.random.SeedSequence]:
    """The environment's two streams of a run: the slips of its learning steps, and those of its greedy
    rollouts (which so never change what the learners see; adrl/worlds/slip.py)."""
    return tuple(np.random.SeedSequence(run_seed.entropy, spawn_key=(*run_seed.spawn_key, ENV_STREAMS + k))
                 for k in range(2))  # type: ignore[return-value]


def run_seed_of(root_seed: int, run: int) -> np.random.SeedSequence:
    """The seed of run ``run`` under a root seed, from plain integers (nodes, kernels and runners alike)."""
    return np.random.SeedSequence(root_seed, spawn_key=(run,))


def stream_for(root_seed: int, run: int, agent: int, num_agents: int) -> RandomStream:
    """The random stream of one agent of one run, from plain integers (for nodes)."""
    return RandomStream(agent_seeds(run_seed_of(root_seed, run), num_agents)[agent])
