"""Checkpoints of in-process runs, so an experiment killed at any moment resumes to the same results.

One file per job (map, variant, run) in ``RUNDIR/checkpoints/``, in the one checkpoint format
(adrl/checkpoint_files.py; its header also names the job, the episodes done and whether the job
finished): the rows so far and the whole state of the run (learners with their random streams,
the environment; or the compiled kernel's arrays and generator).
Every random stream is part of the state, so nothing depends on when a run was
stopped (docs/design.md, "Runs, seeds and stops").

Each file carries a MAC with the run folder's key (``run.key``, made 0600 by the folder's first
run), so an edited file, or one copied from another run's folder, is refused. The current file is
kept as ``.prev`` when a new one is written. A refused file (truncated, corrupt, tampered, another
run's, other configuration or format) is named in one line and the previous one is used; with no good
one the job starts over. One written by another version of adrl stops the resume instead (nothing
is run again): ``allow_other_version`` (``adrl run --resume RUNDIR --allow-other-version``) goes on
from it.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..auth.keys import folder_key
from ..checkpoint_files import CheckpointRefused, OtherCodeVersion, config_hash, read_checkpoint, write_checkpoint
from ..errors import AdrlError
from ..names import RUN_KEY_FILE

__all__ = ["FOLDER", "Checkpoint", "CheckpointRefused", "CheckpointStore", "config_hash"]

FOLDER = "checkpoints"


@dataclass(frozen=True)
class Checkpoint:
    episodes: int
    finished: bool
    payload: Any


class CheckpointStore:
    """The checkpoints of one experiment's jobs (the file format: adrl/checkpoint_files.py)."""

    def __init__(self, run_dir: Path, config_json: str, allow_other_version: bool = False) -> None:
        """Reads the folder's key (makes it, the first time): ``run_dir`` must exist."""
        self.folder = run_dir / FOLDER
        self.hash = config_hash(config_json)
        self.key = folder_key(run_dir / RUN_KEY_FILE)
        self.allow_other_version = allow_other_version

    def path(self, job: Any) -> Path:
        return self.folder / f"{job.map_spec.replace('/', '_')}__{job.variant}__run{job.run}.ckpt"

    def save(self, job: Any, episodes: int, finished: bool, payload: Any) -> None:
        path = self.path(job)
        temporary = path.with_suffix(".new")
        write_checkpoint(temporary, {"config": self.hash, "job": [job.map_spec, job.variant, job.run],
                                     "episodes": episodes, "finished": finished}, payload, self.key)
        if path.exists():
            os.replace(path, path.with_suffix(".ckpt.prev"))
        os.replace(temporary, path)

    def load(self, job: Any) -> Checkpoint | None:
        """The job's newest usable checkpoint (the previous one if the newest is refused), or None. AdrlError
        for one of another code version: the resume stops rather than run the job again."""
        path = self.path(job)
        for candidate in (path, path.with_suffix(".ckpt.prev")):
            if not candidate.exists():
                continue
            try:
                return self.read(candidate, job)
            except OtherCodeVersion as err:
                raise AdrlError(str(err)) from None
            except CheckpointRefused as err:
                print(f"adrl: {err}; using the previous one", file=sys.stderr, flush=True)
        return None

    def read(self, path: Path, job: Any) -> Checkpoint:
        header, payload = read_checkpoint(path, {"config": self.hash, "job": [job.map_spec, job.variant, job.run]},
                                          self.key, allow_other_version=self.allow_other_version)
        return Checkpoint(int(header["episodes"]), bool(header["finished"]), payload)
