"""TensorBoard event files of runs: ``adrl run --tensorboard DIR``, an experiment or launch file's
``loggers: {tensorboard: DIR}``; then ``tensorboard --logdir DIR``.

Each run gets its own folder, ``DIR/MAP/VARIANT/run-K`` (``run_folder``; a launched run's VARIANT is its team's
learners), holding one event file: the scalars of ``TAGS``, one value per episode at step = the episode's
0-based number (the ``episode`` column of episodes.csv), and the run's configuration as text (``CONFIG_TAG``,
its JSON in a code block). The greedy tags are written only at the episodes that had an evaluation
(adrl/worlds/greedy.py): ``greedy/success_rate`` wherever one happened, ``greedy/path_length`` only where a
rollout reached the goal (a failed rollout has no path length worth drawing). TensorBoard keeps scalars as
32-bit floats: a value reads back as ``numpy.float32`` of the episodes.csv value.

Two writers, one format: ``write_finished_run`` for an in-process run's rows once it is over (the runner, on
the driver: runs on a Ray cluster are written alike), ``RunTracker`` for a run that ends one episode at a time
(the environment node). A run folder is written anew: event files an earlier run left in it are removed, so it
never shows two runs over each other.

Speed: events are written synchronously, one per episode: about 37,000 episodes (120,000 scalars) a second
(100,000 episodes through ``write_finished_run`` on the project's 2-core VM, tensorboardX 2.6.5, 2026-12-21;
``SummaryWriter.add_scalar``, an event per scalar through a thread's queue, does about 17,000 scalars a second).
A 20-run x 10,000-episode x 4-variant x 2-map reproduction (1.6 M episodes) spends about 45 s on them, on the
driver. tensorboardX is imported only when event files are asked for.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any

from ..errors import ConfigError
from ..worlds.environment import METRIC_FIELDS
from ..worlds.greedy import NOT_EVALUATED, REACHED
from .jobs import JobResult

__all__ = ["CONFIG_TAG", "EVENT_FILES", "TAGS", "RunTracker", "check_logdir", "config_text", "episode_scalars",
           "run_folder", "safe_name", "team_label", "write_finished_run", "write_finished_runs"]

TAGS: dict[str, str] = {
    "episode/path_length": "path_length",
    "episode/sample_complexity": "sample_complexity",
    "episode/new_actions": "new_actions",
    "greedy/path_length": "greedy_path_length",
    "greedy/success_rate": "greedy_success",
}
"""Each scalar's tag and the episodes.csv column it draws (METRIC_FIELDS)."""
GREEDY_REACHED_ONLY = ("greedy/path_length",)
"""Tags written only at episodes whose greedy evaluation reached the goal (greedy_reached == REACHED)."""
GREEDY_EVALUATED_ONLY = ("greedy/success_rate",)
"""Tags written only at episodes with a greedy evaluation (greedy_success >= 0)."""
CONFIG_TAG = "config"
"""The text of the run's configuration (TensorBoard's Text tab; read back as the tensor CONFIG_TAG/text_summary)."""
EVENT_FILES = "events.out.tfevents.*"
"""The event files' names (tensorboardX's), as removed from a run folder written anew."""
LIVE_FLUSH_PERIOD = 1.0
"""Seconds between flushes of a live run's events: TensorBoard shows the run as it goes, a kill loses at most
about this much (closing the file, at the run's end or a stop, flushes the rest)."""
_SAFE = re.compile(r"[^A-Za-z0-9._@+-]+")


def safe_name(name: str) -> str:
    """A folder name for a map or a variant: itself when it is one, else its characters outside letters, digits
    and ``._@+-`` as '_' and a short hash of the whole (two map paths never share a folder)."""
    safe = _SAFE.sub("_", name).strip("._") or "_"
    if safe == name:
        return name
    return f"{safe}-{hashlib.sha256(name.encode()).hexdigest()[:6]}"


def run_folder(root: str | Path, map_spec: str, variant: str, run: int) -> Path:
    """``root/MAP/VARIANT/run-K``: one run's folder of event files."""
    return Path(root) / safe_name(map_spec) / safe_name(variant) / f"run-{run}"


def team_label(learners: Sequence[str]) -> str:
    """A launched team as a variant folder: its learner when every agent hosts the same, else them joined
    by '+' in joint-action order."""
    return learners[0] if len(set(learners)) == 1 else "+".join(learners)


