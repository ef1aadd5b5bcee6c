"""Reading the files people write (maps, map_server YAML, launch files): each failure is one line.

A file that cannot be read, is not UTF-8 (named with the byte offset), is not
valid YAML (named with line and column), or repeats a YAML key (PyYAML would
silently keep the last one) raises the caller's error class, never a traceback.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from .errors import AdrlError


def read_text(path: str | Path, what: str, error: type[AdrlError]) -> str:
    """The file's text, or ``error`` naming what is wrong with it."""
    try:
        data = Path(path).read_bytes()
    except IsADirectoryError:
        raise error(f"cannot read {what} {path}: it is a directory, expected a file") from None
    except OSError as err:
        raise error(f"cannot read {what} {path}: {err.strerror}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise error(f"{path}: not UTF-8 text (byte {data[err.start]:#04x} at offset {err.start}); "
                    f"a {what} must be UTF-8") from None


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses a key repeated in one mapping."""


def _mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode) -> dict[Any, Any]:
    seen: set[Any] = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node)  # type: ignore[no-untyped-call]
        try:
            repeated = key in seen
        except TypeError:  # an unhashable key: let the constructor refuse it
            break
        if repeated:
            raise yaml.constructor.ConstructorError(
                None, None, f"key {key!r} appears twice", key_node.start_mark)
        seen.add(key)
    return loader.construct_mapping(node)  # type: ignore[no-untyped-call, no-any-return]


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)


def parse_yaml(text: str, source: str, error: type[AdrlError]) -> Any:
    """The YAML document in ``text``, or ``error`` in one line with the position of the problem."""
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "somewhere"
        raise error(f"{source}: not valid YAML at {where}: {err.problem}") from None
    except yaml.YAMLError as err:
        raise error(f"{source}: not valid YAML: {' '.join(str(err).split())}") from None


def read_yaml(path: str | Path, what: str, error: type[AdrlError]) -> Any:
    return parse_yaml(read_text(path, what, error), str(path), error)
