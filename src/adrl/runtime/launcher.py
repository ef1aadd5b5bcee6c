"""``adrl launch``: the oracle, the environment and every agent as separate processes.

ROS ``launch`` is not installable here, so this is the project's own: it writes
one ROS parameter file per node into the output folder, starts the nodes on a
private ROS domain with the launch file's discovery (localhost-only unless its
``network:`` says otherwise; all of them, or those ``--only`` names), the
environment recording the run when asked, shows a live progress line,
and stops everything cleanly when the environment finishes, on Ctrl-C, or when
any node dies (naming it, with the tail of its log). It imports no ROS: the
nodes are processes to it.
"""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..auth import existing_keys, make_keys, read_keys
from ..errors import AdrlError, ConfigError, RunStopped
from ..json_files import write_json
from ..names import (
    EPISODES_FILE,
    KEYS_FOLDER,
    LAUNCH_DIR_FILE,
    LAUNCH_FILE_COPY,
    PUBLISHED_COUNTS_FILE,
    RECORDING_FILE,
    SILENT_EXIT_CODE,
    STOPPED_EXIT_CODE,
    SUMMARY_FILE,
)
from .domain_locks import acquire_domain
from .launch_config import LaunchConfig
from .low_latency import cpu_latency_request
from .network import node_names
from .node_commands import host_nodes, node_environment
from .node_process import NodeProcess
from .preflight import check_run
from .run_checkpoints import FOLDER as CHECKPOINTS, common_boundary
from .supervision import NodeHung, Restart, checkpoint_keys, is_stopped, launch_hash, restartable, silent_agent

CHECKPOINT_GRACE = 15.0
"""Seconds the environment gets, after the launcher's SIGTERM, to reach an episode end and checkpoint there."""


def _host_keys(config: LaunchConfig, out: Path, only: tuple[str, ...], given: tuple[Path, ...]) -> dict[str, Path]:
    """Each party's key file this host hands its nodes: a full launch's own (made in the run folder the first
    time, kept for --resume), or, with --only, the files given, one for each party started here and no
    other's; ConfigError or AuthError in one line otherwise."""
    if not only:
        if given:
            raise ConfigError("--key is for --only: a full launch makes every party's key in the run folder")
        folder = out / KEYS_FOLDER
        return existing_keys(folder, config.agent_ids) or make_keys(folder, config.agent_ids)
    files = {}
    for path in given:
        party = read_keys(path).party  # refused here, in one line, rather than by the node
        if party not in only:
            raise ConfigError(f"--key {path} is {party}'s, and this host starts only {', '.join(only)}: "
                              f"hand each host the key files of its own parties")
        files[party] = path
    missing = [party for party in only if party not in files]
    if missing:
        raise ConfigError(f"--only {' '.join(only)} needs the key file of {', '.join(missing)} (--key FILE): make "
                          f"them once with `adrl keys DIR --agents {' '.join(config.agent_ids)}` and copy each "
                          f"host its own")
    return files


class NodeDied(AdrlError):
    """A node process exited before the run was complete."""

    def __init__(self, name: str, code: int | None, tail: str, role: str = "agent") -> None:
        super().__init__(f"node {name!r} died (exit code {code}) before the run finished; last log lines:\n{tail}")
        self.node = name
        self.code = code
        self.restartable = restartable(code, role)


def episodes_done(out: Path) -> int:
    try:
        with open(out / EPISODES_FILE, "rb") as table:
            return max(0, sum(1 for _ in table) - 1)
    except OSError:
        return 0


@dataclass
class LaunchResult:
    out: Path
    domain: int
    wall_time: float
    recording: Path | None = None
    lost: dict[str, int] = field(default_factory=dict)
    """Per topic, messages the environment published that the recording lacks (empty: none)."""
    restarts: list[Restart] = field(default_factory=list)
    """The faults the run went on after, in order."""


def compare_counts(out: Path) -> dict[str, int]:
    """Per topic, messages the environment made (published.json's "made") that the recording, read back
    message by message, lacks (negative: holds too many)."""
    from ..errors import LogError
    from ..logs.reader import count_messages

    try:
        made = json.loads((out / PUBLISHED_COUNTS_FILE).read_text())["made"]
        recorded = count_messages(out / RECORDING_FILE)
    except (OSError, ValueError, KeyError, LogError) as err:
        raise AdrlError(f"cannot compare published and recorded counts in {out}: {err}") from err
    return {topic: n - recorded.get(topic, 0) for topic, n in made.items() if n != recorded.get(topic, 0)}


