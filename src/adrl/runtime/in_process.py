"""A launch file's run without ROS: the reference the distributed run must match exactly."""

from __future__ import annotations

from typing import Any

from ..continuous.environment import PlaneEnvironment
from ..continuous.readable_run import plane_run
from ..continuous.tasks import TEAM_TASK
from ..continuous.team_learner import team_run
from ..learners.registry import build_team_run
from ..learners.variants import variant_config
from ..maps import resolve_map
from ..protocol.episode import EpisodeTap, run_episode
from ..protocol.events import Event
from ..rng import agent_seeds, run_seed_of
from ..worlds.environment import Environment, EpisodeMetrics
from ..worlds.greedy import greedy_due
from .launch_config import LaunchConfig


def run_in_process(config: LaunchConfig, episodes: int | None = None, tap: EpisodeTap | None = None,
                   events: dict[str, list[Event]] | None = None) -> list[EpisodeMetrics]:
    """The per-episode metrics of ``config`` run in this process (first ``episodes`` only, if given);
    ``tap`` sees what the distributed runtime would publish, ``events`` gets each protocol side's events."""
    env: Environment | PlaneEnvironment
    agents: list[Any]
    if config.continuous:  # the readable plane run (its numbers are the compiled run's: tests/core/test_continuous*.py)
        agent, plane = config.agents[0], config.world.plane(resolve_map(config.world.map))
        learner = variant_config(agent.learner, config.agent_learner_config(agent))
        seeds = agent_seeds(run_seed_of(config.seed, config.run), len(config.agents))
        if config.world.task == TEAM_TASK:
            env, agents = team_run(plane, learner, config.world.max_decisions, seeds)
        else:
            env, robot = plane_run(plane, learner, config.world.max_decisions, seeds[0])
            agents = [robot]
    else:
        members = [(a.learner, config.agent_learner_config(a)) for a in config.agents]
        env, agents = build_team_run(config.world.task, config.world.map, config.world.max_decisions, members,
                                     config.seed, config.run, config.engine, config.slip, config.greedy_rollouts)
    count = config.episodes if episodes is None else episodes
    return [run_episode(env, agents, tap, config.agent_ids, greedy_due(env.episode + 1, config.episodes,  # type: ignore[arg-type]
                                                                       config.greedy_every), events)
            for _ in range(count)]