def check_logdir(folder: str | Path) -> None:
    """The event files' folder must be a folder this process can write (it is created when needed): refused in
    one line before anything runs, not after the run."""
    where = Path(folder)
    existing = next((p for p in (where, *where.parents) if p.exists()), None)
    if existing is not None and not existing.is_dir():
        raise ConfigError(f"loggers.tensorboard={str(folder)!r}: {existing} is a file; give a folder path")
    if existing is not None and not os.access(existing, os.W_OK | os.X_OK):
        raise ConfigError(f"loggers.tensorboard={str(folder)!r}: {existing} is not writable; give a folder you "
                          "can write")


def episode_scalars(row: Mapping[str, Any]) -> list[tuple[str, float]]:
    """The (tag, value) pairs of one episode (a mapping of METRIC_FIELDS), in TAGS' order."""
    out = []
    for tag, column in TAGS.items():
        if tag in GREEDY_REACHED_ONLY and row["greedy_reached"] != REACHED:
            continue
        if tag in GREEDY_EVALUATED_ONLY and row["greedy_success"] <= NOT_EVALUATED:
            continue
        out.append((tag, float(row[column])))
    return out


class RunTracker:
    """One run's event file, an episode at a time; a context manager (closing flushes the file whole).

    Opening removes the event files an earlier run left in ``folder`` and writes the configuration's text.
    Events are written here, synchronously (tensorboardX's EventsWriter; its SummaryWriter hands each event to a
    thread through a multiprocessing queue, whose ``flush`` does not wait for the queue), so what ``flush``
    returns from is on disk."""

    def __init__(self, folder: str | Path, config_json: str, flush_period: float = LIVE_FLUSH_PERIOD) -> None:
        """``flush_period``: seconds between flushes as episodes come (0: at every episode; inf: at close only)."""
        from tensorboardX.event_file_writer import EventsWriter
        from tensorboardX.proto.event_pb2 import Event
        from tensorboardX.proto.summary_pb2 import Summary
        from tensorboardX.summary import text

        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        for old in self.folder.glob(EVENT_FILES):
            old.unlink()
        self._event, self._summary = Event, Summary
        self._writer: Any = EventsWriter(str(self.folder / "events"))
        self._flush_period, self._flushed_at = flush_period, time.monotonic()
        self._writer.write_event(Event(wall_time=time.time(), step=0, summary=text(CONFIG_TAG, config_text(config_json))))
        self.flush()

    def episode(self, row: Mapping[str, Any]) -> None:
        """One finished episode (a mapping of METRIC_FIELDS: ``EpisodeMetrics.as_row()``), as one event."""
        values = [self._summary.Value(tag=tag, simple_value=value) for tag, value in episode_scalars(row)]
        self._writer.write_event(self._event(wall_time=time.time(), step=int(row["episode"]),
                                             summary=self._summary(value=values)))
        if time.monotonic() - self._flushed_at >= self._flush_period:
            self.flush()

    def flush(self) -> None:
        """Everything written so far on disk (TensorBoard shows it)."""
        self._writer.flush()
        self._flushed_at = time.monotonic()

    def close(self) -> None:
        """Flush and close the file (twice is harmless)."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    def __enter__(self) -> RunTracker:
        return self

    def __exit__(self, kind: type[BaseException] | None, err: BaseException | None, tb: TracebackType | None) -> None:
        self.close()


def config_text(config_json: str) -> str:
    """The configuration as TensorBoard's Text tab shows it: the JSON, indented, in a code block."""
    try:
        shown = json.dumps(json.loads(config_json), indent=2, sort_keys=True)
    except ValueError:
        shown = config_json
    return f"```json\n{shown}\n```"


def write_finished_run(root: str | Path, result: JobResult, config_json: str) -> Path:
    """A finished in-process run's event file, from its rows (episodes x METRIC_FIELDS); its folder."""
    folder = run_folder(root, *result.job)
    with RunTracker(folder, config_json, flush_period=math.inf) as tracker:
        for row in result.rows:
            tracker.episode(dict(zip(METRIC_FIELDS, row, strict=True)))
    return folder


def write_finished_runs(root: str | Path, results: Iterable[JobResult], config_json: str) -> None:
    """Every run of an experiment (``write_finished_run``)."""
    for result in results:
        write_finished_run(root, result, config_json)