def kept_outputs(out: Path, record: bool) -> str:
    """What a stopped or failed run left in its folder, in one line."""
    from ..errors import LogError
    from ..logs.reader import read_info

    kept = [f"{EPISODES_FILE} ({episodes_done(out)} episodes)"]
    if (out / SUMMARY_FILE).exists():
        kept.append(SUMMARY_FILE)
    if record:
        try:
            info = read_info(out / RECORDING_FILE)
            kept.append(f"{RECORDING_FILE} (closed, {info.message_count} messages)")
        except LogError as err:
            kept.append(f"{RECORDING_FILE} NOT closed ({err}; `adrl repair` keeps its complete chunks)")
    return ", ".join(kept)


class _StopSignals:
    """SIGINT and SIGTERM to the launcher stop the run like Ctrl-C (also when SIGINT was inherited ignored)."""

    def __init__(self) -> None:
        self.received: str | None = None
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> _StopSignals:
        if threading.current_thread() is threading.main_thread():
            for signum in (signal.SIGINT, signal.SIGTERM):
                self._previous[signum] = signal.signal(signum, self._on_signal)
        return self

    def _on_signal(self, signum: int, frame: Any) -> None:
        self.received = signal.Signals(signum).name

    def __exit__(self, *exc: object) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)


def launch(
    config: LaunchConfig, out: Path, *, config_dir: Path | None = None,
    progress: Callable[[int, int, float], None] | None = None,
    extra_nodes: Callable[[Path], list[NodeProcess]] | None = None,
    env_overrides: dict[str, Any] | None = None,
    only: tuple[str, ...] = (),
    keys: tuple[Path, ...] = (),
    resume: bool = False,
    allow_other_version: bool = False,
    authenticate: bool = True,
) -> LaunchResult:
    """Run the distributed system to the end.

    With ``restart: on-failure`` (the default) a node that dies or hangs is noticed and every node goes on
    from the run's last checkpoint (adrl/runtime/supervision.py), up to ``max_restarts`` times; with
    ``resume`` the run starts from its folder's last checkpoint (after the launcher itself was killed), and
    with ``allow_other_version`` from one another version of adrl wrote (otherwise refused: nothing starts).
    Otherwise raises RunStopped when a signal stopped it, NodeDied or NodeHung naming the node; either way
    every node is stopped (the environment first, so it closes the recording while the others still run)
    and the message says what was kept. A configuration that cannot run is refused first, before any
    process starts (preflight). ``only`` (oracle, env, agent:ID) starts just those nodes, with the
    parameters a full launch gives them: each host of a multi-host run starts its part from the same file,
    with ``keys``, the key files of the parties it starts (`adrl keys`); a full launch makes every party's
    in the run folder and hands each node its own (adrl/auth/keys.py). The launcher supervises only full
    launches. ``authenticate=False`` (for benchmarks/bench_distributed.py, which measures what authentication
    costs) makes no key files: nothing is tagged or checked, and without keys nothing checkpoints or restarts.
    """
    check_run(config, out)
    chosen = node_names(only, config.agent_ids) if only else None
    if chosen is not None and config.domain_id is None:
        raise ConfigError("--only needs domain_id in the launch file: every host must join the same ROS domain")
    if chosen is not None and resume:
        raise ConfigError("--resume goes on with a whole launch (every node on this host); --only cannot resume")
    out.mkdir(parents=True, exist_ok=True)
    if not authenticate and (only or keys or resume):
        raise ConfigError("a launch without keys (authenticate=False) is a whole launch, never resumed")
    party_keys = _host_keys(config, out, only, keys) if authenticate else {}
    write_json(out / LAUNCH_FILE_COPY, config.to_dict(), sort_keys=True)
    if config_dir is not None:
        (out / LAUNCH_DIR_FILE).write_text(f"{config_dir.resolve()}\n")
    resume_from = _boundary(config, out, party_keys, allow_other_version, "the run goes on") if resume else 0
    domain, lock = acquire_domain(config.domain_id)
    watched = chosen is None  # a full launch watches for hung nodes; with restart: on-failure it restarts them
    supervised = watched and config.restart == "on-failure" and authenticate
    env = node_environment(domain, [p for p in (config_dir, Path.cwd()) if p is not None], config.network)
    started = time.monotonic()
    failure: AdrlError | None = None
    restarts: list[Restart] = []
    nodes: list[NodeProcess] = []
    with _StopSignals() as signals, cpu_latency_request(config.low_latency) as latency:
        if latency is not None:
            print(f"adrl: {latency}", flush=True)
        try:
            while True:
                nodes = host_nodes(config, out, chosen, env_overrides, party_keys, resume_from, watched,
                                   allow_other_version)
                if extra_nodes is not None:
                    nodes = extra_nodes(out) + nodes
                heading = str(restarts[-1]) if restarts else f"resumed after {resume_from} episodes" if resume else ""
                try:
                    for node in nodes:
                        node.start(env, heading)
                    failure = _watch(nodes, signals, out, config.episodes, started, progress,
                                     config.step_timeout if watched else 0.0)
                    done, at = episodes_done(out), time.strftime("%H:%M:%S")  # when the fault was noticed
                    if signals.received == "SIGTERM" and config.checkpoint_every and failure is not None:
                        failure.args = (f"{failure.args[0]}; {_checkpoint_before_stop(nodes, out)}",)
                finally:
                    _stop_all(nodes)
                faulty = isinstance(failure, NodeHung) or (isinstance(failure, NodeDied) and failure.restartable)
                if not (supervised and faulty and len(restarts) < config.max_restarts):
                    break
                resume_from = _boundary(config, out, party_keys, allow_other_version, "")
                assert failure is not None  # faulty
                restarts.append(Restart(len(restarts) + 1, _fault(failure), at, done, resume_from))
                print(f"\nadrl: {restarts[-1]}", flush=True)
                failure = None
        except KeyboardInterrupt:  # a SIGINT that arrived before the handlers were in place
            failure = RunStopped("run stopped: interrupted")
        finally:
            if lock is not None:
                lock.close()
    if failure is not None:
        if restarts and isinstance(failure, (NodeDied, NodeHung)):
            failure.args = (f"{failure.args[0]}\n(after {len(restarts)} restart(s): max_restarts is "
                            f"{config.max_restarts})",)
        has_env = any(n.role == "env" for n in nodes)
        failure.args = (f"{failure.args[0]}\nkept: " + (kept_outputs(out, config.record) if has_env
                                                          else f"the node logs in {out / 'logs'}"),)
        raise failure
    if any(n.role == "env" for n in nodes):
        shutil.rmtree(out / CHECKPOINTS, ignore_errors=True)  # the run is complete: nothing to go on from
    result = LaunchResult(out, domain, time.monotonic() - started, restarts=restarts)
    if config.record and any(n.role == "env" for n in nodes):
        result.recording = out / RECORDING_FILE
        result.lost = compare_counts(out)
    return result


