"""One node of a launched run as a process: started with its parameter file, its log kept, stopped cleanly.

Imports no ROS: to the launcher (adrl/runtime/launcher.py) a node is a process, its ROS parameters a YAML
file, its output a log file.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import yaml

from ..names import LAUNCHER_PID_VARIABLE, TEARDOWN_MARK
from .supervision import is_stopped

BIN = Path(sys.executable).parent
"""Where the nodes' console scripts are (the environment adrl runs in)."""
STOP_GRACE = 10.0
"""Seconds a node gets to stop after SIGINT before SIGKILL (the environment closes its files in them)."""


class _QuotedDumper(yaml.SafeDumper):
    """Quote every string: rcl's parameter parser reads a bare y/n/on/off as a bool."""


_QuotedDumper.add_representer(str, lambda d, v: d.represent_scalar("tag:yaml.org,2002:str", v, style='"'))


def write_params(path: Path, values: dict[str, Any]) -> Path:
    """A ROS 2 parameter file for every node of one process."""
    path.write_text(yaml.dump({"/**": {"ros__parameters": values}}, Dumper=_QuotedDumper, sort_keys=True))
    return path


NOTICE_PREFIXES = ("adrl_env: ", "adrl_agent: ")
"""Lines of a node's log the launcher shows as they come."""


@dataclass
class NodeProcess:
    name: str
    command: list[str]
    log_path: Path
    role: str = "agent"
    """env (its end is the run's end), agent, or service (oracle, recorder: must outlive the run)."""
    process: subprocess.Popen[bytes] | None = None
    _log: IO[bytes] | None = field(default=None, repr=False)
    _read_to: int = field(default=0, repr=False)
    _part_from: int = field(default=0, repr=False)
    """Where this process's part of the log starts (a log is kept across restarts)."""

    def start(self, env: dict[str, str], restart: str = "") -> None:
        """``restart``: the line that heads this process's part of a log kept across restarts."""
        self._log = open(self.log_path, "ab" if restart else "wb")  # noqa: SIM115 - held open beyond this block, closed by its owner
        if restart:
            self._log.write(f"--- {restart} ---\n".encode())
            self._log.flush()
            self._read_to = self.log_path.stat().st_size
        self._part_from = self._read_to
        env = {**env, LAUNCHER_PID_VARIABLE: str(os.getpid())}  # the node stops when this process is gone
        self.process = subprocess.Popen(self.command, stdout=self._log, stderr=subprocess.STDOUT, env=env,
                                        start_new_session=True)

    def poll(self) -> int | None:
        """The exit status (None: still running). A process ended by faulthandler's watchdog (status 1) after
        its work was done gives the status it said then (adrl/names.py, TEARDOWN_MARK): its outputs were
        closed, only tearing ROS down hung."""
        assert self.process is not None
        code = self.process.poll()
        return self._said_status() if code == 1 else code

    def _said_status(self) -> int:
        try:
            with open(self.log_path, "rb") as log:
                log.seek(self._part_from)
                lines = log.read().decode(errors="replace").splitlines()
        except OSError:
            return 1
        said = [line[len(TEARDOWN_MARK):] for line in lines if line.startswith(TEARDOWN_MARK)]
        return int(said[-1]) if said and said[-1].isdigit() else 1

    def notices(self) -> list[str]:
        """New lines the node printed for the person running it (``adrl_env: ...``, ``adrl_agent: ...``:
        a silent agent, a Foxglove address, an error), since the last call."""
        try:
            with open(self.log_path, "rb") as log:
                log.seek(self._read_to)
                chunk = log.read()
        except OSError:
            return []
        complete = chunk[: chunk.rfind(b"\n") + 1]
        self._read_to += len(complete)
        return [line for line in complete.decode(errors="replace").splitlines() if line.startswith(NOTICE_PREFIXES)]

    def tail(self, lines: int = 12) -> str:
        try:
            text = self.log_path.read_text(errors="replace").splitlines()
        except OSError:
            return "(no log)"
        text = [line for line in text if not line.startswith(TEARDOWN_MARK)]
        return "\n".join("    " + line for line in text[-lines:]) or "    (empty log)"

    def stop(self) -> None:
        """SIGINT, then SIGKILL after a grace period (at once for a process stopped by a signal)."""
        if self.process is None or self.process.poll() is not None:
            self._close()
            return
        if not is_stopped(self.process.pid):  # a stopped process would take SIGINT only once continued
            self.process.send_signal(signal.SIGINT)
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.process.wait(STOP_GRACE)
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        self._close()

    def _close(self) -> None:
        if self._log is not None:
            self._log.close()
            self._log = None
