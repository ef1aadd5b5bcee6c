"""Checkpoints of in-process runs, so an experiment killed at any moment resumes to the same results.

One file per job (map, variant, run) in ``RUNDIR/checkpoints/``: a one-line JSON
header (format, version, the configuration's hash, the job, episodes done,
whether the job finished, the payload's length and SHA-256) and a pickled
payload: the rows so far and the whole state of the run (learners with their
random streams, the environment; or the compiled kernel's arrays and generator).
Every random stream is part of the state, so nothing depends on when a run was
stopped (docs/design.md, "Runs, seeds and stops").

Written atomically: a temporary file, fsync, the current one kept as ``.prev``,
rename. A truncated, corrupt, other-configuration or other-version file is
refused with one line naming it and the reason, and the previous one is used; with
no good one the job starts over. The checksum catches accidents, not attacks:
load checkpoints only from run folders you trust (they are pickles).
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

FORMAT = "adrl-checkpoint"
VERSION = 1
FOLDER = "checkpoints"


def config_hash(config_json: str) -> str:
    return hashlib.sha256(config_json.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Checkpoint:
    episodes: int
    finished: bool
    payload: Any


class CheckpointRefused(Exception):
    """A checkpoint file that must not be used; the message says which and why, in one line."""


class CheckpointStore:
    """The checkpoints of one experiment's jobs."""

    def __init__(self, run_dir: Path, config_json: str) -> None:
        self.folder = run_dir / FOLDER
        self.hash = config_hash(config_json)

    def path(self, job: Any) -> Path:
        return self.folder / f"{job.map_spec.replace('/', '_')}__{job.variant}__run{job.run}.ckpt"

    def save(self, job: Any, episodes: int, finished: bool, payload: Any) -> None:
        data = pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL)
        header = {"format": FORMAT, "version": VERSION, "config": self.hash,
                  "job": [job.map_spec, job.variant, job.run], "episodes": episodes, "finished": finished,
                  "bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}
        self.folder.mkdir(parents=True, exist_ok=True)
        path = self.path(job)
        temporary = path.with_suffix(".tmp")
        with open(temporary, "wb") as handle:
            handle.write(json.dumps(header, sort_keys=True).encode() + b"\n" + data)
            handle.flush()
            os.fsync(handle.fileno())
        if path.exists():
            os.replace(path, path.with_suffix(".ckpt.prev"))
        os.replace(temporary, path)
        directory = os.open(self.folder, os.O_RDONLY)
        try:
            os.fsync(directory)
        finally:
            os.close(directory)

    def load(self, job: Any) -> Checkpoint | None:
        """The job's newest usable checkpoint (the previous one if the newest is refused), or None."""
        path = self.path(job)
        for candidate in (path, path.with_suffix(".ckpt.prev")):
            if not candidate.exists():
                continue
            try:
                return self.read(candidate, job)
            except CheckpointRefused as err:
                print(f"adrl: {err}", file=sys.stderr, flush=True)
        return None

    def read(self, path: Path, job: Any) -> Checkpoint:
        raw = path.read_bytes()
        line, _, data = raw.partition(b"\n")
        try:
            header = json.loads(line)
            if not isinstance(header, dict) or header.get("format") != FORMAT:
                raise ValueError
        except ValueError:
            raise CheckpointRefused(f"checkpoint {path} refused: not an adrl checkpoint (its first line is not the "
                                    f"{FORMAT} header); using the previous one") from None
        if header.get("version") != VERSION:
            raise CheckpointRefused(f"checkpoint {path} refused: version {header.get('version')!r}, this adrl reads "
                                    f"version {VERSION}; using the previous one")
        if header.get("config") != self.hash:
            raise CheckpointRefused(f"checkpoint {path} refused: written for another configuration (hash "
                                    f"{header.get('config')}, this run's is {self.hash}); using the previous one")
        if header.get("job") != [job.map_spec, job.variant, job.run]:
            raise CheckpointRefused(f"checkpoint {path} refused: it holds job {header.get('job')}, not "
                                    f"{[job.map_spec, job.variant, job.run]}; using the previous one")
        if len(data) != header.get("bytes"):
            raise CheckpointRefused(f"checkpoint {path} refused: truncated ({len(data)} of {header.get('bytes')} "
                                    f"payload bytes); using the previous one")
        if hashlib.sha256(data).hexdigest() != header.get("sha256"):
            raise CheckpointRefused(f"checkpoint {path} refused: corrupt (its payload does not match its SHA-256); "
                                    f"using the previous one")
        try:
            payload = pickle.loads(data)
        except Exception as err:  # a payload that passed the checksum but not unpickling: another adrl's classes
            raise CheckpointRefused(f"checkpoint {path} refused: unreadable payload ({type(err).__name__}); "
                                    f"using the previous one") from None
        return Checkpoint(int(header["episodes"]), bool(header["finished"]), payload)