def _checkpoint_before_stop(nodes: list[NodeProcess], out: Path) -> str:
    """SIGTERM: every node checkpoints at an episode end and the environment stops there (SIGUSR1, the agents
    first; docs/design.md, "Faults and restarts"). What it left, in a few words."""
    env_node = next((n for n in nodes if n.role == "env" and n.poll() is None), None)
    if env_node is None or env_node.process is None:
        return "no checkpoint at the stop (no environment ran here)"
    for node in sorted((n for n in nodes if n.role in ("agent", "env") and n.poll() is None),
                       key=lambda n: n.role == "env"):
        node.process.send_signal(signal.SIGUSR1)  # type: ignore[union-attr]
    try:
        env_node.process.wait(CHECKPOINT_GRACE)
    except subprocess.TimeoutExpired:
        return f"no checkpoint at the stop (no episode ended within {CHECKPOINT_GRACE:g} s); the last one stays"
    return f"every node checkpointed after {episodes_done(out)} episodes: `adrl launch --resume {out}` goes on from it"


def _boundary(config: LaunchConfig, out: Path, key_files: dict[str, Path], allow_other_version: bool,
              saying: str) -> int:
    """The newest checkpoint every node of the run has (0: none), naming each file refused on the way. AdrlError
    when a newer one is refused only for being another version of adrl's: going on from an older one, or from
    the start, would throw away what the run has done (``allow_other_version`` goes on from it)."""
    keys = checkpoint_keys(config, key_files)
    boundary, refused = common_boundary(out, keys, launch_hash(config), allow_other_version)
    for line in refused:
        print(f"adrl: {line}", flush=True)
    if refused and not allow_other_version:
        usable = common_boundary(out, keys, launch_hash(config), allow_other_version=True)[0]
        if usable > boundary:
            raise AdrlError(f"the checkpoint after {usable} episodes in {out} was written by another version of adrl "
                            f"(said above): `adrl launch --resume {out} --allow-other-version` goes on from it; "
                            f"nothing was started")
    if saying:
        print(f"adrl: {saying} from the checkpoint after {boundary} episodes" if boundary else
              f"adrl: {out} holds no usable checkpoint: {saying} from the start", flush=True)
    return boundary


