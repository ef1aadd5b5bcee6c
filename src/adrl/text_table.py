"""Tables printed for people: columns as wide as their widest cell, so no value runs into the next
(a map given by its path is as long as it is), and no value printed as ``nan``."""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = ["NO_VALUE", "mean_ci", "number", "text_table"]

NO_VALUE = "n/a"


def number(value: float, spec: str = ".2f") -> str:
    """``value`` formatted with ``spec``; ``n/a`` when it is not a finite number."""
    return format(value, spec) if math.isfinite(value) else NO_VALUE


def mean_ci(mean: float, half: float) -> str:
    """'12.34 +- 0.56'; ``n/a`` for a mean there is no value for (every greedy rollout failed)."""
    if not math.isfinite(mean):
        return NO_VALUE
    return f"{mean:.2f} +- {half:.2f}" if math.isfinite(half) else f"{mean:.2f}"


def text_table(header: Sequence[str], rows: Sequence[Sequence[object]], left: int = 2, indent: str = "  ") -> str:
    """Rows under a header, the first ``left`` columns left-aligned and the others right-aligned, two spaces
    between columns."""
    cells = [[str(c) for c in header]] + [[str(c) for c in row] for row in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(header))]
    lines = ["  ".join(cell.ljust(w) if i < left else cell.rjust(w) for i, (cell, w) in enumerate(zip(row, widths, strict=False)))
             for row in cells]
    return "\n".join(indent + line.rstrip() for line in lines)
