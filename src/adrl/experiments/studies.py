"""A study: many experiments run in one pool, each in a folder of its own that marks it done (finals.json), so a
stopped study goes on where it stopped (`adrl reproduce noise`, `adrl reproduce continuous`).

Each experiment's folder holds config.json (`adrl run --config FOLDER/config.json` re-runs it exactly, episodes.csv
included, which a study does not keep: its folders would be gigabytes), summary.json and finals.json.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..json_files import read_json, write_json
from .checkpoints import FOLDER as CHECKPOINTS, CheckpointStore
from .config import ExperimentConfig
from .jobs import JobResult
from .paper_claims import judge
from .summary import run_finals

FINALS_FILE = "finals.json"

Record = Callable[[ExperimentConfig, Path, list[JobResult]], dict[str, Any]]
"""What writes one finished experiment's folder and returns its record (``record_study``, or one that adds to it)."""


def start_study(config: ExperimentConfig, folder: Path) -> CheckpointStore | None:
    """A study's experiment's folder before its runs (config.json), and its checkpoints (a stopped study goes on)."""
    folder.mkdir(parents=True, exist_ok=True)
    config_json = config.to_json()
    (folder / "config.json").write_text(config_json + "\n")
    return CheckpointStore(folder, config_json, False) if config.checkpoint_period else None


def record_study(config: ExperimentConfig, folder: Path, results: list[JobResult]) -> dict[str, Any]:
    """An experiment's results into its folder: summary.json, and finals.json (its finals and claims: what the
    report reads, and the mark that it is done); returns that record."""
    from .summary import summarise

    # no IQMs (adrl/experiments/aggregates.py): a study's hundreds of intervals, ~0.3 s each, would take most of it
    write_json(folder / "summary.json", summarise(config, results, aggregates=False), sort_keys=True)
    record = {"finals": run_finals(config, results), "claims": judge(config, results)}
    write_json(folder / FINALS_FILE, record)
    shutil.rmtree(folder / CHECKPOINTS, ignore_errors=True)
    return record


def run_studies(out: Path, plan: list[tuple[str, ExperimentConfig]], workers: int, desc: str,
                record: Record = record_study, show_progress: bool = True, cluster: str = "") -> list[dict[str, Any]]:
    """Every experiment (label, config) of ``plan`` in one pool of ``workers`` or on one Ray ``cluster``, each in
    ``out/LABEL``; those already done are read back. Returns their records, in plan order."""
    from tqdm import tqdm

    from .runner import run_plan

    out.mkdir(parents=True, exist_ok=True)
    records: dict[int, dict[str, Any]] = {}
    todo = []
    for i, (label, _) in enumerate(plan):
        done = out / label / FINALS_FILE
        if done.exists():
            records[i] = read_json(done)
        else:
            todo.append(i)
    total = sum(len(plan[i][1].maps) * len(plan[i][1].variants) * plan[i][1].runs for i in todo)
    with tqdm(total=total, unit="run", disable=not show_progress, desc=desc, smoothing=0.05) as bar:
        def finished(k: int, results: list[JobResult]) -> None:
            label, config = plan[todo[k]]
            records[todo[k]] = record(config, out / label, results)

        run_plan([(plan[i][1], start_study(plan[i][1], out / plan[i][0])) for i in todo], workers, finished,
                 lambda _: bar.update(1), cluster)
    return [records[i] for i in range(len(plan))]
