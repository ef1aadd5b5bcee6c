"""The processes of a run and what each is given: its command line, its params file (the node config
derived from the launch file), the environment variables of its ROS domain and discovery. The launcher
(adrl/runtime/launcher.py) starts and watches them; every host of a multi-host run makes the same ones.

Each node's config is derived from the launch file by one function (``oracle_config``, ``env_config``,
``agent_config``, ``recorder_config``): a field means the same as the launch-file key of the same name (at the
top, in ``world:`` or in ``network:``) and is taken from it; the others are given by name. A node started by
hand runs the same function on the default launch file with no run folder (``node_defaults``)."""

from __future__ import annotations

import dataclasses
import functools
import os
import sys
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from ..auth import ENV, ORACLE, agent_party
from ..json_files import dumps
from ..names import RECORDING_FILE
from .launch_config import AgentSpec, LaunchConfig
from .network import CLEARED_VARIABLES, NetworkSpec, discovery_environment
from .node_configs import AgentNodeConfig, EnvNodeConfig, OracleNodeConfig, RecorderNodeConfig
from .node_process import BIN, NodeProcess, write_params
from .supervision import launch_hash

__all__ = ["RunFolder", "agent_config", "env_config", "host_nodes", "launch_key", "launch_params", "node_commands",
           "node_defaults", "node_environment", "oracle_config", "recorder_config"]

T = TypeVar("T")


@dataclass(frozen=True)
class RunFolder:
    """What the launcher adds to the launch file for its nodes: the run folder they write to, each party's key
    file (adrl/auth/keys.py: a node is handed its own alone), the checkpoint they go on from (and whether one of
    another version of adrl is accepted), and whether it watches them for silence."""

    out: Path
    keys: Mapping[str, Path] = dataclasses.field(default_factory=dict)
    resume_from: int = 0
    watched: bool = False
    allow_other_version: bool = False


def launch_key(config: LaunchConfig, name: str, kind: str) -> tuple[Any, ...]:
    """The launch file's key ``name`` of type ``kind`` as (value,): LaunchConfig's, else its world's, its
    network's or its loggers'; () if none has it (a launch file's ``record: true`` is not an env's ``record: PATH``)."""
    for source in (config, config.world, config.network, config.loggers):
        for f in dataclasses.fields(source):
            if f.name == name and f.type == kind:
                return (getattr(source, name),)
    return ()


def _from_launch(cls: type[T], config: LaunchConfig, given: dict[str, Any]) -> T:
    """``cls`` with ``given`` and, for every other field without a default of its own, the launch file's key
    of that name and type (TypeError names a field that has neither)."""
    values = dict(given)
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        found = () if f.name in values or f.default is not dataclasses.MISSING else launch_key(config, f.name, str(f.type))
        if found:
            values[f.name] = found[0]
    return cls(**values)


def _key_file(folder: RunFolder | None, party: str) -> dict[str, str]:
    key = folder.keys.get(party) if folder is not None else None
    return {"key_file": str(key.resolve()) if key is not None else ""}


def _run_files(config: LaunchConfig, folder: RunFolder | None, party: str) -> dict[str, Any]:
    """The run folder's part of a checkpointing node's config: its key file, where to checkpoint, from when.
    A node without a key file (started by hand, or a launch without keys) does not checkpoint: a checkpoint
    carries a MAC with the node's own key."""
    key = _key_file(folder, party)
    if folder is None or not key["key_file"]:
        return {**key, "checkpoint_dir": "", "checkpoint_hash": "", "resume_from": 0, "allow_other_version": False}
    return {**key, "checkpoint_dir": str(folder.out.resolve()), "checkpoint_hash": launch_hash(config),
            "resume_from": folder.resume_from, "allow_other_version": folder.allow_other_version}


def _run_record(config: LaunchConfig) -> str:
    return dumps({"launch": config.to_dict()}, sort_keys=True)


def _plane_params(config: LaunchConfig) -> dict[str, Any]:
    """The world's plane keys as the nodes' parameters (PlaneParams): no None in a ROS parameter."""
    world = config.world
    return {"start_xy": tuple(world.start_xy or ()), "goal_xy": tuple(world.goal_xy or ()),
            "goal_radius": float(world.goal_radius), "robot_radius": float(world.robot_radius),
            "headings": world.headings, "step_length": float(world.step_length or 0.0)}


def oracle_config(config: LaunchConfig, folder: RunFolder | None = None) -> OracleNodeConfig:
    """The oracle's config: the world's map (and plane) and its key file; it leaves after the run's episodes."""
    return _from_launch(OracleNodeConfig, config, {**_key_file(folder, ORACLE), **_plane_params(config)})


def env_config(config: LaunchConfig, folder: RunFolder | None, overrides: dict[str, Any] | None = None
               ) -> EnvNodeConfig:
    """The environment's config; ``overrides`` set its own settings (extra_subscribers, foxglove). Watched, it
    ends a run whose agent leaves a state unanswered for step_timeout; otherwise nothing would restart it."""
    given: dict[str, Any] = {"agent_ids": config.agent_ids, **_run_files(config, folder, ENV), **_plane_params(config),
                             "action_scope": config.learner.action_scope, **(overrides or {})}
    if folder is None:
        given.update(output_dir="", record="", run_config="{}", step_timeout=0.0)
    else:
        given.update(output_dir=str(folder.out), record=str(folder.out / RECORDING_FILE) if config.record else "",
                     run_config=_run_record(config), step_timeout=config.step_timeout if folder.watched else 0.0)
    return _from_launch(EnvNodeConfig, config, given)


