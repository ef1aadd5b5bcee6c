"""Simulated hosts on one machine: a Linux network namespace each, joined by a bridge.

Each host has its own network stack and one veth link to the bridge, with an address
from a private test range (10.213.N.0/24, N from this process's id and its pytest-xdist worker, so
two workers of one suite never share a subnet). Traffic between hosts crosses the bridge as UDP, and
taking a host's link down (``cut``) partitions it. Needs root and iproute2 (``ip netns``); without
them the tests skip, saying why (a failure with CI=true: tests/conftest.py); an ``ip`` command that
fails is an error.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from adrl.names import HOST_VARIABLE


def require_root_networking() -> None:
    if os.geteuid() != 0:
        pytest.skip("simulated hosts need root (ip netns, veth, bridge); CI runs as root")
    if shutil.which("ip") is None:
        pytest.skip("simulated hosts need iproute2's ip command")


def ip(*args: str) -> None:
    result = subprocess.run(["ip", *args], capture_output=True, text=True)
    if result.returncode != 0:
        raise RuntimeError(f"ip {' '.join(args)}: {result.stderr.strip()}")


@dataclass
class Host:
    name: str
    namespace: str
    address: str
    link: str
    """The bridge-side end of the host's veth pair (down = the host is cut off)."""


class SimulatedHosts:
    def __init__(self, names: list[str]) -> None:
        tag = os.getpid() % 10000
        self.bridge = f"adrlbr{tag}"
        worker = int(os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw")) % 2  # the suite's workers
        subnet = f"10.213.{os.getpid() % 100 * 2 + worker + 1}"  # never the same for two workers of one suite
        self.hosts = {name: Host(name, f"adrl{tag}-{name}", f"{subnet}.{i + 1}", f"ar{tag}h{i}")
                      for i, name in enumerate(names)}

    def __enter__(self) -> SimulatedHosts:
        require_root_networking()
        self.__exit__()
        try:
            ip("link", "add", self.bridge, "type", "bridge", "nf_call_iptables", "0", "mcast_snooping", "0")
            ip("link", "set", self.bridge, "up")
            for i, host in enumerate(self.hosts.values()):
                inside = f"ar{os.getpid() % 10000}n{i}"
                ip("netns", "add", host.namespace)
                ip("link", "add", host.link, "type", "veth", "peer", "name", inside)
                ip("link", "set", inside, "netns", host.namespace)
                ip("link", "set", host.link, "master", self.bridge)
                ip("link", "set", host.link, "up")
                ip("-n", host.namespace, "addr", "add", f"{host.address}/24", "dev", inside)
                ip("-n", host.namespace, "link", "set", inside, "up")
                ip("-n", host.namespace, "link", "set", "lo", "up")
                ip("-n", host.namespace, "route", "add", "default", "dev", inside)  # multicast has a way out
        except RuntimeError:
            self.__exit__()
            raise  # a machine that has root and ip but cannot build the hosts is broken: an error, not a skip
        return self

    def __exit__(self, *exc: object) -> None:
        for host in self.hosts.values():
            subprocess.run(["ip", "netns", "del", host.namespace], capture_output=True)
            subprocess.run(["ip", "link", "del", host.link], capture_output=True)
        subprocess.run(["ip", "link", "del", self.bridge], capture_output=True)

    def start(self, host: str, command: list[str], log: Path, env: dict[str, str] | None = None,
              **kwargs: Any) -> subprocess.Popen[str]:
        """A process on ``host`` (in its namespace, going by the host's name: ADRL_HOST), output to ``log``;
        ``env``: its environment (default this process's)."""
        handle = open(log, "w")  # noqa: SIM115 - held open beyond this block, closed by its owner
        env = {**(os.environ if env is None else env), HOST_VARIABLE: host}
        return subprocess.Popen(["ip", "netns", "exec", self.hosts[host].namespace, *command], stdout=handle,
                                stderr=subprocess.STDOUT, text=True, env=env, **kwargs)

    def cut(self, host: str) -> None:
        ip("link", "set", self.hosts[host].link, "down")

    def restore(self, host: str) -> None:
        ip("link", "set", self.hosts[host].link, "up")
