"""Summaries and figures of a distributed run, from the environment's episodes.csv."""

from __future__ import annotations

import csv
import itertools
import json
from collections.abc import Callable, Sequence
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

    def __init__(self, output_dir: str | Path, rows: Sequence[EpisodeMetrics] = ()) -> None:
        """``rows``: the episodes a run that goes on from a checkpoint already has (the file is written anew)."""
        self._file = None
        if output_dir:
            Path(output_dir).mkdir(parents=True, exist_ok=True)
            self._file = open(Path(output_dir) / EPISODES_FILE, "w", newline="")  # noqa: SIM115 - closed by close()
            self._writer = csv.writer(self._file, lineterminator="\n")
            self._writer.writerow(METRIC_FIELDS)
            for metrics in rows:
                self.append(metrics)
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


def read_episode_table(path: Path, limit: int | None = None) -> list[EpisodeMetrics]:
    """The per-episode metrics a run wrote (episodes.csv of an env node), by column name; with ``limit``, the
    first that many (a crash may have cut the row after them)."""
    try:
        with open(path, newline="") as table:
            rows = list(itertools.islice(csv.DictReader(table), limit))
    except OSError as err:
        raise AdrlError(f"cannot read episode table {path}: {err.strerror}") from err
    return [EpisodeMetrics(**{name: parse(row[name]) for name, parse in METRIC_PARSERS.items()}) for row in rows]


def metric_rows(episodes: list[EpisodeMetrics]) -> list[tuple[Any, ...]]:
    return [tuple(getattr(m, f) for f in METRIC_FIELDS) for m in episodes]


def summarise_run(episodes: list[EpisodeMetrics], window: int) -> dict[str, Any]:
    window = max(1, min(window, len(episodes)))
    last = episodes[-window:]
    summary: dict[str, Any] = {"episodes": len(episodes), "window": window,
                               "truncated_episodes": sum(m.truncated for m in episodes),
                               "total_steps": episodes[-1].steps if episodes else 0}
    for metric in SUMMARY_METRICS:
        values = np.array([getattr(m, metric) for m in last], dtype=float)
        summary[metric] = float(values.mean()) if len(values) else 0.0
    rollouts = [m for m in episodes if m.greedy_reached != NOT_EVALUATED]
    summary["greedy"] = {"rollouts": len(rollouts), "reached": sum(m.greedy_reached == REACHED for m in rollouts),
                         "last_path_length": rollouts[-1].greedy_path_length if rollouts else None,
                         "last_reached": rollouts[-1].greedy_reached == REACHED if rollouts else None}
    return summary


def summary_window(episodes: int) -> int:
    """The final window a run's summary averages over: a third of the run, at most 100 episodes."""
    return max(1, min(100, episodes // 3))


def write_summary(out: Path, episodes: list[EpisodeMetrics], window: int, ended: str = "completed") -> dict[str, Any]:
    """summary.json of the finished episodes; ``ended`` says how the run ended (completed, stopped by ...)."""
    summary = {**summarise_run(episodes, window), "ended": ended}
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
    summary = write_summary(out, episodes, window)
    curves = {label: {m: np.array([[getattr(e, m) for e in episodes]], dtype=float) for m in INPUTS}}
    tile_map = resolve_map(map_spec)
    figures = out / "figures"
    plot_curves(curves, min(window, len(episodes)), f"{tile_map.name}: distributed run", figures / "curves.png")
    path_file = out / LAST_PATH_FILE
    if path_file.exists():
        path = [tuple(p) for p in json.loads(path_file.read_text())]
        plot_map(tile_map, {"last episode": path}, figures / "last_path.png")
    return summary
