"""ROS parameters declared from the core's frozen config dataclasses.

Each field becomes a read-only parameter with the field's docstring as its
description and its accepted range as a descriptor range; the values are then
turned into the dataclass, whose own validation runs as it does in-process.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterValueException, ParameterException
from rclpy.node import Node

from adrl.errors import ConfigError
from adrl.learners.config import field_docs
from adrl.ranges import Range
from adrl.runtime.node_commands import node_defaults

T = TypeVar("T")


def _descriptor(description: str, accepted: Range | None, default: Any) -> ParameterDescriptor:
    descriptor = ParameterDescriptor(description=description, read_only=True)
    if accepted is not None:
        if isinstance(default, bool):
            pass
        elif isinstance(default, int):
            descriptor.integer_range = [IntegerRange(from_value=int(accepted.low), to_value=int(accepted.high), step=0)]
        elif isinstance(default, float) and not (accepted.low_open or accepted.high_open):
            descriptor.floating_point_range = [
                FloatingPointRange(from_value=float(accepted.low), to_value=float(accepted.high), step=0.0)
            ]
    return descriptor


def declare_config(node: Node, cls: type[T], ranges: dict[str, Range], prefix: str = "") -> T:
    """Declare one parameter per field of ``cls``, with ``node_defaults(cls)`` as defaults, and build the
    config from their values.

    Raises ConfigError naming the parameter, its value and what is accepted.
    """
    docs = field_docs(cls)
    defaults = node_defaults(cls)  # a field the launch file decides: its value in the default launch file
    values: dict[str, Any] = {}
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        default = getattr(defaults, f.name)
        ros_default = list(default) if isinstance(default, tuple) else default
        accepted = ranges.get(f.name)
        name = prefix + f.name
        try:
            value = node.declare_parameter(name, ros_default, _descriptor(docs.get(f.name, ""), accepted, default)).value
        except InvalidParameterValueException as err:
            raise ConfigError(f"parameter {name!r}: value out of range; accepted is {accepted} ({err})") from err
        except ParameterException as err:
            raise ConfigError(f"parameter {name!r}: {err}; expected a value of type {type(default).__name__}, like {default!r}") from err
        if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if isinstance(default, tuple):  # an empty list has no parameter type: ROS gives None for it
            value = () if value is None else tuple(value)
        values[f.name] = value
    return cls(**values)