def agent_config(config: LaunchConfig, agent: AgentSpec, folder: RunFolder | None) -> AgentNodeConfig:
    """One agent's config (its learner's parameters are ``config.agent_learner_config(agent)``)."""
    return _from_launch(AgentNodeConfig, config,
                        {"agent_id": agent.id, "learner": agent.learner,
                         **_run_files(config, folder, agent_party(agent.id))})


def recorder_config(config: LaunchConfig, folder: RunFolder | None) -> RecorderNodeConfig:
    """A standalone recorder's config for the run (launches leave recording to the environment)."""
    if folder is None:
        return _from_launch(RecorderNodeConfig, config, {})
    return _from_launch(RecorderNodeConfig, config,
                        {"output": str(folder.out / RECORDING_FILE), "run_config": _run_record(config)})


HAND_STARTED: dict[type, Any] = {
    OracleNodeConfig: lambda: oracle_config(LaunchConfig()),
    EnvNodeConfig: lambda: env_config(LaunchConfig(), None),
    AgentNodeConfig: lambda: agent_config(LaunchConfig(), LaunchConfig().agents[0], None),
    RecorderNodeConfig: lambda: recorder_config(LaunchConfig(), None),
}
"""How each node derived from a launch file is configured when started by hand: from the default launch file
(its first agent), with no run folder."""


@functools.cache
def node_defaults(cls: type[T]) -> T:
    """The values a node declares its parameters with: those of the default launch file for a node derived from
    launch files (HAND_STARTED), the dataclass's own defaults for any other (LearnerConfig, ReplayNodeConfig)."""
    derive = HAND_STARTED.get(cls)
    return derive() if derive is not None else cls()  # type: ignore[no-any-return]


def launch_params(node_config: Any, stated: Iterable[str] = ()) -> dict[str, Any]:
    """A node config as its params file states it: every field the launch file decides, and those of the node's
    own settings that are ``stated`` (overridden) or differ from their defaults (the node declares the rest
    with those)."""
    values = {}
    stated = set(stated)
    for f in dataclasses.fields(node_config):
        value = getattr(node_config, f.name)
        if f.default is dataclasses.MISSING or f.name in stated or value != f.default:
            values[f.name] = list(value) if isinstance(value, tuple) else value
    return values


def node_commands(config: LaunchConfig, out: Path, env_overrides: dict[str, Any] | None = None,
                  keys: Mapping[str, Path] | None = None, resume_from: int = 0, watched: bool = False,
                  allow_other_version: bool = False) -> list[NodeProcess]:
    """The processes of a run: oracle, environment, then the agents in joint-action order; each is handed its
    own party's file of ``keys`` (party -> key file) and nothing else. Every node but the oracle checkpoints
    into the run folder and goes on from ``resume_from`` episodes (from a checkpoint of another version of
    adrl with ``allow_other_version``)."""
    folder = RunFolder(out, dict(keys or {}), resume_from, watched, allow_other_version)
    params = out / "params"
    params.mkdir(parents=True, exist_ok=True)
    logs = out / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    nodes = [
        NodeProcess("oracle", [str(BIN / "oracle_node"), "--ros-args", "--params-file", str(write_params(
            params / "oracle.yaml", launch_params(oracle_config(config, folder))))], logs / "oracle.log",
                    role="service"),
        NodeProcess("env", [str(BIN / "env_node"), "--ros-args", "--params-file", str(write_params(
            params / "env.yaml", launch_params(env_config(config, folder, env_overrides), env_overrides or ())))], logs / "env.log",
                    role="env"),
    ]
    for agent in config.agents:
        values = {**launch_params(agent_config(config, agent, folder)),
                  **dataclasses.asdict(config.agent_learner_config(agent))}
        nodes.append(NodeProcess(
            f"agent {agent.id}",
            [str(BIN / "agent_node"), "--ros-args", "-r", f"adrl_agent:__node:=adrl_agent_{agent.id}", "--params-file",
             str(write_params(params / f"agent_{agent.id}.yaml", values))],
            logs / f"agent_{agent.id}.log"))
    return nodes


def host_nodes(config: LaunchConfig, out: Path, chosen: set[str] | None, env_overrides: dict[str, Any] | None = None,
               keys: Mapping[str, Path] | None = None, resume_from: int = 0, watched: bool = False,
               allow_other_version: bool = False) -> list[NodeProcess]:
    """The processes this host starts: every node of the run, or those ``chosen`` (``--only``, as
    network.node_names gives them). The parameters are those of a full launch whatever is chosen, so hosts
    started from the same file cannot drift apart."""
    nodes = node_commands(config, out, env_overrides, keys, resume_from, watched, allow_other_version)
    return nodes if chosen is None else [n for n in nodes if n.name in chosen]


def node_environment(domain: int, extra_paths: list[Path],
                     network: NetworkSpec = NetworkSpec()) -> dict[str, str]:  # noqa: B008 - frozen, never changed
    """The node processes' variables: the domain, the run's discovery (it replaces inherited settings),
    the import path for plugins."""
    env = {k: v for k, v in os.environ.items() if k not in CLEARED_VARIABLES}
    env["ROS_DOMAIN_ID"] = str(domain)
    env.update(discovery_environment(network))
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    env["PYTHONUNBUFFERED"] = "1"
    paths = [str(p) for p in extra_paths] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(paths))
    return env
