"""Message classes from type names ('pkg/msg/Type')."""

from __future__ import annotations

import importlib
from typing import Any

from adrl.errors import AdrlError


def message_class(type_name: str) -> Any:
    parts = type_name.split("/")
    if len(parts) != 3 or parts[1] != "msg":
        raise AdrlError(f"message type {type_name!r} is not of the form pkg/msg/Type")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.msg"), parts[2])
    except (ImportError, AttributeError) as err:
        raise AdrlError(f"message type {type_name!r} is not installed ({err})") from err
