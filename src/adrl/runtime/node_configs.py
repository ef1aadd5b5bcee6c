"""Configurations of the nodes: frozen dataclasses the ROS parameters are declared from.

Each field becomes one read-only ROS parameter of the same name, with the
field's docstring as its description and, where listed in ``RANGES``, its
accepted range; the node builds the dataclass from the parameter values, so
the same validation runs in-process and in a node.

A field the launch file decides has no default here: the launcher derives it
(adrl/runtime/node_commands.py, one function per node), and a node started by
hand declares it with the value derived from the default launch file
(``node_defaults``), so no node default can disagree with the launch file's.
Only a node's own settings, which no launch file states, have defaults here.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..continuous.plane import Plane, plane_of
from ..continuous.tasks import CONTINUOUS_TASKS
from ..errors import ConfigError
from ..learners.config import ACTION_SCOPES
from ..learners.registry import check_engine
from ..logs.recorder import FLUSH_PERIOD
from ..maps import TileMap
from ..names import RECORDING_FILE
from ..ranges import Range, check_choice, check_ranges
from ..worlds.slip import GREEDY_ROLLOUTS_RANGE, SLIP_RANGE, check_slip
from ..worlds.tasks import TASK_KINDS


@dataclass(frozen=True, kw_only=True)
class PlaneParams:
    """A continuous task's plane as parameters (the launch file's world keys: adrl/experiments/config.py,
    WorldSection), so the environment and the oracle build the same plane; a tile task ignores them."""

    task: str
    """navigation, box-pushing, box-pushing-n or continuous-navigation."""
    start_xy: tuple[float, ...]
    """Continuous tasks: the start point [x, y] in metres; empty: the map's start corner."""
    goal_xy: tuple[float, ...]
    """Continuous tasks: the goal disc's centre [x, y] in metres; empty: the map's goal corner."""
    goal_radius: float
    """Continuous tasks: the goal disc's radius in metres."""
    robot_radius: float
    """Continuous tasks: the robot's radius in metres."""
    headings: int
    """Continuous tasks: the atomic headings K."""
    step_length: float
    """Continuous tasks: the atomic actions' length in metres (0: one tile)."""

    @property
    def continuous(self) -> bool:
        return self.task in CONTINUOUS_TASKS

    def plane(self, tile_map: TileMap) -> Plane:
        """The plane of ``tile_map`` under these parameters (validated there, in one line)."""
        return plane_of(tile_map, _point(self.start_xy), _point(self.goal_xy), self.goal_radius, self.robot_radius,
                        self.headings, self.step_length or None)


def _point(values: tuple[float, ...]) -> tuple[float, float] | None:
    if not values:
        return None
    if len(values) != 2:
        raise ConfigError(f"a point is [x, y], got {list(values)}")
    return float(values[0]), float(values[1])


@dataclass(frozen=True, kw_only=True)
class OracleNodeConfig(PlaneParams):
    """Parameters of adrl_oracle."""

    map: str
    """Shipped map name (g1, g2, box9) or a .map / map_server .yaml path."""
    episodes: int
    """The run's episodes: the oracle leaves once the environment reports the last one on /adrl/run_end (0: serve
    until stopped)."""
    key_file: str
    """The oracle's key file (mode 0600, adrl/auth/keys.py): it tags its answers to each agent with the key
    they share. Empty: untagged answers (a run without keys)."""


