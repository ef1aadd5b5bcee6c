"""Named learner variants of the paper: each is JointActionLearner with a discovery mode."""

from __future__ import annotations

from dataclasses import replace

from ..errors import ConfigError
from .config import LearnerConfig

VARIANTS: dict[str, str] = {
    "sarsa": "none",
    "all-actions": "all",
    "sarsa-ad": "potential",
    "jal": "none",
    "jal-ad": "potential",
}
"""Variant name -> discovery mode (one agent: Sarsa family; several: JAL family)."""
VARIANT_HELP = "sarsa, all-actions, sarsa-ad[@DELTA], jal, jal-ad[@DELTA]"


def variant_config(variant: str, base: LearnerConfig) -> LearnerConfig:
    """The learner configuration of a variant name such as 'sarsa-ad@1'."""
    name, _, delta_text = variant.partition("@")
    if name not in VARIANTS:
        raise ConfigError(f"unknown variant {variant!r}; accepted are {VARIANT_HELP}")
    discovery = VARIANTS[name]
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
