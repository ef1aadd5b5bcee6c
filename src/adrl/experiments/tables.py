"""Result tables as CSV: one row a record, for programs (pandas, R, a spreadsheet) to read."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any


def write_table(path: Path, rows: list[dict[str, Any]]) -> None:
    """A CSV of every key any row has, in the order keys first appear (a JSON record read back says why a value
    is null in a key of its own)."""
    fields = list(dict.fromkeys(key for row in rows for key in row))
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