def _fault(failure: AdrlError) -> str:
    """A fault in a few words: which node failed and how."""
    if isinstance(failure, NodeDied):
        code = failure.code
        how = f"was killed by {signal.Signals(-code).name}" if code is not None and code < 0 else \
            f"exited with code {code}"
        return f"node {failure.node!r} {how}"
    return str(failure)


def _watch(nodes: list[NodeProcess], signals: _StopSignals, out: Path, episodes: int, started: float,
           progress: Callable[[int, int, float], None] | None, step_timeout: float = 0.0) -> AdrlError | None:
    """Poll the nodes until the environment finishes (on a host without it, until every node here has
    finished: agents and the oracle leave after the last episode); what went wrong, if anything. With a
    ``step_timeout``, a node stopped by a signal for longer is a failure too (NodeHung)."""
    env_node = next((n for n in nodes if n.role == "env"), None)
    stopped_since: dict[str, float] = {}
    while True:
        if signals.received:
            return RunStopped(f"run stopped: the launcher got {signals.received}")
        if env_node is not None:
            code = env_node.poll()
            if code is not None:
                if code == STOPPED_EXIT_CODE:
                    return RunStopped("run stopped: the environment node was stopped by a signal")
                if code == SILENT_EXIT_CODE:
                    return silent_agent(out)
                if code != 0:
                    return NodeDied(env_node.name, code, env_node.tail(), env_node.role)
                break
        for node in nodes:
            for line in node.notices():
                print(f"\n{line}", flush=True)
        codes = [node.poll() for node in nodes]
        for node, node_code in zip(nodes, codes, strict=False):
            if node_code is None or node is env_node:
                continue
            early = node.role == "service" and env_node is not None and episodes_done(out) < episodes
            if node_code != 0 or early:
                return NodeDied(node.name, node_code, node.tail(), node.role)
        if step_timeout:
            hung = _stopped(nodes, stopped_since, step_timeout)
            if hung is not None:
                return hung
        if env_node is None and all(code == 0 for code in codes):
            return None
        if progress is not None and env_node is not None:
            progress(episodes_done(out), episodes, time.monotonic() - started)
        time.sleep(0.2)
    if progress is not None:
        progress(episodes_done(out), episodes, time.monotonic() - started)
    return None


def _stopped(nodes: list[NodeProcess], since: dict[str, float], timeout: float) -> NodeHung | None:
    """A node stopped by a signal for longer than ``timeout``, if any (``since`` remembers when each stopped)."""
    now = time.monotonic()
    for node in nodes:
        if node.process is not None and is_stopped(node.process.pid):
            stopped = now - since.setdefault(node.name, now)
            if stopped > timeout:
                return NodeHung(node.name, f"was stopped by a signal for {stopped:.1f} s (step_timeout {timeout} s)")
        else:
            since.pop(node.name, None)
    return None


def _stop_all(nodes: list[NodeProcess]) -> None:
    """The environment first (it closes the run's files), then agents, then the services they use."""
    order = {"env": 0, "agent": 1, "service": 2}
    for node in sorted(nodes, key=lambda n: order[n.role]):
        node.stop()
