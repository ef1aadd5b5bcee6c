"""Compile every numba kernel once per machine, before any worker or node needs one.

numba caches compiled code on disk next to the sources (keyed by each file's size and time), so the
first process to run a kernel compiles it (20-60 s for the team kernels) and every later one loads it in
about a second. A kernel is compiled once per task (its rules are compiled into it: adrl/kernels/rules.py),
so ``compile_all`` runs each kernel on every task whose module names compiled rules.
``scripts/bootstrap.py`` runs ``compile_all`` whenever a source in adrl/kernels changed, and the
experiment runner runs its kernel once in the parent before starting workers, so no two processes
compile the same kernel at once and no worker waits for a compile (docs/design.md, "Compiled kernels").
"""

from __future__ import annotations

import numpy as np

from ..maps import resolve_map
from ..worlds.tasks import TASKS, Task
from .rules import compiled_tasks
from .tables import DISCOVERY_MODES, JAL, Member

WARM_MEMBER = Member(agent=0, kind=JAL, discovery=DISCOVERY_MODES["potential"], alpha=0.5, gamma=0.9, epsilon=0.1,
                     delta=0.0, q_backup=False, test_final_window=False)
"""A learner to compile with: only the types of its values reach the compiler."""
WARM_MAPS = {"navigation": "g1", "box-pushing": "box9", "box-pushing-n": "box9"}
"""A small shipped map per task to compile on (a task not named here is compiled on box9)."""


def warm_task(kind: str, agents: int | None = None) -> Task:
    """A task of ``kind`` on its warm map, with the fewest agents it takes (or ``agents``)."""
    tile_map = resolve_map(WARM_MAPS.get(kind, "box9"))
    return Task(kind, tile_map.goal, agents or TASKS[kind].agents[0], extent=(tile_map.width, tile_map.height))


def compile_all() -> None:
    """Run each kernel once on a small world: navigation's, and per task the team kernel, the environment's
    compiled move and a compiled agent's calls."""
    from .move import CompiledMove
    from .navigation_run import NavigationKernel
    from .team_run import TeamKernel

    seeds = np.random.SeedSequence(0).spawn(2)
    NavigationKernel(resolve_map("g1"), WARM_MEMBER, 50, seeds[0]).advance(1)
    for kind in compiled_tasks():
        task = warm_task(kind)
        tile_map = resolve_map(WARM_MAPS.get(kind, "box9"))
        members = [Member(**{**WARM_MEMBER.__dict__, "agent": i}) for i in range(task.num_agents)]
        TeamKernel(tile_map, task, members, 50, seeds[:task.num_agents]).advance(1)
        CompiledMove(tile_map, task)
        compile_agent(kind)


def compile_agent(kind: str = "box-pushing") -> None:
    """Every call of a compiled agent of a task, once: an agent node runs this before it registers, so a
    cold cache is compiled before the run starts and never while the environment waits for an answer."""
    from ..auth import TAG_LENGTH
    from ..geometry import CostOracle
    from ..messages import Wire
    from ..rng import RandomStream
    from ..worlds.environment import Discovery, StateObservation
    from .agent import CompiledLearner
    from .wire import CompiledAnswer

    task = warm_task(kind, 2 if TASKS[kind].agents[1] >= 2 else 1)
    tile_map = resolve_map(WARM_MAPS.get(kind, "box9"))
    learner = CompiledLearner(task, WARM_MEMBER, CostOracle(tile_map), RandomStream(np.random.SeedSequence(0)))
    obs = StateObservation(0, 0, tile_map.start, 0.0, False, False, ())
    component = learner.act(obs)
    names = ["x", "y"][:task.num_agents]
    others = tuple(task.initial_components(j)[0] for j in range(1, task.num_agents))
    state = Wire().state(obs._replace(step=1), (component, *others), names)
    answer = CompiledAnswer(learner, "x", bytes(TAG_LENGTH),  # with a key: its tag is compiled too
                            np.array([0, 1, 0], np.int64), np.array(component, np.int64))
    answer.take(state)  # the agent node's usual step
    learner.learn((component, *others))
    discovered = tuple(task.initial_components(j)[-1] for j in range(task.num_agents))
    learner.apply(Discovery(1, 0, 0, tile_map.start, discovered))
    learner.finish(obs._replace(step=1, terminal=True))
    learner.greedy_component(tile_map.start)
    learner.__setstate__(learner.__getstate__())  # what its checkpoints call (adrl/runtime/run_checkpoints.py)


if __name__ == "__main__":
    compile_all()
