"""The recording written by a process of its own (adrl/logs/writer_process.py): the same file as the recorder
in this process, everything on disk when ``flush`` returns (a checkpoint's counts), the writer gone with a
SIGKILLed parent and what it flushed kept, and a failure said in one line."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from mcap.records import Message
from mcap.stream_reader import StreamReader

from adrl.errors import LogError
from adrl.logs.reader import read_info
from adrl.logs.recorder import McapRecorder
from adrl.logs.writer_process import BATCH_BYTES, WRITER_VARIABLE, RecordingProcess, open_recording

TOPICS = {"/adrl/state": "adrl_interfaces/msg/StepState", "/clock": "rosgraph_msgs/msg/Clock"}


def write_run(recorder: McapRecorder | RecordingProcess, messages: int) -> None:
    for topic, kind in TOPICS.items():
        recorder.add_topic(topic, kind)
    recorder.add_run_metadata({"episodes": 3}, 7)
    for i in range(messages):
        recorder.write("/adrl/state" if i % 3 else "/clock", f"message {i}".encode() * 40, 1_000 + i)


def messages_on_disk(path: Path) -> list[tuple[int, bytes]]:
    """Every message in the file's complete records (a file still being written, or cut, reads to its end)."""
    found = []
    with open(path, "rb") as handle:
        try:
            for record in StreamReader(handle, skip_magic=False).records:
                if isinstance(record, Message):
                    found.append((record.log_time, record.data))
        except Exception:  # the open chunk at the end of an unfinished file
            pass
    return found


def test_the_file_is_the_one_the_recorder_writes_in_this_process(tmp_path: Path):
    messages = 3 * BATCH_BYTES // 400  # several batches
    with McapRecorder(tmp_path / "here.mcap") as here:
        write_run(here, messages)
    there = RecordingProcess(tmp_path / "there.mcap")
    write_run(there, messages)
    assert there.close() == here.counts
    assert messages_on_disk(tmp_path / "there.mcap") == messages_on_disk(tmp_path / "here.mcap")
    mine, theirs = read_info(tmp_path / "here.mcap"), read_info(tmp_path / "there.mcap")
    assert (theirs.topics, theirs.run, theirs.seed, theirs.profile) == (mine.topics, mine.run, mine.seed, mine.profile)
    assert (tmp_path / "metadata.yaml").is_file()


def test_flush_returns_once_everything_written_is_on_disk(tmp_path: Path):
    """What a checkpoint relies on: its counts are in the file, whatever the batching held back."""
    recorder = RecordingProcess(tmp_path / "run.mcap", flush_period=60.0)
    write_run(recorder, 10)  # far below a batch and a flush period: all still in this process
    recorder.flush()
    assert len(messages_on_disk(tmp_path / "run.mcap")) == 10
    recorder.close()


KILLED = """
import os, sys, time
from adrl.logs.writer_process import RecordingProcess
recorder = RecordingProcess(sys.argv[1], flush_period=60.0)
recorder.add_topic("/clock", "rosgraph_msgs/msg/Clock")
for i in range(25):
    recorder.write("/clock", b"x" * 100, 1000 + i)
recorder.flush()
recorder.write("/clock", b"never flushed", 5000)
print(recorder._process.pid, flush=True)
time.sleep(600)
"""


def test_a_sigkilled_parent_takes_the_writer_with_it_and_keeps_what_was_flushed(tmp_path: Path):
    parent = subprocess.Popen([sys.executable, "-c", textwrap.dedent(KILLED), str(tmp_path / "run.mcap")],
                              stdout=subprocess.PIPE, text=True)
    writer = int(parent.stdout.readline())  # type: ignore[union-attr]
    os.kill(parent.pid, signal.SIGKILL)
    parent.wait(timeout=60)
    while True:  # the writer is killed with its parent (PR_SET_PDEATHSIG): wait for that, not for a time
        try:
            os.kill(writer, 0)
        except ProcessLookupError:
            break
        if Path(f"/proc/{writer}/stat").read_text().split()[2] == "Z":
            break
    assert len(messages_on_disk(tmp_path / "run.mcap")) == 25


def test_a_file_that_cannot_be_written_is_one_line(tmp_path: Path):
    (tmp_path / "taken").write_text("a file, not a folder")
    with pytest.raises(LogError) as caught:
        RecordingProcess(tmp_path / "taken" / "run.mcap")
    assert "taken" in str(caught.value) and "\n" not in str(caught.value)


def test_the_writer_is_chosen_by_its_variable_and_a_bad_value_is_one_line(tmp_path: Path, monkeypatch):
    monkeypatch.delenv(WRITER_VARIABLE, raising=False)
    default = open_recording(tmp_path / "default.mcap")
    assert isinstance(default, McapRecorder)
    default.close()
    monkeypatch.setenv(WRITER_VARIABLE, "process")
    process = open_recording(tmp_path / "process.mcap")
    assert isinstance(process, RecordingProcess)
    process.close()
    monkeypatch.setenv(WRITER_VARIABLE, "thread")
    with pytest.raises(LogError, match=r"ADRL_RECORDING_WRITER='thread' is not accepted; use 'process' or 'inline'"):
        open_recording(tmp_path / "bad.mcap")
