"""Summaries and figures of a distributed run, from the environment's episodes.csv."""

from __future__ import annotations

import csv
import itertools
import json
import os
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import AdrlError
from ..json_files import write_json
from ..names import EPISODES_FILE, LAST_PATH_FILE, SUMMARY_FILE
from ..worlds.environment import METRIC_FIELDS, METRIC_TYPES, EpisodeMetrics
from ..worlds.greedy import NOT_EVALUATED, REACHED

SUMMARY_METRICS = ("path_length", "decisions", "sample_complexity", "new_actions")
METRIC_PARSERS: dict[str, Callable[[str], Any]] = {
    name: (lambda text: text in ("1", "True")) if kind is bool else kind for name, kind in METRIC_TYPES.items()
}
"""How each episodes.csv column reads back (booleans are written as 0/1)."""


class EpisodeTable:
    """episodes.csv, one row per finished episode, flushed as it goes (nothing is lost on a crash)."""

    def __init__(self, output_dir: str | Path, keep: int = 0) -> None:
        """``keep``: the episodes a run that goes on from a checkpoint already has; the table there keeps its
        first ``keep`` rows as they are and loses the rest (a row a crash cut included). Nothing is read into
        memory, so going on after 10^7 episodes costs no more than after 10."""
        self._file = None
        if output_dir:
            path = Path(output_dir) / EPISODES_FILE
            Path(output_dir).mkdir(parents=True, exist_ok=True)
            if keep:
                os.truncate(path, _end_of_rows(path, keep))
            self._file = open(path, "a" if keep else "w", newline="")  # noqa: SIM115 - closed by close()
            self._writer = csv.writer(self._file, lineterminator="\n")
            if not keep:
                self._writer.writerow(METRIC_FIELDS)
            self._file.flush()

    def append(self, metrics: EpisodeMetrics) -> None:
        if self._file:
            self._writer.writerow(int(v) if isinstance(v, bool) else v for v in metrics.as_row().values())
            self._file.flush()

    def close(self) -> None:
        if self._file:
            self._file.close()

    def __enter__(self) -> EpisodeTable:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _end_of_rows(path: Path, rows: int) -> int:
    """The byte offset just after the header and the first ``rows`` whole rows of episodes.csv at ``path``."""
    offset, whole = 0, -1
    try:
        with open(path, "rb") as table:
            for line in itertools.islice(table, rows + 1):
                if not line.endswith(b"\n"):
                    break
                offset, whole = offset + len(line), whole + 1
    except FileNotFoundError:
        pass
    except OSError as err:
        raise AdrlError(f"cannot read episode table {path}: {err.strerror}") from err
    if whole < rows:
        raise AdrlError(f"{path} holds {max(0, whole)} finished episodes, the checkpoint after {rows} needs them all")
    return offset


def iter_episode_table(path: Path, limit: int | None = None) -> Iterator[EpisodeMetrics]:
    """The per-episode metrics a run wrote (episodes.csv of an env node), by column name, one at a time; with
    ``limit``, the first that many (a crash may have cut the row after them)."""
    try:
        with open(path, newline="") as table:
            for row in itertools.islice(csv.DictReader(table), limit):
                yield EpisodeMetrics(**{name: parse(row[name]) for name, parse in METRIC_PARSERS.items()})
    except OSError as err:
        raise AdrlError(f"cannot read episode table {path}: {err.strerror}") from err


def read_episode_table(path: Path, limit: int | None = None) -> list[EpisodeMetrics]:
    """iter_episode_table's metrics, all in a list."""
    return list(iter_episode_table(path, limit))


def metric_rows(episodes: list[EpisodeMetrics]) -> list[tuple[Any, ...]]:
    return [tuple(getattr(m, f) for f in METRIC_FIELDS) for m in episodes]


