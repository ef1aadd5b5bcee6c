"""Strict reading of configuration files into the frozen config dataclasses (pydantic does the typing).

A launch file or experiment file is YAML a person wrote; YAML's truthiness
(``record: maybe`` is a string, ``domain_id: "5"`` too) must not slip through.
The dataclasses stay the single statement of the fields; each carries
``__pydantic_config__ = STRICT``, and ``parse`` validates a whole nested
document against them in pydantic's strict JSON mode (ints are not strings,
bools are not ints, lists become tuples, unknown keys are refused). Ranges
and cross-field rules stay in the dataclasses' ``__post_init__`` (the node
parameters use the same ones). Every failure is one ConfigError line that
names the key, the bad value and what is accepted (docs/design.md, "Bad input").
"""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any, TypeVar

from pydantic import ConfigDict, TypeAdapter, ValidationError

from .errors import ConfigError
from .text_files import read_yaml as _read_yaml

STRICT = ConfigDict(extra="forbid", strict=True)
"""The pydantic configuration every config dataclass carries as ``__pydantic_config__``."""

T = TypeVar("T")
_ADAPTERS: dict[type, TypeAdapter[Any]] = {}


def parse(cls: type[T], data: Any, source: str) -> T:
    """``cls`` built from a YAML/JSON document, or ConfigError naming the first bad value."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a mapping of keys at the top level, got {_show(data)}; "
                          f"accepted keys are {_keys(cls)}")
    try:
        text = json.dumps(data, default=_refuse, allow_nan=False)
    except ValueError as err:
        raise ConfigError(f"{source}: {err}") from None
    adapter = _ADAPTERS.get(cls)
    if adapter is None:
        adapter = _ADAPTERS[cls] = TypeAdapter(cls)
    try:
        return adapter.validate_json(text)  # type: ignore[no-any-return]
    except ValidationError as err:
        raise ConfigError(f"{source}: {describe(cls, err.errors()[0])}") from None
    except ConfigError as err:  # a range or cross-field rule of a dataclass's __post_init__
        raise ConfigError(f"{source}: {err}") from None


def read_yaml(path: Any, what: str) -> Any:
    """A configuration file's YAML document (ConfigError in one line if it cannot be read)."""
    return _read_yaml(path, what, ConfigError)


def describe(cls: type, error: Any) -> str:
    """One pydantic error as 'key.path: what is wrong (got VALUE)'."""
    loc = tuple(error["loc"])
    path = ".".join(str(p) for p in loc) or "(top level)"
    if error["type"] in ("unexpected_keyword_argument", "extra_forbidden"):
        return f"unknown key {path!r}; accepted there are {_keys(_owner(cls, loc[:-1]))}"
    if error["type"] == "missing_argument" or error["type"] == "missing":
        return f"{path} is required"
    message = error["msg"].removeprefix("Value error, ")
    if error["type"] in ("value_error", "assertion_error"):
        return message
    return f"{path}: {message[0].lower()}{message[1:]}, got {_show(error.get('input'))}"


def _owner(cls: type, loc: tuple[Any, ...]) -> type:
    """The dataclass at a location of the document (for listing its keys)."""
    for part in loc:
        if isinstance(part, int):
            continue
        fields = {f.name: f for f in dataclasses.fields(cls)} if dataclasses.is_dataclass(cls) else {}
        inner = fields.get(str(part))
        if inner is None:
            return cls
        kind = inner.type if not isinstance(inner.type, str) else _resolve(cls, str(part))
        cls = _dataclass_in(kind) or cls
    return cls


def _resolve(cls: type, name: str) -> Any:
    import typing

    return typing.get_type_hints(cls).get(name)


def _dataclass_in(kind: Any) -> type | None:
    """The dataclass a field type holds (itself, or the item type of a tuple of them)."""
    if dataclasses.is_dataclass(kind) and isinstance(kind, type):
        return kind
    for arg in getattr(kind, "__args__", ()):
        found = _dataclass_in(arg)
        if found is not None:
            return found
    return None


def _keys(cls: type) -> str:
    return ", ".join(f.name for f in dataclasses.fields(cls)) if dataclasses.is_dataclass(cls) else "(none)"


def _refuse(value: Any) -> Any:
    raise ValueError(f"value {value!r} ({type(value).__name__}) is not accepted; "
                     "use numbers, strings, true/false, lists and mappings")


def _show(value: Any) -> str:
    text = repr(value)
    if isinstance(value, float) and not math.isfinite(value):
        return text
    return text if len(text) <= 60 else text[:57] + "..."
