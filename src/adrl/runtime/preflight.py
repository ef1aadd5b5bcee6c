"""Everything about a run that can be checked before a process starts (docs/design.md, "Bad input").

A launch file that types well can still name a map that does not load, a
plugin that is no learner, or a learner whose first action is outside its own
set; found after four processes started, that is "node 'agent x' died" and a
log tail. Here it is one line, before anything starts.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import AdrlError, ConfigError
from ..learners.registry import build_team_run
from ..protocol.learner import LEARNER_METHODS, as_component
from ..worlds.tasks import TASKS
from .launch_config import LaunchConfig


def check_run(config: LaunchConfig, out: Path | None = None) -> None:
    """Load the map, build the team as every runtime builds it, and let each learner act once at the start."""
    if out is not None:
        check_output_folder(out)
    if config.loggers.tensorboard:
        from ..experiments.tensorboard import check_logdir

        check_logdir(config.loggers.tensorboard)
    if config.continuous:  # its plane and its variant were checked reading the file; the learner is adrl's own
        return
    members = [(a.learner, config.agent_learner_config(a)) for a in config.agents]
    if config.engine == "compiled" and TASKS[config.world.task].compiled is not None:
        from ..kernels.warm import compile_agent

        compile_agent(config.world.task)  # here, once: agents starting together then load it instead of each compiling it
    try:
        env, agents = build_team_run(config.world.task, config.world.map, config.world.max_decisions, members,
                                     config.seed, config.run, config.engine, config.slip, config.greedy_rollouts)
    except AdrlError:
        raise
    except Exception as err:
        raise ConfigError(f"a learner of the team could not be built: {type(err).__name__}: {err}") from None
    obs = env.reset()
    for index, (spec, learner) in enumerate(zip(config.agents, agents, strict=False)):
        who = f"agent {spec.id!r} (learner {spec.learner!r})"
        missing = [m for m in LEARNER_METHODS if not callable(getattr(learner, m, None))]
        if missing:
            raise ConfigError(f"{who} is not a learner: it lacks {', '.join(missing)}; a learner has "
                              f"{', '.join(LEARNER_METHODS)} (adrl.protocol.learner, docs/agent-contract.md)")
        try:
            component = learner.act(obs)
        except Exception as err:
            raise ConfigError(f"{who}: act() at the start state raised {type(err).__name__}: {err}") from None
        try:
            env.check_component(index, as_component(component))
        except AdrlError as err:
            raise ConfigError(f"{who}: its first action is refused: {err}") from None


def check_output_folder(out: Path) -> None:
    """The run folder must be a folder this process can write (it is created if missing)."""
    existing = next((p for p in (out, *out.parents) if p.exists()), None)
    if existing is not None and not existing.is_dir():
        raise ConfigError(f"output folder {out}: {existing} is a file; give a folder path")
    if existing is not None and not os.access(existing, os.W_OK | os.X_OK):
        raise ConfigError(f"output folder {out}: {existing} is not writable")
