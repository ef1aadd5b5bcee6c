"""The JSON files adrl writes, in strict JSON that any reader parses (JavaScript's JSON.parse included).

JSON has no NaN or infinity, and Python's ``json`` writes them as bare ``NaN``/``Infinity`` tokens that
strict readers refuse. A value that is not a finite number (a p-value of one run, a mean over no
reaching rollout, a change relative to zero) is written as ``null`` and a neighbouring field
``<key>_null`` says why: the producer's reason when it left one there (``why_null``), else what the
value was. ``read_json`` gives such a value back as the float it stood for, so the numbers the code
reads are those it wrote.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

__all__ = ["NULL_SUFFIX", "dumps", "read_json", "strict", "why_null", "write_json"]

NULL_SUFFIX = "_null"


def why_null(key: str, reason: str) -> dict[str, str]:
    """The field that says why ``key`` would have no value, for a producer that knows why (merge it in;
    it is written only when the value is not a finite number)."""
    return {key + NULL_SUFFIX: reason}


def _stood_for(value: float) -> str:
    return "NaN (no value: nothing to compute it from)" if math.isnan(value) else "+Infinity" if value > 0 else "-Infinity"


def strict(data: Any) -> Any:
    """``data`` with every non-finite float replaced by None (and, in a mapping, its ``_null`` reason)."""
    if isinstance(data, float) and not math.isfinite(data):
        return None
    if isinstance(data, dict):
        out: dict[Any, Any] = {}
        for key, value in data.items():
            if isinstance(value, float) and not math.isfinite(value):
                out[key] = None
                out[f"{key}{NULL_SUFFIX}"] = data.get(f"{key}{NULL_SUFFIX}", _stood_for(value))
            elif not _a_reason_not_needed(data, key):
                out[key] = strict(value)
        return out
    if isinstance(data, (list, tuple)):
        return [strict(value) for value in data]
    return data


def _a_reason_not_needed(data: dict[Any, Any], key: Any) -> bool:
    """A ``_null`` field beside a value that is there (or whose value was handled already)."""
    if not (isinstance(key, str) and key.endswith(NULL_SUFFIX)):
        return False
    base = key.removesuffix(NULL_SUFFIX)
    return base in data


def dumps(data: Any, **kwargs: Any) -> str:
    """Strict JSON text of ``data`` (``json.dumps``'s keyword arguments)."""
    return json.dumps(strict(data), allow_nan=False, **kwargs)


def write_json(path: Path, data: Any, indent: int | None = 2, sort_keys: bool = False) -> None:
    """Write ``data`` as strict JSON, with a final newline."""
    path.write_text(dumps(data, indent=indent, sort_keys=sort_keys) + "\n")


def _restored(data: Any) -> Any:
    if isinstance(data, dict):
        out = {key: _restored(value) for key, value in data.items()}
        for key, reason in data.items():
            if isinstance(key, str) and key.endswith(NULL_SUFFIX) and out.get(key.removesuffix(NULL_SUFFIX), 0) is None:
                out[key.removesuffix(NULL_SUFFIX)] = (math.inf if reason == "+Infinity" else -math.inf
                                                       if reason == "-Infinity" else math.nan)
        return out
    if isinstance(data, list):
        return [_restored(value) for value in data]
    return data


def read_json(path: Path) -> Any:
    """A JSON file adrl wrote, its null-with-reason values back as the floats they stood for."""
    return _restored(json.loads(path.read_text()))
