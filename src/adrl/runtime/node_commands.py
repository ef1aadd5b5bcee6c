"""The processes of a run and what each is given: its command line, its params file (the node config
derived from the launch file), the environment variables of its ROS domain and discovery. The launcher
(adrl/runtime/launcher.py) starts and watches them; every host of a multi-host run makes the same ones."""

from __future__ import annotations

import dataclasses
import os
import sys
from pathlib import Path
from typing import Any

from ..json_files import dumps
from ..names import RECORDING_FILE
from .launch_config import LaunchConfig
from .network import CLEARED_VARIABLES, NetworkSpec, discovery_environment
from .node_process import BIN, NodeProcess, write_params
from .supervision import launch_hash

__all__ = ["host_nodes", "node_commands", "node_environment"]


def node_commands(config: LaunchConfig, out: Path, env_overrides: dict[str, Any] | None = None,
                  secret: Path | None = None, resume_from: int = 0, watched: bool = False) -> list[NodeProcess]:
    """The processes of a run: oracle, environment, then the agents in joint-action order; with ``secret``,
    the environment takes only answers tagged with keys derived from it, and the agents tag theirs. Every
    node but the oracle checkpoints into the run folder and goes on from ``resume_from`` episodes."""
    secret_file = str(secret.resolve()) if secret is not None else ""
    checkpoints = {"checkpoint_dir": str(out.resolve()), "checkpoint_every": config.checkpoint_every,
                   "checkpoint_hash": launch_hash(config), "resume_from": resume_from}
    params = out / "params"
    params.mkdir(parents=True, exist_ok=True)
    logs = out / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    world = config.world
    nodes = []
    nodes += [
        NodeProcess("oracle", [str(BIN / "oracle_node"), "--ros-args", "--params-file", str(write_params(
            params / "oracle.yaml", {"map": world.map, "episodes": config.episodes}))], logs / "oracle.log",
                    role="service"),
        NodeProcess("env", [str(BIN / "env_node"), "--ros-args", "--params-file", str(write_params(
            params / "env.yaml", {
                "task": world.task, "map": world.map, "agent_ids": list(config.agent_ids),
                "episodes": config.episodes, "max_decisions": world.max_decisions, "output_dir": str(out),
                "greedy_every": config.greedy_every,
                "resend_period": config.resend_period, "start_timeout": config.network.start_timeout,
                "peer_timeout": config.network.peer_timeout, "secret_file": secret_file, "engine": config.engine,
                "record": str(out / RECORDING_FILE) if config.record else "", "seed": config.seed,
                "run_config": dumps({"launch": config.to_dict()}, sort_keys=True),
                "step_timeout": config.step_timeout if watched else 0.0, **checkpoints,
                **(env_overrides or {}),
            }))], logs / "env.log", role="env"),
    ]
    for agent in config.agents:
        values = {"agent_id": agent.id, "learner": agent.learner, "seed": config.seed, "run": config.run,
                  "peer_timeout": config.network.peer_timeout, "secret_file": secret_file, "engine": config.engine,
                  **checkpoints, **dataclasses.asdict(config.agent_learner_config(agent))}
        nodes.append(NodeProcess(
            f"agent {agent.id}",
            [str(BIN / "agent_node"), "--ros-args", "-r", f"adrl_agent:__node:=adrl_agent_{agent.id}", "--params-file",
             str(write_params(params / f"agent_{agent.id}.yaml", values))],
            logs / f"agent_{agent.id}.log"))
    return nodes


def host_nodes(config: LaunchConfig, out: Path, chosen: set[str] | None, env_overrides: dict[str, Any] | None = None,
               secret: Path | None = None, resume_from: int = 0, watched: bool = False) -> list[NodeProcess]:
    """The processes this host starts: every node of the run, or those ``chosen`` (``--only``, as
    network.node_names gives them). The parameters are those of a full launch whatever is chosen, so hosts
    started from the same file cannot drift apart."""
    nodes = node_commands(config, out, env_overrides, secret, resume_from, watched)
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
