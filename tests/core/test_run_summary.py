"""The environment node's run summary and episode table (adrl/runtime/report.py): a run's memory does not grow
with its length (docs/performance.md, "The soak"), and summary.json says what the whole run's rows say."""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from adrl.errors import AdrlError
from adrl.names import EPISODES_FILE
from adrl.runtime.report import SUMMARY_METRICS, EpisodeTable, RunSummary, read_episode_table
from adrl.worlds.environment import EpisodeMetrics
from adrl.worlds.greedy import NOT_EVALUATED, REACHED


def episodes(count: int, seed: int) -> list[EpisodeMetrics]:
    rng = np.random.default_rng(seed)
    steps = np.cumsum(rng.integers(1, 300, count))
    return [EpisodeMetrics(episode=e, path_length=float(rng.random() * 100), decisions=int(rng.integers(1, 300)),
                           sample_complexity=int(rng.integers(1, 3000)), new_actions=int(rng.integers(0, 5)),
                           steps=int(steps[e]), truncated=bool(rng.random() < 0.2),
                           greedy_path_length=float(rng.random() * 50),
                           greedy_reached=int(rng.choice([NOT_EVALUATED, 0, 1], p=[0.8, 0.1, 0.1])))
            for e in range(count)]


def whole_run_summary(rows: list[EpisodeMetrics], window: int) -> dict:
    """What summary.json must say, from every row at once (adrl/names.py, SUMMARY_FILE: final-window means)."""
    last = rows[-max(1, min(window, len(rows))):] if rows else []
    rollouts = [m for m in rows if m.greedy_reached != NOT_EVALUATED]
    return {"episodes": len(rows), "window": max(1, min(window, len(rows))),
            "truncated_episodes": sum(m.truncated for m in rows), "total_steps": rows[-1].steps if rows else 0,
            **{metric: float(np.mean([getattr(m, metric) for m in last])) if last else 0.0
               for metric in SUMMARY_METRICS},
            "greedy": {"rollouts": len(rollouts), "reached": sum(m.greedy_reached == REACHED for m in rollouts),
                       "last_path_length": rollouts[-1].greedy_path_length if rollouts else None,
                       "last_reached": rollouts[-1].greedy_reached == REACHED if rollouts else None}}


@pytest.mark.parametrize(("count", "window"), [(0, 100), (1, 100), (7, 3), (250, 100), (1000, 1), (40, 0)])
def test_the_summary_kept_as_episodes_finish_is_the_whole_runs(count: int, window: int):
    rows = episodes(count, seed=count + window)
    summary = RunSummary(window)
    for metrics in rows:
        summary.add(metrics)
    assert summary.as_dict() == whole_run_summary(rows, window)
    assert RunSummary(window, rows).as_dict() == summary.as_dict(), "built from a table read back: the same"


def test_a_long_run_keeps_only_its_final_window_in_memory():
    """20,000 episodes cost a summary of window 100 no more than a few kB (kept all, they took ~8 MB)."""
    summary = RunSummary(100, episodes(200, seed=1))
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        for metrics in episodes(20_000, seed=2):
            summary.add(metrics)
        kept = tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()
    assert summary.episodes == 20_200
    assert kept < 200_000, f"the summary kept {kept:,} bytes for 20,000 episodes"


def write_table(folder: Path, rows: list[EpisodeMetrics]) -> bytes:
    with EpisodeTable(folder) as table:
        for metrics in rows:
            table.append(metrics)
    return (folder / EPISODES_FILE).read_bytes()


def test_going_on_keeps_the_tables_first_rows_as_they_are_and_drops_the_rest(tmp_path: Path):
    rows = episodes(6, seed=3)
    written = write_table(tmp_path, rows[:5])
    with open(tmp_path / EPISODES_FILE, "ab") as cut:
        cut.write(b"5,12.5,3")  # a row a crash cut off
    lines = written.splitlines(keepends=True)
    with EpisodeTable(tmp_path, keep=3) as table:
        assert (tmp_path / EPISODES_FILE).read_bytes() == b"".join(lines[:4]), "the header and three rows, as written"
        table.append(rows[5])
    assert read_episode_table(tmp_path / EPISODES_FILE) == [*rows[:3], rows[5]]


@pytest.mark.parametrize("cut", [False, True])
def test_a_table_short_of_the_checkpoints_episodes_is_refused_in_one_line(tmp_path: Path, cut: bool):
    write_table(tmp_path, episodes(4, seed=4))
    if cut:
        with open(tmp_path / EPISODES_FILE, "ab") as table:
            table.write(b"4,1.0")
    with pytest.raises(AdrlError) as refused:
        EpisodeTable(tmp_path, keep=5)
    assert str(refused.value) == (f"{tmp_path / EPISODES_FILE} holds 4 finished episodes, the checkpoint after 5 "
                                  f"needs them all")
    (tmp_path / EPISODES_FILE).unlink()
    with pytest.raises(AdrlError, match="holds 0 finished episodes, the checkpoint after 5 needs them all"):
        EpisodeTable(tmp_path, keep=5)


def test_a_fresh_table_in_a_new_folder_holds_only_its_own_rows_as_0_1_and_newlines(tmp_path: Path):
    rows = episodes(8, seed=5)
    folder = tmp_path / "runs" / "a"  # made with its parents
    write_table(folder, rows)
    written = write_table(folder, rows[:3])  # a run started anew over an old table
    assert read_episode_table(folder / EPISODES_FILE) == rows[:3]
    assert read_episode_table(folder / EPISODES_FILE, 2) == rows[:2]
    assert b"\r" not in written and b"True" not in written and b"False" not in written, "booleans as 0/1, \\n rows"


def test_an_unreadable_table_is_refused_in_one_line(tmp_path: Path):
    (tmp_path / EPISODES_FILE).mkdir()
    with pytest.raises(AdrlError, match=r"cannot read episode table .*episodes\.csv: Is a directory"):
        read_episode_table(tmp_path / EPISODES_FILE)
    with pytest.raises(AdrlError, match=r"cannot read episode table .*episodes\.csv: Is a directory"):
        EpisodeTable(tmp_path, keep=1)
