"""Rays of a test's or benchmark's own: a private Ray root (RAY_TMPDIR) whose processes can be found and
checked gone, and a Ray cluster across simulated hosts (tests/ros/hosts.py), a node per host, started and
stopped here, its dashboard off."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

from tests.ros.hosts import SimulatedHosts

BIN = Path(sys.executable).parent
RAY_PORT = 6379
T = TypeVar("T")


def new_ray_root() -> Path:
    """A fresh Ray root (short: Ray's socket paths must fit 107 bytes)."""
    root = Path(f"/tmp/adrl-ray-{os.getpid()}-{time.monotonic_ns() % 10**6}")
    root.mkdir()
    return root


def ray_env(root: Path) -> dict[str, str]:
    """The environment of every process of a Ray under ``root``: how processes_under finds them."""
    return {**os.environ, "RAY_TMPDIR": str(root), "RAY_USAGE_STATS_ENABLED": "0"}


def processes_under(root: Path) -> dict[int, str]:
    """pid -> command line of every live process whose environment names this Ray root."""
    token = f"RAY_TMPDIR={root}".encode()
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            if token in (entry / "environ").read_bytes().split(b"\0") and not _zombie(entry):
                found[int(entry.name)] = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
    return found


def _zombie(entry: Path) -> bool:
    return (entry / "stat").read_text().rsplit(")", 1)[1].split()[0] == "Z"


def wait_until_gone(root: Path, seconds: float) -> dict[int, str]:
    """The Ray root's processes still alive after waiting up to ``seconds`` for them to end."""
    deadline = time.monotonic() + seconds
    while (alive := processes_under(root)) and time.monotonic() < deadline:
        time.sleep(0.2)
    return alive


def with_signal(pid: int, sig: int) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.kill(pid, sig)


def wait_for(what: str, condition: Callable[[], T], seconds: float = 120) -> T:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        found = condition()
        if found:
            return found
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


@contextlib.contextmanager
def ray_cluster(hosts: SimulatedHosts, nodes: list[str], root: Path, logs: Path,
                cpus: int = 1) -> Iterator[str]:
    """A Ray head on ``nodes[0]`` and a worker node on each other host, ``cpus`` CPUs each; yields the head's
    address once Ray's node table lists every node; stops them all (workers first) on leaving."""
    env = ray_env(root)
    head = hosts.hosts[nodes[0]].address
    ray_start = [str(BIN / "ray"), "start", "--block", f"--num-cpus={cpus}", "--disable-usage-stats"]
    started: list[subprocess.Popen[str]] = []
    try:
        for i, name in enumerate(nodes):  # a worker joins a head that is up
            flags = (["--head", f"--port={RAY_PORT}", "--include-dashboard=false"] if i == 0
                     else [f"--address={head}:{RAY_PORT}"])
            log = logs / f"ray-{name}.log"
            started.append(hosts.start(name, [*ray_start, *flags, f"--node-ip-address={hosts.hosts[name].address}"],
                                       log, env=env, start_new_session=True))
            wait_for(f"Ray on {name}", lambda log=log: "Ray runtime started" in log.read_text())
        probe = "import ray, sys; ray.init(address=sys.argv[1], logging_level='ERROR'); print(len(ray.nodes()))"
        wait_for("every node in Ray's node table", lambda: run_on(
            hosts, nodes[0], [str(BIN / "python"), "-c", probe, f"{head}:{RAY_PORT}"], root).stdout.strip()
            == str(len(nodes)))
        yield f"{head}:{RAY_PORT}"
    finally:
        for process in reversed(started):  # workers leave first: a head gone first makes them wait for it
            with_signal(process.pid, signal.SIGTERM)  # `ray start --block` drains its node, then stops it
            process.wait(timeout=60)


def run_on(hosts: SimulatedHosts, host: str, command: list[str], root: Path, **kwargs: Any
           ) -> subprocess.CompletedProcess[str]:
    """A command on a simulated host, to its end, in the Ray root's environment."""
    return subprocess.run(["ip", "netns", "exec", hosts.hosts[host].namespace, *command], env=ray_env(root),
                          capture_output=True, text=True, **kwargs)
