"""Accepted intervals of numeric settings: one statement per setting serves validation, the error's wording
and the ROS parameter descriptors (adrl_ros/params.py)."""

from __future__ import annotations

from dataclasses import dataclass

from .errors import ConfigError


@dataclass(frozen=True)
class Range:
    """An accepted interval; the single source of validation and of ROS parameter descriptors."""

    low: float
    high: float
    low_open: bool = False
    high_open: bool = False

    def __str__(self) -> str:
        return f"{'(' if self.low_open else '['}{self.low}, {self.high}{')' if self.high_open else ']'}"


def check_ranges(config: object, ranges: dict[str, Range]) -> None:
    for name, accepted in ranges.items():
        check_range(name, getattr(config, name), accepted)


def check_range(name: str, value: float, accepted: Range) -> None:
    """Raise ConfigError naming the value and its accepted interval."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and value == value
    if ok:
        ok = (value > accepted.low if accepted.low_open else value >= accepted.low) and (
            value < accepted.high if accepted.high_open else value <= accepted.high)
    if not ok:
        raise ConfigError(f"{name}={value!r} is out of range; accepted is {accepted}")


def check_choice(name: str, value: object, accepted: tuple[str, ...]) -> None:
    """Raise ConfigError naming the value and the choices a setting takes (a Literal's, by typing.get_args)."""
    if value not in accepted:
        choices = ", ".join(map(repr, accepted[:-1])) + f" or {accepted[-1]!r}" if len(accepted) > 1 else repr(accepted[0])
        raise ConfigError(f"{name}={value!r} is not accepted; use {choices}")