@dataclass(frozen=True, kw_only=True)
class EnvNodeConfig(PlaneParams):
    """Parameters of adrl_env."""

    map: str
    """Shipped map name (g1, g2, box9) or a .map / map_server .yaml path."""
    agent_ids: tuple[str, ...]
    """The configured agent ids, in joint-action order; only these may register."""
    episodes: int
    """Episodes to run before the node exits."""
    max_decisions: int
    """Episode cap on decisions (truncated episodes are counted)."""
    greedy_every: int
    """Episodes between greedy rollouts of the team's learned policy, and one after the last (0: none;
    adrl/worlds/greedy.py); agents learn it at registration."""
    greedy_rollouts: int
    """Rollouts per greedy evaluation when decisions slip (one without: it is deterministic)."""
    slip: float
    """Probability that a decision slips, 0 <= p < 1 (adrl/worlds/slip.py); the environment draws every slip from
    its own stream of the run's seed."""
    slip_model: str
    """drift or stall (navigation), push (box pushing); empty: the task's default."""
    run: int
    """Run index under the root seed: the environment's slip streams are the run's (rng.env_seeds)."""
    output_dir: str
    """Folder for episodes.csv (per-episode metrics); empty: do not write."""
    resend_period: float
    """Seconds without an expected reply before the last request is published again."""
    start_timeout: float
    """Seconds to wait for every agent to register and subscribe."""
    extra_subscribers: int = 0
    """Subscribers besides the agents (a recorder) that must be listening before the run starts."""
    record: str
    """MCAP file the environment records the run to (empty: no recording)."""
    run_config: str
    """The run's resolved configuration as JSON, stored in the recording."""
    seed: int
    """The run's root seed, stored in the recording."""
    flush_period: float = FLUSH_PERIOD
    """Seconds between chunk flushes of the recording: at most about this much is lost on SIGKILL."""
    foxglove: str = ""
    """[HOST:]PORT to serve the run live over the Foxglove WebSocket protocol (empty: no server)."""
    tensorboard: str
    """Folder for the run's TensorBoard event files, written as episodes end to FOLDER/MAP/TEAM/run-K (the launch
    file's loggers.tensorboard; adrl/experiments/tensorboard.py); empty: none."""
    engine: str
    """'compiled': moves go through the compiled step the in-process kernel uses; 'reference': the
    readable Environment.step. Same numbers."""
    peer_timeout: float
    """Seconds an agent may stay silent before the run stops, naming it and its host."""
    key_file: str
    """The environment's key file (mode 0600, adrl/auth/keys.py): registrations, answers and states are tagged
    with the keys it shares with each agent. Empty: a run without keys (untagged answers are accepted)."""
    checkpoint_dir: str
    """The run folder the checkpoints go to (adrl/runtime/run_checkpoints.py); empty: none."""
    checkpoint_every: int
    """Episodes between checkpoints (0: none)."""
    checkpoint_hash: str
    """The run configuration's hash: a checkpoint of another configuration is refused."""
    resume_from: int
    """Go on from the checkpoint after this many episodes (0: start the run)."""
    allow_other_version: bool
    """Go on from a checkpoint another version of adrl wrote (`adrl launch --resume RUNDIR --allow-other-version`);
    otherwise it is refused."""
    step_timeout: float
    """Seconds an agent may leave a state unanswered before the environment ends the run with exit status
    SILENT_EXIT_CODE, for its launcher to restart or stop it (0: off; full launches set it)."""
    action_scope: str
    """Continuous tasks: where a discovered displacement applies, as the agents learn it (the learner key of that
    name): 'region' (the square it was found in) or 'everywhere'; the environment's ledger keeps the same."""

    def __post_init__(self) -> None:
        check_engine(self.engine)
        check_checkpoint_key(self)
        if self.task not in TASK_KINDS and not self.continuous:
            raise ConfigError(f"task={self.task!r} is unknown; accepted are {', '.join(TASK_KINDS + tuple(CONTINUOUS_TASKS))}")
        if not self.agent_ids or len(set(self.agent_ids)) != len(self.agent_ids) or not all(self.agent_ids):
            raise ConfigError(f"agent_ids={list(self.agent_ids)!r} must be non-empty, distinct, non-empty strings")
        check_ranges(self, ENV_RANGES)
        if not self.continuous:
            check_slip(self.slip, self.slip_model, self.task)
        check_choice("action_scope", self.action_scope, ACTION_SCOPES)
        if self.foxglove:
            from ..logs.live import parse_address

            parse_address(self.foxglove)


@dataclass(frozen=True, kw_only=True)
class AgentNodeConfig:
    """Parameters of adrl_agent (the learner's own parameters are LearnerConfig's)."""

    agent_id: str
    """This agent's id; it must be one of the environment's agent_ids."""
    learner: str
    """A variant (sarsa, all-actions, sarsa-ad[@DELTA], jal, jal-ad[@DELTA], independent, observer)
    or a plugin: 'package.module:Class' or an 'adrl.learners' entry point name."""
    seed: int
    """Root seed of the run; the agent's stream is SeedSequence(seed).spawn(...)[run].spawn(n)[index]."""
    run: int
    """Run index under the root seed."""
    register_timeout: float = 60.0
    """Seconds to wait for the environment's registration service."""
    peer_timeout: float
    """Seconds without any state from the environment (it resends at least every resend_period) after
    which the agent stops, saying so."""
    key_file: str
    """This agent's key file (mode 0600, adrl/auth/keys.py): the keys it shares with the environment and the
    oracle, nothing else. Empty: no tags (for an environment without keys)."""
    engine: str
    """'compiled': the compiled learner where it implements the spec; 'reference': the readable one."""
    checkpoint_dir: str
    """The run folder the checkpoints go to (adrl/runtime/run_checkpoints.py); empty: none."""
    checkpoint_every: int
    """Episodes between checkpoints (0: none)."""
    checkpoint_hash: str
    """The run configuration's hash: a checkpoint of another configuration is refused."""
    resume_from: int
    """Go on from the checkpoint after this many episodes (0: start the run)."""
    allow_other_version: bool
    """Go on from a checkpoint another version of adrl wrote (`adrl launch --resume RUNDIR --allow-other-version`);
    otherwise it is refused."""

    def __post_init__(self) -> None:
        if not self.agent_id:
            raise ConfigError("agent_id must be a non-empty string")
        check_ranges(self, AGENT_RANGES)
        check_engine(self.engine)
        check_checkpoint_key(self)


