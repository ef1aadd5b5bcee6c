"""Every JSON file adrl writes parses with a strict reader (no NaN or Infinity tokens); a value that is not
a finite number is null with its reason beside it; and the printed tables stay aligned and read n/a."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import pytest

from adrl.cli import main
from adrl.json_files import dumps, read_json, write_json


def strictly(text: str) -> Any:
    """json.loads as JavaScript's JSON.parse reads: NaN, Infinity and -Infinity are refused."""
    def refuse(token: str) -> None:
        raise ValueError(f"not JSON: {token}")

    return json.loads(text, parse_constant=refuse)


def test_a_value_that_is_not_a_finite_number_is_null_with_its_reason(tmp_path: Path):
    data = {"p": math.nan, "p_null": "fewer than two runs", "g": math.inf, "mean": 1.5, "mean_null": "unused",
            "band": [1.0, -math.inf], "nested": {"relative": math.nan}}
    write_json(tmp_path / "x.json", data)
    written = strictly((tmp_path / "x.json").read_text())
    assert written == {"p": None, "p_null": "fewer than two runs", "g": None, "g_null": "+Infinity", "mean": 1.5,
                       "band": [1.0, None], "nested": {"relative": None,
                                                       "relative_null": "NaN (no value: nothing to compute it from)"}}
    back = read_json(tmp_path / "x.json")
    assert math.isnan(back["p"]) and back["g"] == math.inf and back["mean"] == 1.5
    assert math.isnan(back["nested"]["relative"])
    with pytest.raises(ValueError):
        strictly(json.dumps({"p": math.nan}))  # the reader is strict: what Python's json would have written
    assert dumps({"a": 1}, sort_keys=True) == json.dumps({"a": 1}, sort_keys=True), "finite data: the same bytes"


def test_every_json_file_of_a_reproduction_parses_strictly(tmp_path: Path, capsys):
    out = tmp_path / "paper"
    assert main(["reproduce", "box-pushing", "--runs", "2", "--episodes", "1800", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    files = sorted(out.glob("*.json"))
    assert {f.name for f in files} >= {"config.json", "summary.json", "paths.json", "claims.json"}
    for path in files:
        strictly(path.read_text())
    plateau = strictly((out / "summary.json").read_text())["maps"]["box9"]["jal"]["new_actions"]["plateau"]
    assert plateau["relative"] is None and plateau["relative_null"] == "the last window's mean is 0", \
        "JAL discovers nothing: a change relative to zero has no value, and says why"
    assert not re.search(r"\bnan\b", printed, re.IGNORECASE), printed


def test_the_summary_table_stays_aligned_and_reads_na_when_no_rollout_reached(tmp_path: Path, capsys):
    """A map given by its path is long; five decisions never reach G1's goal, so no greedy path has a value."""
    map_path = str(Path(__file__).resolve().parents[2] / "src" / "adrl" / "data" / "maps" / "g1.map")
    assert main(["run", "--preset", "navigation", "--maps", map_path, "--variants", "sarsa", "sarsa-ad@0",
                 "--runs", "2", "--episodes", "40", "--max-decisions", "5", "--no-figures", "--out",
                 str(tmp_path / "run")]) == 0
    lines = capsys.readouterr().out.splitlines()
    header = next(i for i, line in enumerate(lines) if line.split()[:2] == ["map", "variant"])
    table = lines[header:header + 3]
    column = table[0].index("variant")
    assert all(line[column - 2:column] == "  " and line[column:].split()[0] in ("variant", "sarsa", "sarsa-ad@0")
               for line in table), table
    assert all(line.startswith(f"  {map_path}  ") for line in table[1:])
    assert table[1].split()[2] == "n/a" and not any(re.search(r"\bnan\b", line) for line in lines), lines
