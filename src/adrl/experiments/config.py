"""Experiment configuration: what to run, saved with every run so it can be re-run exactly."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

from ..continuous.plane import GOAL_RADIUS, HEADINGS, ROBOT_RADIUS, Plane, plane_of
from ..continuous.tasks import CONTINUOUS_TASKS, check_continuous_task
from ..errors import ConfigError
from ..json_files import dumps
from ..learners.config import CONTINUOUS_KEYS as CONTINUOUS_LEARNER_KEYS, LearnerConfig
from ..learners.registry import ENGINE, check_engine
from ..learners.variants import one_delta, variant_config
from ..maps import TileMap, resolve_map
from ..ranges import check_range
from ..rng import ROOT_SEED
from ..validation import STRICT, parse, read_yaml
from ..worlds.environment import MAX_DECISIONS
from ..worlds.greedy import GREEDY_EVERY
from ..worlds.slip import GREEDY_ROLLOUTS, GREEDY_ROLLOUTS_RANGE, SLIP, Slip, check_slip
from ..worlds.tasks import TASK_KINDS, Task

PAPER_NAVIGATION_VARIANTS = ("sarsa", "all-actions", "sarsa-ad@0", "sarsa-ad@1")
PAPER_BOX_VARIANTS = ("jal", "jal-ad@0.1")
PAPER_EPISODES = 10000
"""Episodes per run in the paper's experiments (section 4), an experiment's default; not a launch's
(LaunchConfig.episodes: one distributed run, short enough to watch)."""


@dataclass(frozen=True, kw_only=True)
class WorldNoise:
    """The noise of a world's decisions (adrl/worlds/slip.py): part of an experiment file's ``world`` section
    (WorldSection) and of a launch file's (runtime.launch_config.WorldSpec). Keyword-only, so a launch file's world
    keeps its positional fields (task, map, max_decisions)."""

    __pydantic_config__ = STRICT

    slip: float = SLIP
    """Probability that a decision slips, 0 <= p < 1 (0: deterministic, the paper's worlds)."""
    slip_model: str = ""
    """drift or stall (navigation), push (box pushing); empty: drift for navigation, push for box pushing."""

    def slip_for(self, task: str, where: str = "world") -> Slip:
        """The validated Slip for a task, its model resolved; refused in one line naming ``where``'s key."""
        if task in CONTINUOUS_TASKS:
            if self.slip or self.slip_model:
                raise ConfigError(f"{where}.slip={self.slip!r} (slip_model {self.slip_model!r}): the continuous "
                                  "tasks have no slip model; accepted is slip 0 and no slip_model")
            return Slip()
        try:
            return check_slip(self.slip, self.slip_model, task)
        except ConfigError as err:
            raise ConfigError(f"{where}.{err}") from None


@dataclass(frozen=True, kw_only=True)
class WorldSection(WorldNoise):
    """An experiment file's ``world`` section: the noise, and for the continuous tasks the plane's points and sizes
    (adrl/continuous/plane.py; the distributed runtime does not run those yet, so a launch file's world has the
    noise alone)."""

    __pydantic_config__ = STRICT

    start_xy: tuple[float, float] | None = None
    """Continuous tasks: the start point [x, y] in metres (map frame); none: the map's start corner."""
    goal_xy: tuple[float, float] | None = None
    """Continuous tasks: the goal disc's centre [x, y] in metres; none: the map's goal corner."""
    goal_radius: float = GOAL_RADIUS
    """Continuous tasks: the goal disc's radius in metres, > 0."""
    robot_radius: float = ROBOT_RADIUS
    """Continuous tasks: the robot's (or the box's) radius in metres, > 0."""
    headings: int = HEADINGS
    """Continuous tasks: atomic headings K (3..64), directions 2 pi k / K."""
    step_length: float | None = None
    """Continuous tasks: the atomic actions' length in metres, > 0; none: one tile."""

    def plane(self, tile_map: TileMap) -> Plane:
        """The continuous plane of ``tile_map`` under these keys (validated there, in one line)."""
        return plane_of(tile_map, self.start_xy, self.goal_xy, self.goal_radius, self.robot_radius, self.headings,
                        self.step_length)

    def check_for(self, task: str, where: str = "world") -> None:
        """A tile task refuses the continuous keys away from their defaults, in one line naming the first."""
        if task in CONTINUOUS_TASKS:
            return
        for key in CONTINUOUS_WORLD_KEYS:
            if getattr(self, key) != getattr(DEFAULT_WORLD, key):
                raise ConfigError(f"{where}.{key}={getattr(self, key)!r} applies to the continuous tasks only "
                                  f"({', '.join(CONTINUOUS_TASKS)}); task {task!r} takes its start and goal from "
                                  "the map")


CONTINUOUS_WORLD_KEYS = ("start_xy", "goal_xy", "goal_radius", "robot_radius", "headings", "step_length")
"""The world keys of the continuous tasks alone (a tile task's record leaves them out)."""
DEFAULT_WORLD = WorldSection()


@dataclass(frozen=True)
class Loggers:
    """Where a run's figures also go as it is written (adrl/experiments/tensorboard.py): an experiment file's and a
    launch file's ``loggers`` section. Changes no number; a run folder's config.json states it only when set."""

    __pydantic_config__ = STRICT

    tensorboard: str = ""
    """A folder for TensorBoard event files, DIR/MAP/VARIANT/run-K per run (tensorboard --logdir DIR); empty: none."""


@dataclass(frozen=True)
class ExperimentConfig:
    """Maps x variants x runs of one task, each run seeded from one root seed."""

    __pydantic_config__ = STRICT

    task: str = "navigation"
    """navigation, box-pushing (the paper's two agents), box-pushing-n (section 6), continuous-navigation (a disc
    robot on a continuous plane) or continuous-box-pushing (2-4 agents pushing a box there: adrl/continuous/)."""
    maps: tuple[str, ...] = ("g1", "g2")
    """Shipped map names (g1, g2, box9) or map file paths."""
    variants: tuple[str, ...] = PAPER_NAVIGATION_VARIANTS
    """Learner variants: sarsa, all-actions, sarsa-ad[@DELTA], jal, jal-ad[@DELTA]."""
    runs: int = 20
    """Independent runs per map and variant (>= 1)."""
    episodes: int = PAPER_EPISODES
    """Episodes per run (>= 1)."""
    seed: int = ROOT_SEED
    """Root seed; run i uses SeedSequence(seed).spawn(runs)[i], one stream per agent."""
    max_decisions: int = MAX_DECISIONS
    """Episode cap on decisions; capped episodes are counted as truncated."""
    num_agents: int = 1
    """Agents (1 for navigation, 2 for box-pushing, 1..16 for box-pushing-n)."""
    window: int = 900
    """Moving-window length of the learning-curve figures and final-window statistics."""
    greedy_every: int = GREEDY_EVERY
    """Episodes between greedy rollouts of the learned policy, and one after the last (0: none;
    adrl/worlds/greedy.py)."""
    greedy_rollouts: int = GREEDY_ROLLOUTS
    """Rollouts per greedy evaluation when decisions slip (each from the rollouts' own stream); one without."""
    world: WorldSection = field(default_factory=WorldSection)
    """The noise of every run's decisions: world.slip, world.slip_model (adrl/worlds/slip.py); for the continuous
    tasks the plane's start_xy, goal_xy, goal_radius, robot_radius, headings and step_length."""
    workers: int = 2
    """Processes used to run jobs in parallel (>= 1)."""
    engine: str = ENGINE
    """'compiled': the compiled kernels (identical results), for every task whose module names compiled rules,
    teams of up to 6 agents (adrl/kernels/); 'reference': the readable Python learners."""
    learner: LearnerConfig = field(default_factory=LearnerConfig)
    """Learner parameters shared by every variant (a variant sets discovery and delta)."""
    loggers: Loggers = field(default_factory=Loggers)
    """Trackers the runs also write to: loggers.tensorboard (adrl/experiments/tensorboard.py)."""
    checkpoint_period: float = 10.0
    """Seconds between checkpoints of each run in RUNDIR/checkpoints, taken at the next episode boundary
    (0: none), so `adrl run --resume` goes on after a kill; a run shorter than this is simply re-run.
    At 20-45 ms a checkpoint (benchmarks/bench_checkpoints.py) this costs well under 1% of run time."""

    def __post_init__(self) -> None:
        if self.task not in TASK_KINDS and self.task not in CONTINUOUS_TASKS:
            raise ConfigError(f"task={self.task!r} is unknown; accepted are {', '.join(TASK_KINDS + tuple(CONTINUOUS_TASKS))}")
        for name in ("runs", "episodes", "max_decisions", "window", "workers"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ConfigError(f"{name}={value!r} must be a whole number >= 1")
        if not isinstance(self.greedy_every, int) or isinstance(self.greedy_every, bool) \
                or not 0 <= self.greedy_every <= 10**9:
            raise ConfigError(f"greedy_every={self.greedy_every!r} is out of range; accepted is 0..1000000000 "
                              "episodes (0: no greedy rollouts)")
        if not isinstance(self.checkpoint_period, (int, float)) or isinstance(self.checkpoint_period, bool) \
                or not 0 <= self.checkpoint_period <= 86400:
            raise ConfigError(f"checkpoint_period={self.checkpoint_period!r} is out of range; accepted is 0..86400 "
                              "seconds (0: no checkpoints)")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"seed={self.seed!r} must be a whole number >= 0")
        check_engine(self.engine)
        check_range("greedy_rollouts", self.greedy_rollouts, GREEDY_ROLLOUTS_RANGE)
        self.world.slip_for(self.task)
        self.world.check_for(self.task)
        if not self.maps or not self.variants:
            raise ConfigError("an experiment needs at least one map and one variant")
        for variant in self.variants:
            variant_config(variant, self.learner)
        if self.task in CONTINUOUS_TASKS:
            check_continuous_task(self.task, self.num_agents)
            for map_spec in self.maps:  # a bad start, goal or radius is refused before any run, naming the map
                try:
                    self.world.plane(resolve_map(map_spec))
                except ConfigError as err:
                    raise ConfigError(f"map {map_spec!r}: {err}") from None
            return
        Task(self.task, (0, 0), self.num_agents)  # type: ignore[arg-type]
        check_tile_learner(self.task, self.learner)

    @property
    def continuous(self) -> bool:
        """True for a task on a continuous plane (adrl/continuous/)."""
        return self.task in CONTINUOUS_TASKS

    @property
    def slip(self) -> Slip:
        """The runs' noise, its model resolved."""
        return self.world.slip_for(self.task)

    def to_json(self) -> str:
        """config.json; ``loggers`` only when set, so a run that asks for none records what it did before it
        existed (and its checkpoints' hash is theirs; a file without it reads as no loggers)."""
        data = asdict(self)
        if self.loggers == Loggers():
            del data["loggers"]
        if not self.continuous:  # a tile task's record is what it was before the continuous tasks
            for key in CONTINUOUS_WORLD_KEYS:
                del data["world"][key]
            for key in CONTINUOUS_LEARNER_KEYS:
                del data["learner"][key]
        return dumps(data, indent=2, sort_keys=True)

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "experiment configuration") -> ExperimentConfig:
        """Strictly typed (adrl.validation): unknown keys, wrong types and out-of-range values are refused."""
        return parse(cls, data, source)

    @classmethod
    def load(cls, path: str | Path) -> ExperimentConfig:
        """An experiment file: the JSON a run folder records (config.json), or the same keys in YAML.

        A delta the file states for the team (``learner.delta``) beside a variant's '@DELTA' must agree, or
        the suffix would silently win. A run record is read as recorded: it states every field, learner.delta
        (the delta of variants without '@') whatever its variants say, so the paper's sarsa-ad@0 and
        sarsa-ad@1 re-run from their config.json."""
        data = read_yaml(path, "experiment configuration")
        config = cls.from_dict(data, str(path))
        if Path(path).read_text().strip() == config.to_json():
            return config
        team_delta = (data.get("learner") or {}).get("delta")
        for variant in config.variants:
            try:
                one_delta(variant, team_delta, "learner.delta", kind="variant")
            except ConfigError as err:
                raise ConfigError(f"{path}: {err}") from None
        return config


