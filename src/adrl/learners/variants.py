"""Named learner variants of the paper: each is JointActionLearner with a discovery mode."""

from __future__ import annotations

from dataclasses import dataclass, replace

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


@dataclass(frozen=True)
class LearnerSpec:
    """A learner spec as written ('jal-ad@0.1', 'sarsa', 'pkg.module:Class'), read: the name before any
    '@', and the slack delta the '@' gives a variant (None without one). ``parse_spec`` is the one place
    that reads the '@'."""

    text: str
    name: str
    delta: float | None = None

    @property
    def is_variant(self) -> bool:
        return self.name in VARIANTS


def parse_spec(text: str) -> LearnerSpec:
    """The spec's record; ConfigError in one line for a variant's bad '@DELTA'."""
    name, at, delta_text = text.partition("@")
    if not at or name not in VARIANTS:
        return LearnerSpec(text, name)
    if VARIANTS[name] != "potential":
        raise ConfigError(f"variant {text!r}: only sarsa-ad and jal-ad take @DELTA")
    try:
        return LearnerSpec(text, name, float(delta_text))
    except ValueError as err:
        raise ConfigError(f"variant {text!r}: delta {delta_text!r} is not a number") from err


def variant_config(variant: str, base: LearnerConfig) -> LearnerConfig:
    """The learner configuration of a variant name such as 'sarsa-ad@1'."""
    spec = parse_spec(variant)
    if not spec.is_variant:
        raise ConfigError(f"unknown variant {variant!r}; accepted are {VARIANT_HELP}")
    config = replace(base, discovery=VARIANTS[spec.name])  # type: ignore[arg-type]
    return config if spec.delta is None else replace(config, delta=spec.delta)


def one_delta(spec: str, delta: float | None, where: str, kind: str = "learner") -> None:
    """A spec's '@DELTA' and a delta stated beside it (``where``) must agree: ConfigError naming both (the spec
    as a ``kind``: a launch file's learner, an experiment's variant)."""
    suffix = parse_spec(spec).delta
    if suffix is not None and delta is not None and float(delta) != suffix:
        raise ConfigError(f"{kind} {spec!r} says delta {suffix:g} but {where} says {float(delta):g}; "
                          "state delta once (either alone, or both equal)")
