"""Run the same configuration in-process and as nodes, for comparison."""

from __future__ import annotations

from pathlib import Path

from adrl.experiments.episode import run_episode
from adrl.experiments.runner import build_team_run
from adrl.runtime.launch_config import LaunchConfig
from adrl.runtime.report import metric_rows, read_episodes


def in_process_rows(config: LaunchConfig) -> list[tuple]:
    """The same run as ``config`` in-process: what the nodes must reproduce exactly."""
    members = [(a.learner, config.agent_learner_config(a)) for a in config.agents]
    env, agents = build_team_run(config.world.task, config.world.map, config.world.max_decisions, members,
                                 config.seed, config.run)
    return metric_rows([run_episode(env, agents) for _ in range(config.episodes)])


def distributed_rows(out: Path) -> list[tuple]:
    return metric_rows(read_episodes(out / "episodes.csv"))
