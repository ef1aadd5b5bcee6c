"""The recording written by a process of its own, off the run's critical path (issue #36; docs/design.md,
"Recording off the critical path"): opt-in (``ADRL_RECORDING_WRITER=process``), as it measured no faster than
writing in the environment's process on the 2-core VM.

A recorded distributed run spent about 10-17% of its time in the environment node's ``McapRecorder.write``:
mcap's ``add_message`` (pure Python, ~4 µs a message) and the chunks' zstd compression (~4 µs a message more),
for the six to eight messages of every joint step. ``RecordingProcess`` keeps the recorder's interface, and
each ``write`` only appends the message to a batch (well under a microsecond); the batch goes to the writer
process, which runs the same ``McapRecorder``, whenever it holds BATCH_BYTES or half a flush period has passed,
in one pipe write. The idea: the lockstep leaves a CPU idle while one node works, and the writer would use it.
With four nodes and the writer on two cores it did not show (docs/design.md).

What is promised is what the recorder promises (adrl/logs/recorder.py): every message in the order written,
the rosbag2 layout, a file that holds everything up to about one flush period before a SIGKILL (the writer dies
with its parent: PR_SET_PDEATHSIG), and ``flush`` returns only once everything written so far is on disk, so a
checkpoint's counts are in the file. The pipe applies back-pressure: a writer that falls behind slows the run;
it never drops a message.
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import signal
import time
from collections import Counter
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

from ..errors import LogError
from .recorder import FLUSH_PERIOD, McapRecorder

WRITER_VARIABLE = "ADRL_RECORDING_WRITER"
"""``process``: the environment's recording written by a writer process; unset or ``inline``: in the environment's
own process, the default, which measured no slower on the 2-core VM (docs/performance.md, "Load and scale")."""
BATCH_BYTES = 256 * 1024
"""A batch goes to the writer when its messages hold this many bytes (or a flush period has passed)."""
PR_SET_PDEATHSIG = 1


def open_recording(path: str | Path, flush_period: float = FLUSH_PERIOD) -> RecordingProcess | McapRecorder:
    """The environment's recording: in this process, or in a writer process when WRITER_VARIABLE says so."""
    writer = os.environ.get(WRITER_VARIABLE, "inline")
    if writer not in ("process", "inline"):
        raise LogError(f"{WRITER_VARIABLE}={writer!r} is not accepted; use 'process' or 'inline'")
    return RecordingProcess(path, flush_period) if writer == "process" else McapRecorder(path, flush_period)


class RecordingProcess:
    """An McapRecorder in a child process; the same methods (``write`` batches, ``flush`` waits for the disk)."""

    def __init__(self, path: str | Path, flush_period: float = FLUSH_PERIOD) -> None:
        self.path = Path(path)
        self.flush_period = flush_period
        self.counts: Counter[str] = Counter()
        self._batch: list[tuple[str, bytes, int, int | None]] = []
        self._bytes = 0
        self._sent_at = time.monotonic()
        self._closed = False
        ours, theirs = multiprocessing.Pipe()
        self._conn: Connection = ours
        self._process = multiprocessing.get_context("spawn").Process(
            target=_serve, args=(theirs, str(self.path), flush_period), name="adrl-recording", daemon=True)
        self._process.start()
        theirs.close()
        self._call("open")

    # --- McapRecorder's interface -----------------------------------------------------------------

    def add_topic(self, topic: str, type_name: str, qos: str | None = None) -> None:
        self._send(("topic", topic, type_name, qos))

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int | None = None) -> None:
        """On the run's critical path: an append, and a pipe write once a batch is full."""
        self._batch.append((topic, data, log_time, publish_time))
        self.counts[topic] += 1
        self._bytes += len(data)
        if self._bytes >= BATCH_BYTES:
            self._send_batch()

    def maybe_flush(self) -> None:
        """A batch every half flush period, which the writer has on disk half a period later at most: what a
        SIGKILL loses stays within about one flush period, as with the recorder in this process."""
        if time.monotonic() - self._sent_at >= self.flush_period / 2:
            self._send_batch()

    def flush(self) -> None:
        """Everything written so far, on disk, when this returns."""
        self._send_batch()
        self._call("flush")

    def copy_from(self, source: Path, counts: dict[str, int]) -> None:
        self._send_batch()
        self._call("copy", str(source), dict(counts))
        for topic, n in counts.items():
            self.counts[topic] += n

    def add_run_metadata(self, config: dict[str, Any], seed: int) -> None:
        self._send(("meta", config, seed))

    def __enter__(self) -> RecordingProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> dict[str, int]:
        """The rosbag2 metadata, the summary and the footer written; the messages per topic."""
        if not self._closed:
            self._closed = True
            self._send_batch()
            self._call("close")
            self._conn.close()
            self._process.join(timeout=60)
        return dict(self.counts)

    # --- the pipe ---------------------------------------------------------------------------------

    def _send_batch(self) -> None:
        if self._batch:
            batch, self._batch, self._bytes = self._batch, [], 0
            self._send(("batch", batch))
        self._sent_at = time.monotonic()

    def _send(self, request: tuple[Any, ...]) -> None:
        try:
            self._conn.send(request)
        except (BrokenPipeError, ConnectionResetError, EOFError):
            raise LogError(f"{self.path}: the recording's writer process stopped ({self._why()})") from None

    def _call(self, *request: Any) -> None:
        """A request the writer answers: its error, if it had one, raised here."""
        self._send(request)
        try:
            ok, detail = self._conn.recv()
        except (EOFError, ConnectionResetError):
            raise LogError(f"{self.path}: the recording's writer process stopped ({self._why()})") from None
        if not ok:
            raise LogError(detail)

    def _why(self) -> str:
        self._process.join(timeout=5)
        return f"exit code {self._process.exitcode}"


def _serve(conn: Connection, path: str, flush_period: float) -> None:
    """The writer process: one McapRecorder, fed by the pipe until ``close`` (or the parent's end)."""
    with contextlib.suppress(OSError, AttributeError):  # not Linux: it outlives a SIGKILLed parent until EOF
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)  # dies with its parent
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a Ctrl-C is the parent's to handle; it closes us
    recorder: McapRecorder | None = None
    error = ""
    while True:
        try:
            request = conn.recv()
        except (EOFError, OSError):
            if recorder is not None:
                recorder.flush()  # the parent is gone without closing: keep what came, as after a SIGKILL
            return
        kind = request[0]
        try:
            if error:
                raise LogError(error)
            if kind == "open":
                recorder = McapRecorder(path, flush_period=flush_period / 2)
            elif recorder is None:
                raise LogError(f"{path}: the recording was not opened")
            elif kind == "batch":
                for topic, data, log_time, publish_time in request[1]:
                    recorder.write(topic, data, log_time, publish_time)
                recorder.maybe_flush()
            elif kind == "topic":
                recorder.add_topic(*request[1:])
            elif kind == "meta":
                recorder.add_run_metadata(*request[1:])
            elif kind == "flush":
                recorder.flush()
            elif kind == "copy":
                recorder.copy_from(Path(request[1]), request[2])
            elif kind == "close":
                recorder.close()
        except OSError as err:  # answered to the next request the parent waits on, or kept until then
            error = f"{path}: the recording cannot be written ({err.strerror or err}: {err.filename or path})"
        except Exception as err:
            error = str(err) if isinstance(err, LogError) else f"{path}: {type(err).__name__}: {err}"
        if kind in ("open", "flush", "copy", "close"):
            conn.send((not error, error))
            if kind == "close":
                return
