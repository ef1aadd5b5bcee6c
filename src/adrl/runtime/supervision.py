"""Supervision of a launched run: a node that dies or hangs is noticed, and the run goes on from its last
checkpoint with every node restarted (docs/design.md, "Faults and restarts").

Why every node: the checkpoints are taken at the same boundaries by all of them
(adrl/runtime/run_checkpoints.py), so putting each back to the newest boundary they all reached gives a
state the run really had, whoever failed; a lone restarted agent would have to be replayed into the others'
present instead. The random streams are part of the checkpoints, so the run's final episodes.csv is the
undisturbed run's whenever and however often a fault came.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from ..auth.keys import ENV, agent_party, read_keys
from ..checkpoint_files import config_hash
from ..errors import AdrlError
from ..names import SILENT_FILE
from .launch_config import LaunchConfig
from .run_checkpoints import ENV_NODE, agent_node


class NodeHung(AdrlError):
    """A node stopped answering: stopped by a signal, or silent beyond step_timeout."""

    def __init__(self, name: str, how: str) -> None:
        super().__init__(f"node {name!r} {how}")
        self.node = name


REFUSED_EXIT_CODE = 2
"""A node's exit status when it refused its configuration (adrl_ros.startup): a restart would refuse it again."""
ENV_STOPPED_EXIT_CODE = 1
"""The environment's exit status when it ended the run for a reason it named (an agent disagreeing about its
action set, a team that did not assemble, a silence beyond peer_timeout): not a fault to restart."""


def restartable(code: int | None, role: str) -> bool:
    """Whether a node's death is a fault the run goes on after: a signal or a crash, not a refusal."""
    if code is None or code < 0:
        return True
    return code != REFUSED_EXIT_CODE and not (role == "env" and code == ENV_STOPPED_EXIT_CODE)


def launch_hash(config: LaunchConfig) -> str:
    """The hash the run's checkpoints carry: of everything that decides its numbers (the launch file as run)."""
    data = config.to_dict()
    data.pop("output", None)  # the folder a run is written to changes no number
    data.pop("low_latency", None)  # nor how fast the CPUs wake (and runs from before it existed keep their hash)
    data.pop("loggers", None)  # nor where else it is written (the same)
    return config_hash(json.dumps(data, sort_keys=True))


def checkpoint_keys(config: LaunchConfig, key_files: Mapping[str, Path]) -> dict[str, bytes]:
    """The nodes that keep state between boundaries, each with the key of its checkpoints' MAC (its party's own,
    from ``key_files``, party -> file): the environment and every agent (the oracle keeps none)."""
    parties = {ENV_NODE: ENV, **{agent_node(a): agent_party(a) for a in config.agent_ids}}
    return {node: read_keys(key_files[party], party).own for node, party in parties.items()}


def is_stopped(pid: int) -> bool:
    """True while the process is stopped by a signal (SIGSTOP, SIGTSTP): state T in /proc/PID/stat (Linux)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rfind(")") + 2:].startswith(("T", "t"))


def silent_agent(out: Path) -> NodeHung:
    """The environment's account of the agent it ended the run for (it exited with SILENT_EXIT_CODE)."""
    try:
        said = json.loads((out / SILENT_FILE).read_text())
        (out / SILENT_FILE).unlink()
        return NodeHung(f"agent {said['agent']}", f"on {said['host']} left a state unanswered for {said['silent']} s "
                                                   f"(step_timeout)")
    except (OSError, ValueError, KeyError):
        return NodeHung("env", "ended the run for a silent agent without saying which")


@dataclass(frozen=True)
class Restart:
    """One restart, as the launcher reports it."""

    number: int
    fault: str
    at: str
    """Wall-clock time of the fault (HH:MM:SS)."""
    done: int
    """Episodes finished when the fault came."""
    boundary: int
    """Episodes the checkpoint holds: the run goes on after them."""

    def __str__(self) -> str:
        rerun = self.done - self.boundary
        where = f"the checkpoint after {self.boundary} episodes" if self.boundary else "the start (no checkpoint yet)"
        return (f"restart {self.number}: {self.fault} at {self.at} after {self.done} episodes; every node goes on "
                f"from {where}, {rerun} episode{'s' if rerun != 1 else ''} to run again")
