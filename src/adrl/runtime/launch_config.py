"""The launcher's YAML file: one distributed run (world, team, episodes, seed, recording).

Example (``launch/box_pushing.yaml``)::

    world: {task: box-pushing, map: box9, max_decisions: 1000}
    episodes: 300
    seed: 0
    learner: {alpha: 0.25, gamma: 0.9, epsilon: 0.01, delta: 0.1}
    agents:
      - {id: x, learner: jal-ad@0.1}
      - {id: y, learner: jal-ad@0.1, params: {epsilon: 0.05}}
    record: true
"""

from __future__ import annotations

import dataclasses
import os
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ..errors import ConfigError
from ..learners.config import LearnerConfig
from ..learners.registry import check_spec
from ..worlds.tasks import TASK_KINDS, Task

AGENT_ID = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class AgentSpec:
    """One member of the team."""

    id: str
    """Agent id (letters, digits, underscore; it becomes part of the node name)."""
    learner: str = "jal-ad"
    """Learner spec: a variant, independent, observer, 'module:Class' or an entry point."""
    params: dict[str, Any] = field(default_factory=dict)
    """LearnerConfig overrides for this agent only."""


@dataclass(frozen=True)
class WorldSpec:
    task: str = "box-pushing"
    """navigation, box-pushing or box-pushing-n."""
    map: str = "box9"
    """Shipped map name or map file path."""
    max_decisions: int = 1000
    """Episode cap on decisions."""


@dataclass(frozen=True)
class LaunchConfig:
    """Everything one distributed run needs; saved in its output folder."""

    world: WorldSpec = field(default_factory=WorldSpec)
    agents: tuple[AgentSpec, ...] = (AgentSpec("x"), AgentSpec("y"))
    episodes: int = 300
    """Episodes to run (>= 1)."""
    seed: int = 0
    """Root seed; agent i of run r uses SeedSequence(seed).spawn(...)[r].spawn(n)[i]."""
    run: int = 0
    """Run index under the root seed."""
    learner: LearnerConfig = field(default_factory=LearnerConfig)
    """Learner parameters shared by the team (each agent's params override them)."""
    record: bool = True
    """Record the run to run.mcap in the output folder."""
    output: str = ""
    """Output folder; empty: runs/launch-TIMESTAMP."""
    domain_id: int | None = None
    """ROS_DOMAIN_ID; None: a free one is picked (so parallel runs never cross-talk)."""
    resend_period: float = 1.0
    """Seconds before the environment resends an unanswered state."""

    def __post_init__(self) -> None:
        if self.world.task not in TASK_KINDS:
            raise ConfigError(f"world.task={self.world.task!r} is unknown; accepted are {', '.join(TASK_KINDS)}")
        ids = [a.id for a in self.agents]
        for agent_id in ids:
            if not isinstance(agent_id, str) or not AGENT_ID.match(agent_id):
                raise ConfigError(f"agent id {agent_id!r} is not accepted; use letters, digits and '_', "
                                  "starting with a letter")
        if len(set(ids)) != len(ids):
            raise ConfigError(f"agent ids {ids} are not distinct")
        Task(self.world.task, (0, 0), len(ids))  # type: ignore[arg-type]
        for agent in self.agents:
            check_spec(agent.learner)
            self.agent_learner_config(agent)
        for name in ("episodes",):
            if not isinstance(getattr(self, name), int) or getattr(self, name) < 1:
                raise ConfigError(f"{name}={getattr(self, name)!r} must be a whole number >= 1")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"seed={self.seed!r} must be a whole number >= 0")
        if self.domain_id is not None and not (0 <= self.domain_id <= 101):
            raise ConfigError(f"domain_id={self.domain_id} is out of range; accepted is 0..101 (or omit it)")

    @property
    def agent_ids(self) -> tuple[str, ...]:
        return tuple(a.id for a in self.agents)

    def agent_learner_config(self, agent: AgentSpec) -> LearnerConfig:
        known = {f.name for f in dataclasses.fields(LearnerConfig)}
        bad = sorted(set(agent.params) - known)
        if bad:
            raise ConfigError(f"agent {agent.id!r}: unknown learner params {bad}; accepted are {sorted(known)}")
        return dataclasses.replace(self.learner, **agent.params)

    def to_dict(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        data["agents"] = [dataclasses.asdict(a) for a in self.agents]
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "<config>") -> LaunchConfig:
        if not isinstance(data, dict):
            raise ConfigError(f"{source}: expected a mapping at the top level, got {type(data).__name__}")
        data = dict(data)
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"{source}: unknown keys {unknown}; accepted are {sorted(known)}")
        try:
            world = WorldSpec(**(data.pop("world", None) or {}))
            agents = tuple(AgentSpec(**a) for a in data.pop("agents", None) or [])
            learner = LearnerConfig(**(data.pop("learner", None) or {}))
        except TypeError as err:
            raise ConfigError(f"{source}: {err}") from err
        if not agents:
            raise ConfigError(f"{source}: 'agents' must list at least one agent ({{id: ..., learner: ...}})")
        return cls(world=world, agents=agents, learner=learner, **data)

    @classmethod
    def load(cls, path: str | Path) -> LaunchConfig:
        """Read a launch file; learner plugins in its folder or the working directory become importable."""
        for folder in (str(Path(path).resolve().parent), os.getcwd()):
            if folder not in sys.path:
                sys.path.insert(0, folder)
        try:
            data = yaml.safe_load(Path(path).read_text())
        except OSError as err:
            raise ConfigError(f"cannot read launch file {path}: {err.strerror}") from err
        except yaml.YAMLError as err:
            raise ConfigError(f"{path}: not valid YAML: {err}") from err
        return cls.from_dict(data, str(path))
