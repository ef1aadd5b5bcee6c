"""How the nodes of a run find each other: the launch file's ``network:`` section, and ``--only``.

One of the ways ROS 2 Jazzy offers, chosen per run and turned into the variables
every node process gets (docs/design.md, "Across hosts"):

- ``localhost`` (default): one host; ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``.
- ``subnet``: multicast discovery on the local network (``SUBNET``).
- ``static``: no multicast; ``ROS_STATIC_PEERS`` lists the other hosts (with ``LOCALHOST``, so
  the nodes of one host still find each other).
- ``server``: a Fast DDS discovery server (``ROS_DISCOVERY_SERVER``; ``adrl discovery-server``
  starts one), the range left to it (``SYSTEM_DEFAULT``).

Between hosts the traffic goes over UDP by construction: every mode but ``localhost`` sets
``FASTDDS_BUILTIN_TRANSPORTS=UDPv4``, so Fast DDS never picks its shared-memory transport
(in containers that share a kernel it finds the peer, then no data arrives).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ..errors import ConfigError
from ..ranges import Range, check_range
from ..validation import STRICT

DISCOVERY_MODES = ("localhost", "subnet", "static", "server")
NODE_KINDS = "oracle, env or agent:ID"
HOST_PORT = re.compile(r"^(?P<host>[A-Za-z0-9][A-Za-z0-9.\-]*):(?P<port>\d{1,5})$")
PEER = re.compile(r"^[A-Za-z0-9][A-Za-z0-9.\-]*$")
PEER_TIMEOUTS = Range(1.0, 86400.0)
DISCOVERY_SERVER_PORT = 11811
"""Fast DDS's default discovery-server port."""


@dataclass(frozen=True)
class NetworkSpec:
    """The launch file's ``network:`` section."""

    __pydantic_config__ = STRICT

    discovery: str = "localhost"
    """localhost, subnet, static or server."""
    peers: tuple[str, ...] = ()
    """static: the other hosts' names or addresses."""
    server: str = ""
    """server: the discovery server as HOST:PORT."""
    start_timeout: float = 60.0
    """Seconds the environment waits for the whole team (it names who is missing)."""
    peer_timeout: float = 10.0
    """Seconds an agent may stay silent (or an agent may hear nothing from the environment) before the
    run stops cleanly, naming who fell silent and on which host; shorter silences are reported and survived."""

    def __post_init__(self) -> None:
        if self.discovery not in DISCOVERY_MODES:
            raise ConfigError(f"network.discovery={self.discovery!r} is not accepted; "
                              f"accepted are {', '.join(DISCOVERY_MODES)}")
        if self.discovery == "static":
            if not self.peers:
                raise ConfigError("network.discovery=static needs network.peers: [host or address, ...]")
            for peer in self.peers:
                if not PEER.match(peer):
                    raise ConfigError(f"network.peers entry {peer!r} is not a host name or an IPv4 address")
        elif self.peers:
            raise ConfigError(f"network.peers is only read with discovery: static, not {self.discovery}")
        if self.discovery == "server":
            match = HOST_PORT.match(self.server)
            if not match or not 1 <= int(match["port"]) <= 65535:
                raise ConfigError(f"network.server={self.server!r} is not HOST:PORT "
                                  f"(e.g. 10.0.0.1:{DISCOVERY_SERVER_PORT})")
        elif self.server:
            raise ConfigError(f"network.server is only read with discovery: server, not {self.discovery}")
        check_range("network.start_timeout", self.start_timeout, Range(0.1, 86400.0))
        check_range("network.peer_timeout", self.peer_timeout, PEER_TIMEOUTS)


def discovery_environment(network: NetworkSpec) -> dict[str, str]:
    """The variables a node process needs for the chosen discovery (they replace inherited ones)."""
    if network.discovery == "localhost":
        return {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    udp = {"FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}
    if network.discovery == "subnet":
        return {**udp, "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}
    if network.discovery == "static":
        return {**udp, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_STATIC_PEERS": ";".join(network.peers)}
    return {**udp, "ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT", "ROS_DISCOVERY_SERVER": network.server}


CLEARED_VARIABLES = ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS", "ROS_DISCOVERY_SERVER",
                     "FASTDDS_BUILTIN_TRANSPORTS", "ROS_LOCALHOST_ONLY")
"""Inherited discovery settings a run's own choice replaces."""


def node_names(only: list[str] | tuple[str, ...], agent_ids: tuple[str, ...]) -> set[str]:
    """``--only`` values (oracle, env, agent:ID) as the launcher's node names; ConfigError naming a bad one."""
    names: set[str] = set()
    for value in only:
        if value in ("oracle", "env"):
            names.add(value)
        elif value.startswith("agent:") and value[len("agent:"):] in agent_ids:
            names.add(f"agent {value[len('agent:'):]}")
        else:
            raise ConfigError(f"--only {value!r} is not a node of this run; accepted are {NODE_KINDS} "
                              f"with ID one of {list(agent_ids)}")
    return names
