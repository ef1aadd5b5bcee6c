"""Named learner variants of the paper, and the agents they build."""

from __future__ import annotations

from dataclasses import replace

from ..errors import ConfigError
from ..geometry import CostOracle
from ..rng import RandomStream
from ..worlds.tasks import Task
from .config import LearnerConfig
from .jal import CostFn, JointActionLearner

# name -> (discovery mode, default delta or None to keep the configured one)
VARIANTS: dict[str, tuple[str, float | None]] = {
    "sarsa": ("none", None),
    "all-actions": ("all", None),
    "sarsa-ad": ("potential", None),
    "jal": ("none", None),
    "jal-ad": ("potential", None),
}
VARIANT_HELP = "sarsa, all-actions, sarsa-ad[@DELTA], jal, jal-ad[@DELTA]"


def variant_config(variant: str, base: LearnerConfig) -> LearnerConfig:
    """The learner configuration of a variant name such as 'sarsa-ad@1'."""
    name, _, delta_text = variant.partition("@")
    if name not in VARIANTS:
        raise ConfigError(f"unknown variant {variant!r}; accepted are {VARIANT_HELP}")
    discovery, _ = VARIANTS[name]
    config = replace(base, discovery=discovery)  # type: ignore[arg-type]
    if delta_text:
        if discovery != "potential":
            raise ConfigError(f"variant {variant!r}: only sarsa-ad and jal-ad take @DELTA")
        try:
            delta = float(delta_text)
        except ValueError as err:
            raise ConfigError(f"variant {variant!r}: delta {delta_text!r} is not a number") from err
        config = replace(config, delta=delta)
    return config


def build_agents(
    task: Task, config: LearnerConfig, cost: CostFn | CostOracle, streams: list[RandomStream]
) -> list[JointActionLearner]:
    """One learner per agent, each with its own random stream."""
    if len(streams) != task.num_agents:
        raise ConfigError(f"need one random stream per agent ({task.num_agents}), got {len(streams)}")
    return [JointActionLearner(task, i, config, cost, streams[i]) for i in range(task.num_agents)]