def paper_navigation(**overrides: Any) -> ExperimentConfig:
    """Section 4.1: G1 and G2, four variants, alpha 0.125, gamma 0.9, epsilon 0.15, 20 runs."""
    base = ExperimentConfig(task="navigation", maps=("g1", "g2"), variants=PAPER_NAVIGATION_VARIANTS,
                            learner=LearnerConfig(alpha=0.125, gamma=0.9, epsilon=0.15))
    return replace(base, **overrides)


def paper_box_pushing(**overrides: Any) -> ExperimentConfig:
    """Section 4.3: 9 x 9 box pushing, JAL vs JAL-AD, delta 0.1, alpha 0.25, gamma 0.9, epsilon 0.01."""
    base = ExperimentConfig(task="box-pushing", maps=("box9",), variants=PAPER_BOX_VARIANTS, num_agents=2,
                            learner=LearnerConfig(alpha=0.25, gamma=0.9, epsilon=0.01, delta=0.1))
    return replace(base, **overrides)


def box_pushing_n(num_agents: int, **overrides: Any) -> ExperimentConfig:
    """Section 6's plan: n agents pushing along x or y (overlapping action spaces), JAL vs JAL-AD."""
    base = paper_box_pushing(task="box-pushing-n", num_agents=num_agents)
    return replace(base, **overrides)


PRESETS = {"navigation": paper_navigation, "box-pushing": paper_box_pushing}
"""The paper's two experiments by name (``adrl run --preset``, ``adrl reproduce``, adrl.api.run_experiment)."""


DEFAULT_LEARNER = LearnerConfig()


def check_tile_learner(task: str, learner: LearnerConfig, where: str = "learner") -> None:
    """A tile task refuses the continuous learner keys away from their defaults, in one line naming the first."""
    for key in CONTINUOUS_LEARNER_KEYS:
        if getattr(learner, key) != getattr(DEFAULT_LEARNER, key):
            raise ConfigError(f"{where}.{key}={getattr(learner, key)!r} applies to the continuous tasks only "
                              f"({', '.join(CONTINUOUS_TASKS)}); task {task!r} learns tables")

SECTIONS: dict[str, type] = {"learner": LearnerConfig, "world": WorldSection, "loggers": Loggers}
"""ExperimentConfig's sections, whose fields are keys of their own (``--alpha``, ``--slip``, ``--tensorboard``;
``learner.delta`` in a sweep)."""
