"""The ordered events of the step protocol's sides, for comparing runtimes (off unless asked for).

Each side appends ``(episode, step, what)`` to its list as it takes a step: the environment's side a
state going out, an answer taken, a joint action executed, an episode closed; an agent's side a learn,
an act, a final update, a greedy answer, a repeat, a refusal. The in-process loop and the nodes make
the same events in the same order (tests/ros/test_protocol_events.py). With ``ADRL_PROTOCOL_EVENTS``
naming a folder, a node writes its list to ``<role>.json`` there at exit; off, a side pays one
``is None`` test per event.
"""

from __future__ import annotations

import atexit
import json
import os
from pathlib import Path

Event = tuple[int, int, str]
"""(episode, step, what happened)."""

EVENTS_VARIABLE = "ADRL_PROTOCOL_EVENTS"

TIMING = ("repeat", "rejected")
"""Events whose occurrence depends on timing over a network (resends, late states), not on the protocol."""


def events_from_environment(role: str) -> list[Event] | None:
    """A list the node's side records into, written to ``$ADRL_PROTOCOL_EVENTS/<role>.json`` at exit."""
    folder = os.environ.get(EVENTS_VARIABLE)
    if not folder:
        return None
    Path(folder).mkdir(parents=True, exist_ok=True)
    events: list[Event] = []
    path = Path(folder) / f"{role}.json"
    atexit.register(lambda: path.write_text(json.dumps(events)))
    return events


def read_events(path: Path) -> list[Event]:
    return [(int(e), int(s), str(what)) for e, s, what in json.loads(path.read_text())]


def without_timing(events: list[Event]) -> list[Event]:
    """The events every runtime must make identically: those that do not depend on delivery times."""
    return [event for event in events if not event[2].startswith(TIMING)]