def check_checkpoint_key(config: EnvNodeConfig | AgentNodeConfig) -> None:
    """A node that checkpoints needs its key file: its checkpoints carry a MAC with its own key
    (adrl/checkpoint_files.py). A launched node has both, a node started by hand neither."""
    if config.checkpoint_dir and not config.key_file:
        raise ConfigError(f"checkpoint_dir={config.checkpoint_dir!r} needs key_file (the node's checkpoints carry a "
                          f"MAC with its own key); accepted are both, as a launch gives them, or neither")


ENV_RANGES = {
    "peer_timeout": Range(1.0, 86400.0),
    "episodes": Range(1, 10**9),
    "max_decisions": Range(1, 10**9),
    "greedy_every": Range(0, 10**9),
    "greedy_rollouts": GREEDY_ROLLOUTS_RANGE,
    "slip": SLIP_RANGE,
    "run": Range(0, 10**6),
    "resend_period": Range(0.01, 3600.0),
    "start_timeout": Range(0.1, 3600.0),
    "extra_subscribers": Range(0, 1000),
    "seed": Range(0, 2**31 - 1),
    "flush_period": Range(0.01, 60.0),
    "checkpoint_every": Range(0, 10**9),
    "resume_from": Range(0, 10**9),
    "step_timeout": Range(0.0, 86400.0),
}
AGENT_RANGES = {
    "seed": Range(0, 2**31 - 1),
    "run": Range(0, 10**6),
    "register_timeout": Range(0.1, 3600.0),
    "peer_timeout": Range(1.0, 86400.0),
    "checkpoint_every": Range(0, 10**9),
    "resume_from": Range(0, 10**9),
}
RANGES: dict[type, dict[str, Range]] = {
    EnvNodeConfig: ENV_RANGES, AgentNodeConfig: AGENT_RANGES, OracleNodeConfig: {"episodes": Range(0, 10**9)},
}
"""Accepted ranges per node configuration (learner fields use LEARNER_RANGES)."""


@dataclass(frozen=True, kw_only=True)
class RecorderNodeConfig:
    """Parameters of adrl_recorder (which no launch starts: the environment records a launched run)."""

    output: str = RECORDING_FILE
    """The MCAP file to write."""
    run_config: str = "{}"
    """The run's resolved configuration as JSON (recorded as metadata and on /adrl/run_config)."""
    seed: int
    """The run's root seed (recorded with the configuration)."""
    task: str
    """The run's task: a continuous task's per-step topics carry the plane types (adrl/messages.py, PlaneWire)."""
    flush_period: float = FLUSH_PERIOD
    """Seconds between chunk flushes: at most about this much of a run is lost on SIGKILL."""


RECORDER_RANGES = {"flush_period": Range(0.01, 60.0), "seed": Range(0, 2**31 - 1)}
RANGES[RecorderNodeConfig] = RECORDER_RANGES


@dataclass(frozen=True)
class ReplayNodeConfig:
    """Parameters of adrl_replay (like ``ros2 bag play``)."""

    input: str = RECORDING_FILE
    """The MCAP file to play."""
    rate: float = 1.0
    """Playback speed factor (2.0 plays twice as fast)."""
    topics: tuple[str, ...] = ("",)
    """Topics to play; [''] plays every topic."""
    loop: bool = False
    """Start over at the end, until stopped."""
    start_offset: float = 0.0
    """Seconds into the recording to start from."""
    wait_for_subscribers: int = 0
    """Before the first message, wait until this many subscriptions are matched, counted over the
    replayed topics (0: no wait beyond a short grace for discovery)."""
    wait_timeout: float = 60.0
    """Seconds to wait for those subscribers before giving up with an error."""
    delay: float = 0.0
    """Seconds to sleep before the first message (after any wait for subscribers)."""
    start_paused: bool = False
    """Wait for Enter on standard input, or a call of the REPLAY_RESUME_SERVICE, before playing."""
    ack_timeout: float = 30.0
    """After the last message, seconds to wait for every matched reader to acknowledge everything
    (a slow reader still gets the tail)."""


REPLAY_RANGES = {"rate": Range(1e-3, 1e6), "start_offset": Range(0.0, 1e9), "wait_for_subscribers": Range(0, 10**6),
                 "wait_timeout": Range(0.1, 1e6), "delay": Range(0.0, 1e6), "ack_timeout": Range(0.0, 1e6)}
RANGES[ReplayNodeConfig] = REPLAY_RANGES
