"""Full ROS 2 message definitions, concatenated the way rosbag2 stores them in MCAP.

rosbag2 (schema encoding ``ros2msg``) stores a type's ``.msg`` text followed, for
every type it depends on, by a separator line of 80 '=' and ``MSG: pkg/Type``
and that type's text. The ``.msg`` files come from the installed packages'
``share/<pkg>/msg`` folders, found through AMENT_PREFIX_PATH (or this venv).
"""

from __future__ import annotations

import os
import re
import sys
from functools import cache
from pathlib import Path

from .errors import LogError

SEPARATOR = "=" * 80
BUILTINS = {
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
    "int64", "uint64", "string", "wstring",
}
FIELD = re.compile(r"^\s*([A-Za-z][\w/]*)(?:<=\d+)?(\[[^\]]*\])?\s+[A-Za-z]\w*")


def prefixes() -> list[Path]:
    paths = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return [*paths, Path(sys.prefix)]


def normalise(type_name: str) -> tuple[str, str]:
    """'std_msgs/msg/Header' or 'std_msgs/Header' -> ('std_msgs', 'Header')."""
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise LogError(f"message type {type_name!r} is not of the form pkg/msg/Type")


@cache
def msg_text(package: str, name: str) -> str:
    for prefix in prefixes():
        path = prefix / "share" / package / "msg" / f"{name}.msg"
        if path.is_file():
            return path.read_text()
    raise LogError(f"no definition of {package}/msg/{name} under {[str(p) for p in prefixes()]}")


def dependencies(package: str, text: str) -> list[tuple[str, str]]:
    """Types a definition uses, in order of first use."""
    found: list[tuple[str, str]] = []
    for line in text.splitlines():
        line = line.split("#", 1)[0]
        match = FIELD.match(line)
        if not match:
            continue
        kind = match.group(1)
        if kind in BUILTINS:
            continue
        if kind == "Header":
            dep = ("std_msgs", "Header")
        elif "/" in kind:
            dep = normalise(kind)
        else:
            dep = (package, kind)
        if dep not in found:
            found.append(dep)
    return found


@cache
def full_definition(type_name: str) -> str:
    """The rosbag2-style definition text of a type with all of its dependencies."""
    package, name = normalise(type_name)
    text = msg_text(package, name)
    parts = [text.rstrip("\n")]
    seen = {(package, name)}
    queue = dependencies(package, text)
    while queue:
        dep = queue.pop(0)
        if dep in seen:
            continue
        seen.add(dep)
        dep_text = msg_text(*dep)
        parts.append(f"{SEPARATOR}\nMSG: {dep[0]}/{dep[1]}\n{dep_text.rstrip(chr(10))}")
        queue.extend(dependencies(dep[0], dep_text))
    return "\n".join(parts) + "\n"
