"""Readable continuous runs in parts: the step protocol in-process (adrl/protocol/episode.py) between a plane's
environment (environment.py) and its learners (learner.py's ``PlaneSarsa``, team_learner.py's ``PlaneJal``), the
very parts the environment and agent nodes host.

``ProtocolRun`` gives them the compiled runs' interface (``advance``, ``greedy_path``, ``state``, ``restore``:
run.py's ``ContinuousKernel``, team_run.py's ``ContinuousTeam``), so the experiment runner runs them for
``engine: reference``, and tests/core/test_continuous.py and test_continuous_team.py hold each equal to its compiled
run episode by episode: the distributed run's parts give the compiled run's numbers.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..learners.config import LearnerConfig
from ..protocol.episode import run_episode
from ..rng import RandomStream
from ..worlds.environment import METRIC_FIELDS, METRIC_TYPES
from ..worlds.greedy import greedy_due
from .environment import PlaneEnvironment
from .learner import PlaneSarsa, follow
from .plane import Plane, Point
from .plane_task import plane_task
from .tasks import NAVIGATION_TASK


class ProtocolRun:
    """A plane's environment and its learners, run episode by episode through the in-process step loop."""

    def __init__(self, env: PlaneEnvironment, agents: Sequence[Any], episodes: int, greedy_every: int) -> None:
        self.env, self.agents = env, list(agents)
        self.total, self.every, self.episodes = episodes, greedy_every, 0

    @property
    def dropped(self) -> int:
        """Discoveries dropped because a set or the library was full (each learner counts the team's alike)."""
        return int(self.agents[0].dropped)

    def advance(self, episodes: int) -> list[tuple[Any, ...]]:
        """The next ``episodes`` episodes' metric rows (METRIC_FIELDS order)."""
        rows = []
        for _ in range(episodes):
            m = run_episode(self.env, self.agents, greedy=greedy_due(self.episodes, self.total, self.every))  # type: ignore[arg-type]
            rows.append(tuple(METRIC_TYPES[name](getattr(m, name)) for name in METRIC_FIELDS))
            self.episodes += 1
        return rows

    def greedy_path(self) -> list[Point]:
        """The greedy rollout from the start now."""
        env = self.env

        def greedy_move(p: Point) -> tuple[Point, float, bool]:
            point, distance, reached, _ = env._move(p, tuple(a.greedy_component(p) for a in self.agents))
            return point, distance, reached

        return follow(env.plane.start, greedy_move, env.max_decisions)[2]

    def state(self) -> dict[str, Any]:
        """Everything the next episodes depend on (a copy: the run goes on)."""
        return copy.deepcopy({"env": self.env, "agents": self.agents, "episodes": self.episodes})

    def restore(self, state: dict[str, Any]) -> None:
        saved = copy.deepcopy(state)
        self.env, self.agents, self.episodes = saved["env"], saved["agents"], saved["episodes"]


def plane_run(plane: Plane, learner: LearnerConfig, max_decisions: int,
              seed: np.random.SeedSequence) -> tuple[PlaneEnvironment, PlaneSarsa]:
    """The environment and the learner of one continuous navigation run, seeded as the compiled run is (its
    agent's stream: rng.agent_seeds of the run's seed): what ReadableRun, run_in_process and the nodes host."""
    task = plane_task(plane, NAVIGATION_TASK, 1)
    env = PlaneEnvironment(plane, task, max_decisions, learner.action_scope == "everywhere")
    return env, PlaneSarsa(task, 0, learner, env.oracle, RandomStream(seed))


class ReadableRun(ProtocolRun):
    """One run of linear Sarsa / Sarsa-AD on ``plane``, readable (kernel.py says the algorithm)."""

    def __init__(self, plane: Plane, learner: LearnerConfig, max_decisions: int, seed: np.random.SeedSequence,
                 episodes: int = 0, greedy_every: int = 0) -> None:
        env, agent = plane_run(plane, learner, max_decisions, seed)
        super().__init__(env, [agent], episodes, greedy_every)