class RunSummary:
    """summary.json's numbers of a run, kept as its episodes finish: counts, the last greedy rollout and the
    final window's episodes, so the environment node's memory does not grow with the run's length (it kept
    every episode before, ~440 bytes each: docs/performance.md, "The soak")."""

    def __init__(self, window: int, episodes: Iterable[EpisodeMetrics] = ()) -> None:
        """``window``: how many of the last episodes the means are over (at least one)."""
        self.window = max(1, window)
        self.episodes = 0
        self.truncated = 0
        self.total_steps = 0
        self.rollouts = 0
        self.reached = 0
        self.last_rollout: EpisodeMetrics | None = None
        self._last: deque[EpisodeMetrics] = deque(maxlen=self.window)
        for metrics in episodes:
            self.add(metrics)

    def add(self, metrics: EpisodeMetrics) -> None:
        self.episodes += 1
        self.truncated += metrics.truncated
        self.total_steps = metrics.steps
        self._last.append(metrics)
        if metrics.greedy_reached != NOT_EVALUATED:
            self.rollouts += 1
            self.reached += metrics.greedy_reached == REACHED
            self.last_rollout = metrics

    def as_dict(self) -> dict[str, Any]:
        """summary.json's fields (without ``ended``): the means over the final window, the run's counts."""
        summary: dict[str, Any] = {"episodes": self.episodes, "window": min(self.window, max(1, self.episodes)),
                                   "truncated_episodes": self.truncated, "total_steps": self.total_steps}
        for metric in SUMMARY_METRICS:
            values = np.array([getattr(m, metric) for m in self._last], dtype=float)
            summary[metric] = float(values.mean()) if len(values) else 0.0
        last = self.last_rollout
        summary["greedy"] = {"rollouts": self.rollouts, "reached": self.reached,
                             "last_path_length": last.greedy_path_length if last else None,
                             "last_reached": last.greedy_reached == REACHED if last else None}
        return summary


def summary_window(episodes: int) -> int:
    """The final window a run's summary averages over: a third of the run, at most 100 episodes."""
    return max(1, min(100, episodes // 3))


def write_summary(out: Path, run: RunSummary, ended: str = "completed") -> dict[str, Any]:
    """summary.json of the finished episodes; ``ended`` says how the run ended (completed, stopped by ...)."""
    summary = {**run.as_dict(), "ended": ended}
    write_json(out / SUMMARY_FILE, summary)
    return summary


def format_summary(summary: dict[str, Any]) -> str:
    return (f"last {summary['window']} of {summary['episodes']} episodes: "
            f"path length {summary['path_length']:.2f}, decisions {summary['decisions']:.1f}, "
            f"sample complexity {summary['sample_complexity']:.1f}, new actions {summary['new_actions']:.0f}, "
            f"truncated episodes {summary['truncated_episodes']}, steps {summary['total_steps']}{_greedy(summary)}")


def _greedy(summary: dict[str, Any]) -> str:
    greedy = summary.get("greedy") or {}
    if not greedy.get("rollouts"):
        return ""
    last = (f"{greedy['last_path_length']:.2f}" if greedy["last_reached"] else
            f"did not reach the goal ({greedy['last_path_length']:.2f} before it stopped)")
    return f"; greedy path (last rollout): {last} ({greedy['reached']} of {greedy['rollouts']} " \
           "rollouts reached the goal)"


def write_run_report(out: Path, label: str, map_spec: str, window: int) -> dict[str, Any]:
    """summary.json and figures/ for a finished distributed run."""
    from ..experiments.figures import INPUTS, plot_curves, plot_map
    from ..maps import resolve_map

    episodes = read_episode_table(out / EPISODES_FILE)
    if not episodes:
        raise AdrlError(f"{out / EPISODES_FILE} holds no finished episode")
    summary = write_summary(out, RunSummary(window, episodes))
    curves = {label: {m: np.array([[getattr(e, m) for e in episodes]], dtype=float) for m in INPUTS}}
    tile_map = resolve_map(map_spec)
    figures = out / "figures"
    plot_curves(curves, min(window, len(episodes)), f"{tile_map.name}: distributed run", figures / "curves.png")
    path_file = out / LAST_PATH_FILE
    if path_file.exists():
        path = [tuple(p) for p in json.loads(path_file.read_text())]
        plot_map(tile_map, {"last episode": path}, figures / "last_path.png")
    return summary
