"""Compile every numba kernel once per machine, before any worker or node needs one.

numba caches compiled code on disk next to the sources (keyed by each file's size and time), so the
first process to run a kernel compiles it (20-60 s for the team kernels) and every later one loads it in
about a second. ``scripts/bootstrap.py`` runs ``compile_all`` whenever a source in adrl/learners changed, and the
experiment runner runs its kernel once in the parent before starting workers, so no two processes
compile the same kernel at once and no worker waits for a compile (docs/design.md, "Compiled kernels").
"""

from __future__ import annotations

from typing import Any

import numpy as np


def compile_all() -> None:
    """Run each kernel once on a small world (navigation's, the team kernel, a compiled agent's calls)."""
    from ..maps import resolve_map
    from .compiled_step import CompiledMove
    from .config import LearnerConfig
    from .fast_sarsa import NavigationKernel
    from .fast_team_run import TeamKernel

    seeds = np.random.SeedSequence(0).spawn(2)
    NavigationKernel(resolve_map("g1"), LearnerConfig(), 50, seeds[0]).advance(1)
    tile_map = resolve_map("box9")
    TeamKernel(tile_map, _box9_task(), [("jal-ad", LearnerConfig(discovery="potential"))] * 2, 50, seeds).advance(1)
    CompiledMove(tile_map, _box9_task())
    compile_agent()


def _box9_task() -> Any:
    from ..maps import resolve_map
    from ..worlds.tasks import Task

    tile_map = resolve_map("box9")
    return Task("box-pushing", tile_map.goal, 2, extent=(tile_map.width, tile_map.height))


def compile_agent() -> None:
    """Every call of a compiled agent, once: an agent node runs this before it registers, so a cold cache
    is compiled before the run starts and never while the environment waits for an answer."""
    from ..auth import TAG_LENGTH
    from ..geometry import CostOracle
    from ..maps import resolve_map
    from ..messages import Wire
    from ..rng import RandomStream
    from ..worlds.environment import Discovery, StateObservation
    from .compiled_answer import CompiledAnswer
    from .compiled_learner import CompiledLearner
    from .config import LearnerConfig

    tile_map, task = resolve_map("box9"), _box9_task()
    learner = CompiledLearner(task, 0, LearnerConfig(discovery="potential"), CostOracle(tile_map),
                              RandomStream(np.random.SeedSequence(0)))
    obs = StateObservation(0, 0, tile_map.start, 0.0, False, False, ())
    component = learner.act(obs)
    state = Wire().state(obs._replace(step=1), (component, (0,)), ["x", "y"])
    answer = CompiledAnswer(learner, "x", bytes(TAG_LENGTH),  # with a key: its tag is compiled too
                            np.array([0, 1, 0], np.int64), np.array(component, np.int64))
    answer.take(state)  # the agent node's usual step
    learner.learn((component, (0,)))
    learner.apply(Discovery(1, 0, 0, tile_map.start, ((1,), (1,))))
    learner.finish(obs._replace(step=1, terminal=True))
    learner.greedy_component(tile_map.start)
    learner.__setstate__(learner.__getstate__())  # what its checkpoints call (adrl/runtime/run_checkpoints.py)


if __name__ == "__main__":
    compile_all()
