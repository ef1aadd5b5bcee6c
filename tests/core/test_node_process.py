"""What the launcher reads as a node's exit status (adrl/runtime/node_process.py), with plain processes."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from adrl.names import TEARDOWN_MARK
from adrl.runtime.node_process import NodeProcess


def ended(tmp_path: Path, script: str, restart: str = "") -> NodeProcess:
    node = NodeProcess("probe", [sys.executable, "-c", script], tmp_path / "probe.log")
    node.start({}, restart)
    assert node.process is not None
    node.process.wait(60)
    return node


@pytest.mark.parametrize("said, exit_code, taken", [
    (0, 1, 0),    # the watchdog ended a hung teardown (status 1): the work's status is taken
    (3, 1, 3),
    (1, 1, 1),    # the work itself failed
    (0, 2, 2),    # any other status is the process's own
    (None, 1, 1),  # nothing said: a crash before the work was done
])
def test_a_node_ended_by_the_teardown_watchdog_gives_the_status_it_said(tmp_path: Path, said, exit_code, taken):
    mark = f"print({TEARDOWN_MARK + str(said)!r}, flush=True); " if said is not None else ""
    node = ended(tmp_path, f"import os; print('work', flush=True); {mark}os._exit({exit_code})")
    assert node.poll() == taken
    assert TEARDOWN_MARK not in node.tail() and "work" in node.tail()


def test_only_this_process_part_of_a_kept_log_counts(tmp_path: Path):
    """A log is kept across restarts: what the process before a restart said is not this one's status."""
    first = ended(tmp_path, f"print({TEARDOWN_MARK + '0'!r}, flush=True)")
    first.stop()
    second = ended(tmp_path, "import os; os._exit(1)", restart="restart 1")
    assert second.poll() == 1


def test_the_last_status_said_counts(tmp_path: Path):
    """The environment says its status before waiting for acknowledgements and again before tearing down."""
    node = ended(tmp_path, f"import os; print({TEARDOWN_MARK + '75'!r}); print({TEARDOWN_MARK + '0'!r}, "
                           "flush=True); os._exit(1)")
    assert node.poll() == 0


def test_a_log_with_bytes_that_are_not_text_still_gives_the_status(tmp_path: Path):
    """A node's log holds whatever it printed (a crash dump, a library's binary noise)."""
    node = ended(tmp_path, f"import os, sys; sys.stdout.buffer.write(b'\\xff\\xfe\\n'); print({TEARDOWN_MARK + '0'!r}, "
                           "flush=True); os._exit(1)")
    assert node.poll() == 0


def test_without_its_log_a_node_ended_with_1_is_taken_as_failed(tmp_path: Path):
    node = ended(tmp_path, f"import os; print({TEARDOWN_MARK + '0'!r}, flush=True); os._exit(1)")
    node.log_path.unlink()
    assert node.poll() == 1
