"""Checkpoints of in-process runs, so an experiment killed at any moment resumes to the same results.

One file per job (map, variant, run) in ``RUNDIR/checkpoints/``, in the one checkpoint format
(adrl/checkpoint_files.py; its header also names the job, the episodes done and whether the job
finished): the rows so far and the whole state of the run (learners with their random streams,
the environment; or the compiled kernel's arrays and generator).
Every random stream is part of the state, so nothing depends on when a run was
stopped (docs/design.md, "Runs, seeds and stops").

The current file is kept as ``.prev`` when a new one is written. A refused file
(truncated, corrupt, other configuration or version) is named in one line and the
previous one is used; with no good one the job starts over.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..checkpoint_files import CheckpointRefused, config_hash, read_checkpoint, write_checkpoint

__all__ = ["FOLDER", "Checkpoint", "CheckpointRefused", "CheckpointStore", "config_hash"]

FOLDER = "checkpoints"


@dataclass(frozen=True)
class Checkpoint:
    episodes: int
    finished: bool
    payload: Any


class CheckpointStore:
    """The checkpoints of one experiment's jobs (the file format: adrl/checkpoint_files.py)."""

    def __init__(self, run_dir: Path, config_json: str) -> None:
        self.folder = run_dir / FOLDER
        self.hash = config_hash(config_json)

    def path(self, job: Any) -> Path:
        return self.folder / f"{job.map_spec.replace('/', '_')}__{job.variant}__run{job.run}.ckpt"

    def save(self, job: Any, episodes: int, finished: bool, payload: Any) -> None:
        path = self.path(job)
        temporary = path.with_suffix(".new")
        write_checkpoint(temporary, {"config": self.hash, "job": [job.map_spec, job.variant, job.run],
                                     "episodes": episodes, "finished": finished}, payload)
        if path.exists():
            os.replace(path, path.with_suffix(".ckpt.prev"))
        os.replace(temporary, path)

    def load(self, job: Any) -> Checkpoint | None:
        """The job's newest usable checkpoint (the previous one if the newest is refused), or None."""
        path = self.path(job)
        for candidate in (path, path.with_suffix(".ckpt.prev")):
            if not candidate.exists():
                continue
            try:
                return self.read(candidate, job)
            except CheckpointRefused as err:
                print(f"adrl: {err}; using the previous one", file=sys.stderr, flush=True)
        return None

    def read(self, path: Path, job: Any) -> Checkpoint:
        header, payload = read_checkpoint(path, {"config": self.hash, "job": [job.map_spec, job.variant, job.run]})
        return Checkpoint(int(header["episodes"]), bool(header["finished"]), payload)
