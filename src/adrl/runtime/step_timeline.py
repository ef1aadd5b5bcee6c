"""Where a lockstep step's time goes: per-step time stamps of a distributed run, off unless asked for.

With ``ADRL_STEP_TIMELINE`` naming a folder, the environment node stamps every state it sends (before
it builds the message, after the publish returns) and every answer's arrival, and every agent node
every state's arrival, its decision made (message read, learned, acted, answer encoded) and its
publish (start, end). The stamps are CLOCK_MONOTONIC nanoseconds, one clock for every process on a
machine; each node writes ``<role>-<pid>.json`` into the folder at exit. ``segments`` turns a folder
into the step's parts (benchmarks/bench_step_timeline.py prints them for a run and for the null-agent
lockstep side by side). Off, a node pays one ``is None`` test per message.
"""

from __future__ import annotations

import atexit
import itertools
import json
import os
import statistics
import time
from pathlib import Path
from typing import Any

from ..json_files import dumps

TIMELINE_VARIABLE = "ADRL_STEP_TIMELINE"
MAX_ROWS = 500_000
"""Stamps kept per node (a few tens of MB at most); later steps are not stamped."""
WARM_UP = 0.2
"""Share of the steps left out at the start (start-up, compilation, discovery still settling)."""

PARTS = ("environment: build and publish the state", "delivery to the first agent's callback",
         "agent: read, learn, act, encode (the slower agent)", "agent: publish the answer (the slower agent)",
         "delivery of the last answer to the environment's callback", "environment: first answer to last answer",
         "environment: last answer to the next state's build", "the whole step")
"""The parts ``segments`` reports, in the order a step runs through them (they overlap: medians, not a sum)."""


now = time.monotonic_ns


class StepTimeline:
    """One node's stamps; written to ``folder`` when the process exits."""

    def __init__(self, folder: Path, role: str) -> None:
        self.path = folder / f"{role}-{os.getpid()}.json"
        self.rows: list[tuple[Any, ...]] = []
        atexit.register(self.save)

    @classmethod
    def from_environment(cls, role: str) -> StepTimeline | None:
        folder = os.environ.get(TIMELINE_VARIABLE)
        if not folder:
            return None
        Path(folder).mkdir(parents=True, exist_ok=True)
        return cls(Path(folder), role)

    def sent(self, episode: int, step: int, started: int) -> None:
        """The environment published the state of (episode, step); ``started`` before building it."""
        if len(self.rows) < MAX_ROWS:
            self.rows.append(("sent", episode, step, started, now()))

    def answered(self, agent_id: str, episode: int, step: int, arrived: int) -> None:
        """An answer for (episode, step) reached the environment's callback at ``arrived``."""
        if len(self.rows) < MAX_ROWS:
            self.rows.append(("answer", agent_id, episode, step, arrived))

    def decided(self, episode: int, step: int, arrived: int, decided: int) -> None:
        """An agent's state (episode, step) arrived, its answer was ready to publish, and (now) published."""
        if len(self.rows) < MAX_ROWS:
            self.rows.append(("agent", episode, step, arrived, decided, now()))

    def save(self) -> None:
        """Write the stamps (at exit, or when the caller is done: then not again at exit)."""
        atexit.unregister(self.save)
        self.path.write_text(dumps(self.rows))


def segments(folder: Path) -> dict[str, float]:
    """The median of each part of a step (microseconds), over the steps every node stamped."""
    sent: dict[tuple[int, int], tuple[int, int]] = {}
    answers: dict[tuple[int, int], list[int]] = {}
    agents: list[dict[tuple[int, int], tuple[int, int, int]]] = []
    for path in sorted(folder.glob("*.json")):
        rows = json.loads(path.read_text())
        mine = {}
        for row in rows:
            if row[0] == "sent":
                sent[(row[1], row[2])] = (row[3], row[4])
            elif row[0] == "answer":
                answers.setdefault((row[2], row[3]), []).append(row[4])
            else:
                mine[(row[1], row[2])] = tuple(row[3:])
        if mine:
            agents.append(mine)
    order = sorted(sent)
    following = dict(itertools.pairwise(order))
    steps = [k for k in order if k in following and len(answers.get(k, ())) == len(agents) >= 1
             and all(k in a for a in agents)]
    steps = steps[int(len(steps) * WARM_UP):]
    if not steps:
        return {}
    parts: dict[str, list[int]] = {name: [] for name in PARTS}
    for k in steps:
        start, published = sent[k]
        first, last = min(answers[k]), max(answers[k])
        stamps = [a[k] for a in agents]
        parts["environment: build and publish the state"].append(published - start)
        parts["delivery to the first agent's callback"].append(min(m[0] for m in stamps) - published)
        parts["agent: read, learn, act, encode (the slower agent)"].append(max(m[1] - m[0] for m in stamps))
        parts["agent: publish the answer (the slower agent)"].append(max(m[2] - m[1] for m in stamps))
        parts["delivery of the last answer to the environment's callback"].append(last - max(m[1] for m in stamps))
        parts["environment: first answer to last answer"].append(last - first)
        parts["environment: last answer to the next state's build"].append(sent[following[k]][0] - last)
        parts["the whole step"].append(sent[following[k]][0] - start)
    return {name: statistics.median(values) / 1000 for name, values in parts.items()}

