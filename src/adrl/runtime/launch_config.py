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
    network: {discovery: localhost}   # or subnet, static (peers: [...]), server (server: HOST:PORT)
    low_latency: false                # true: CPUs kept out of deep idle while the run is on (root)
"""

from __future__ import annotations

import dataclasses
import os
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..continuous.tasks import CONTINUOUS_TASKS, check_continuous_task
from ..errors import ConfigError
from ..experiments.config import CONTINUOUS_WORLD_KEYS, Loggers, WorldSection, check_tile_learner
from ..learners.config import LearnerConfig
from ..learners.registry import ENGINE, check_engine, check_spec, plugin_imports
from ..learners.variants import one_delta, variant_config
from ..maps import resolve_map
from ..ranges import Range, check_range, check_ranges
from ..rng import ROOT_SEED
from ..validation import STRICT, parse, read_yaml
from ..worlds.environment import MAX_DECISIONS
from ..worlds.greedy import GREEDY_EVERY
from ..worlds.slip import GREEDY_ROLLOUTS, Slip
from ..worlds.tasks import TASK_KINDS, Task
from .network import NetworkSpec
from .node_configs import AGENT_RANGES, ENV_RANGES
from .run_checkpoints import CHECKPOINT_EVERY

AGENT_ID = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
DOMAIN_IDS = Range(0, 101)
"""ROS_DOMAIN_ID values that are safe on Linux."""


@dataclass(frozen=True)
class AgentSpec:
    """One member of the team."""

    __pydantic_config__ = STRICT

    id: str
    """Agent id (letters, digits, underscore; it becomes part of the node name)."""
    learner: str = "jal-ad"
    """Learner spec: a variant, independent, observer, 'module:Class' or an entry point."""
    params: dict[str, Any] = field(default_factory=dict)
    """LearnerConfig overrides for this agent only."""


@dataclass(frozen=True)
class WorldSpec(WorldSection):
    """The world of a run: its task, map, decision cap, noise (slip, slip_model: adrl/worlds/slip.py) and, for a
    continuous task, the plane's points and sizes (an experiment file's world keys: WorldSection)."""

    __pydantic_config__ = STRICT
    task: str = "box-pushing"
    """navigation, box-pushing, box-pushing-n, continuous-navigation or continuous-box-pushing."""
    map: str = "box9"
    """Shipped map name or map file path."""
    max_decisions: int = MAX_DECISIONS
    """Episode cap on decisions."""


RESTART_POLICIES = ("on-failure", "never")
"""What a full launch does when a node dies or hangs (adrl/runtime/supervision.py)."""


TRUST_PLUGINS_HELP = "import the plugin learners a recorded run names (their modules run as this user)"


def check_trusted(raw: Any, where: str, trusted: bool) -> None:
    """A recorded launch configuration (``raw``, before it is read, which imports its learners) that names plugin
    learners is refused in one line saying what it would import, unless ``trusted`` (--trust-plugins): a run
    folder or a log may come from anyone, and reading it must not run their code unasked."""
    agents = raw.get("agents") if isinstance(raw, dict) else None
    specs = [a["learner"] for a in agents if isinstance(a, dict) and isinstance(a.get("learner"), str)] \
        if isinstance(agents, list) else []
    imports = plugin_imports(specs)
    if imports and not trusted:
        raise ConfigError(f"{where} names plugin learners: reading it imports {', '.join(imports)}; pass "
                          f"--trust-plugins to import them")
    if imports:
        print(f"{where}: importing {', '.join(imports)} (--trust-plugins)", flush=True)


@dataclass(frozen=True)
class LaunchConfig:
    """Everything one distributed run needs; saved in its output folder."""

    __pydantic_config__ = STRICT

    world: WorldSpec = field(default_factory=WorldSpec)
    agents: tuple[AgentSpec, ...] = (AgentSpec("x"), AgentSpec("y"))
    episodes: int = 300
    """Episodes to run (>= 1); a distributed run short enough to watch, not the paper's length
    (experiments.config.PAPER_EPISODES). The nodes' default, as every default here (node_commands.node_defaults)."""
    greedy_every: int = GREEDY_EVERY
    """Episodes between greedy rollouts of the learned policy, and one after the last (0: none)."""
    greedy_rollouts: int = GREEDY_ROLLOUTS
    """Rollouts per greedy evaluation when decisions slip (each from the environment's rollout stream)."""
    seed: int = ROOT_SEED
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
    network: NetworkSpec = field(default_factory=NetworkSpec)
    """How the nodes find each other, on one host or several (adrl/runtime/network.py)."""
    engine: str = ENGINE
    """'compiled': agents host the compiled learners where they implement the spec (jal, jal-ad, independent,
    ...; tasks whose module names compiled rules, up to 6 agents); 'reference': the readable learners. Same
    numbers either way."""
    checkpoint_every: int = CHECKPOINT_EVERY
    """Episodes between checkpoints of every node (0: none; adrl/runtime/run_checkpoints.py)."""
    restart: str = "on-failure"
    """'on-failure': a node that dies or hangs is restarted, with every other, from the last checkpoint;
    'never': the run stops cleanly, naming it (adrl/runtime/supervision.py)."""
    max_restarts: int = 3
    """Restarts a run may take before it stops for good."""
    step_timeout: float = 5.0
    """Seconds a node may stop answering (stopped by a signal, or an agent leaving a state unanswered) before
    it counts as failed."""
    low_latency: bool = False
    """Hold this host's CPUs out of deep idle states while the run is on: faster lockstep steps, idle CPUs
    spin (adrl/runtime/low_latency.py; needs root). Speed only: the numbers are the same."""
    loggers: Loggers = field(default_factory=Loggers)
    """Trackers the environment also writes the run to as its episodes end: loggers.tensorboard."""

    def __post_init__(self) -> None:
        if self.world.task not in TASK_KINDS + tuple(CONTINUOUS_TASKS):
            raise ConfigError(f"world.task={self.world.task!r} is unknown; accepted are "
                              f"{', '.join(TASK_KINDS + tuple(CONTINUOUS_TASKS))}")
        ids = [a.id for a in self.agents]
        for agent_id in ids:
            if not isinstance(agent_id, str) or not AGENT_ID.match(agent_id):
                raise ConfigError(f"agent id {agent_id!r} is not accepted; use letters, digits and '_', "
                                  "starting with a letter")
        if len(set(ids)) != len(ids):
            raise ConfigError(f"agent ids {ids} are not distinct")
        check_engine(self.engine)
        if self.restart not in RESTART_POLICIES:
            raise ConfigError(f"restart={self.restart!r} is not accepted; use {' or '.join(map(repr, RESTART_POLICIES))}")
        self.world.check_for(self.world.task)
        if self.continuous:
            check_continuous_task(self.world.task, len(ids))
            for agent in self.agents:  # the plane's readable learners run the variants alone
                variant_config(agent.learner, self.agent_learner_config(agent))
            learners = sorted({f"{a.learner} {a.params}" for a in self.agents})
            if len(learners) > 1:
                raise ConfigError(f"the agents of a continuous task share one learner and its params (as its compiled "
                                  f"run does); got {', '.join(learners)}")
            self.world.plane(resolve_map(self.world.map))  # a bad start, goal or radius: refused now, in one line
        else:
            Task(self.world.task, (0, 0), len(ids))  # type: ignore[arg-type]
        for agent in self.agents:
            check_spec(agent.learner)
            if not self.continuous:
                check_tile_learner(self.world.task, self.agent_learner_config(agent), f"agent {agent.id!r} params")
        check_ranges(self, LAUNCH_RANGES)
        check_range("world.max_decisions", self.world.max_decisions, ENV_RANGES["max_decisions"])
        self.world.slip_for(self.world.task)
        if self.domain_id is not None:
            check_range("domain_id", self.domain_id, DOMAIN_IDS)

    @property
    def slip(self) -> Slip:
        """The run's noise, its model resolved."""
        return self.world.slip_for(self.world.task)

    @property
    def continuous(self) -> bool:
        """True for a run on a continuous plane (adrl/continuous/)."""
        return self.world.task in CONTINUOUS_TASKS

    @property
    def agent_ids(self) -> tuple[str, ...]:
        return tuple(a.id for a in self.agents)

    def agent_learner_config(self, agent: AgentSpec) -> LearnerConfig:
        """The team's learner parameters with this agent's overrides (validated as strictly as the file)."""
        return parse(LearnerConfig, {**dataclasses.asdict(self.learner), **agent.params}, f"agent {agent.id!r} params")

    def to_dict(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        data["agents"] = [dataclasses.asdict(a) for a in self.agents]
        if not self.continuous:  # a tile run's record is what it was before the continuous tasks
            for key in CONTINUOUS_WORLD_KEYS:
                del data["world"][key]
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "<config>") -> LaunchConfig:
        """Strictly typed (adrl.validation): unknown keys, wrong types and out-of-range values are refused."""
        if isinstance(data, dict) and not data.get("agents"):
            raise ConfigError(f"{source}: 'agents' must list at least one agent ({{id: ..., learner: ...}})")
        return parse(cls, data, source)

    @classmethod
    def load(cls, path: str | Path) -> LaunchConfig:
        """Read a launch file; learner plugins in its folder or the working directory become importable."""
        for folder in (str(Path(path).resolve().parent), os.getcwd()):
            if folder not in sys.path:
                sys.path.insert(0, folder)
        data = read_yaml(path, "launch file")
        config = cls.from_dict(data, str(path))
        team_delta = (data.get("learner") or {}).get("delta")
        for agent, written in zip(config.agents, data["agents"], strict=True):
            own = (written.get("params") or {}).get("delta")
            try:  # the file may state delta beside a spec's @DELTA only with the same value
                one_delta(agent.learner, own if own is not None else team_delta,
                          f"agent {agent.id!r} params" if own is not None else "learner.delta")
            except ConfigError as err:
                raise ConfigError(f"{path}: agent {agent.id!r}: {err}") from None
        return config


LAUNCH_RANGES = {
    "episodes": ENV_RANGES["episodes"], "greedy_every": ENV_RANGES["greedy_every"],
    "greedy_rollouts": ENV_RANGES["greedy_rollouts"],
    "seed": AGENT_RANGES["seed"], "run": AGENT_RANGES["run"],
    "resend_period": ENV_RANGES["resend_period"], "checkpoint_every": ENV_RANGES["checkpoint_every"],
    "max_restarts": Range(0, 1000), "step_timeout": Range(0.5, 86400.0),
}
"""The launch file's ranges: those of the node parameters they become."""
