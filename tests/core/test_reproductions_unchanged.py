"""Restructuring changes no number: the reproductions write the episodes.csv they wrote before it.

The hashes were recorded on commit c725d5d (before the third wave's restructuring), by the same
commands. The full reproductions (20 runs x 10,000 episodes; minutes each) were compared the same way on
2026-12-20 (docs/results.md, "Unchanged by restructuring"); here, the same code paths on 3 runs x 1,500
episodes, on the default (compiled) engine with its greedy rollouts.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from adrl.cli import main

RECORDED = {  # adrl reproduce TASK --runs 3 --episodes 1500, at c725d5d
    "navigation": "22304a7aea08826afee2c640ddb2248596b121811459ea89f1d40b130e2c1dcb",
    "box-pushing": "8a72f103f050606ce25239b5e481b15eec358c2ec105a0f452dc55510bec3d88",
}


@pytest.mark.parametrize("task", list(RECORDED))
def test_a_reproduction_writes_the_episodes_it_wrote_before(task: str, tmp_path: Path, capsys):
    assert main(["reproduce", task, "--runs", "3", "--episodes", "1500", "--out", str(tmp_path)]) == 0
    assert hashlib.sha256((tmp_path / "episodes.csv").read_bytes()).hexdigest() == RECORDED[task]
