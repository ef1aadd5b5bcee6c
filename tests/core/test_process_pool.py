"""The local engine (adrl/experiments/engines.py ProcessPool): this process works on the runs while the pool's
processes start, each takes a run once idle, and every run's result comes back once, whoever ran it."""

from __future__ import annotations

import functools
import os
import time
from pathlib import Path

import pytest

from adrl.experiments.engines import ProcessPool


def whose(marker: Path, parent: int, item: int) -> tuple[int, int]:
    """The item and the process that ran it. A pool process leaves ``marker``; this process, on its first item,
    waits for it, so the pool's process surely takes some (a condition, not a race)."""
    if os.getpid() != parent:
        marker.touch()
    elif item == 0:
        deadline = time.monotonic() + 120
        while not marker.exists():
            assert time.monotonic() < deadline, "the pool's process never took a run"
            time.sleep(0.01)
    return item, os.getpid()


def fails_on_seven(item: int) -> int:
    if item == 7:
        raise ValueError("run 7 is broken")
    return item


def test_every_item_comes_back_once_and_both_this_process_and_the_pool_take_some(tmp_path: Path):
    run = functools.partial(whose, tmp_path / "pool-took-one", os.getpid())
    results = list(ProcessPool(2).map_unordered(run, range(40)))
    assert sorted(item for item, _ in results) == list(range(40))
    assert {pid for _, pid in results} - {os.getpid()}, "the pool's process takes runs once it is up"
    assert os.getpid() in {pid for _, pid in results}, "this process works on the runs too"


def test_an_error_in_a_run_is_raised_whoever_ran_it():
    with pytest.raises(ValueError, match="run 7 is broken"):
        list(ProcessPool(2).map_unordered(fails_on_seven, range(50)))
