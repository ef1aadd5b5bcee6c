"""Restructuring changes no number: the reproductions write the episodes.csv they wrote before it, in
every column they had then (columns added since, such as the noise's ``greedy_success``, are left out
before hashing, so what is hashed is byte for byte the file of then).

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

ADDED_SINCE = ("greedy_success",)
"""Columns episodes.csv gained after the hashes were recorded."""


def columns_of_then(csv_bytes: bytes) -> bytes:
    lines = csv_bytes.decode().splitlines(keepends=True)
    header = lines[0].rstrip("\r\n").split(",")
    keep = [i for i, name in enumerate(header) if name not in ADDED_SINCE]
    assert len(keep) == len(header) - len(ADDED_SINCE), "a column added since is missing"
    out = []
    for line in lines:
        body = line.rstrip("\r\n")
        cells = body.split(",")
        out.append(",".join(cells[i] for i in keep) + line[len(body):])
    return "".join(out).encode()

RECORDED = {  # adrl reproduce TASK --runs 3 --episodes 1500, at c725d5d
    "navigation": "22304a7aea08826afee2c640ddb2248596b121811459ea89f1d40b130e2c1dcb",
    "box-pushing": "8a72f103f050606ce25239b5e481b15eec358c2ec105a0f452dc55510bec3d88",
}


@pytest.mark.parametrize("task", list(RECORDED))
def test_a_reproduction_writes_the_episodes_it_wrote_before(task: str, tmp_path: Path, capsys):
    assert main(["reproduce", task, "--runs", "3", "--episodes", "1500", "--out", str(tmp_path)]) == 0
    written = columns_of_then((tmp_path / "episodes.csv").read_bytes())
    assert hashlib.sha256(written).hexdigest() == RECORDED[task]
