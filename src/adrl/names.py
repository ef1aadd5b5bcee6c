"""Every topic, service, parameter-file and metric name of the distributed runtime, in one place."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

NAMESPACE = "/adrl"
STATE_TOPIC = f"{NAMESPACE}/state"
"""adrl_interfaces/StepState: environment -> agents, one per step."""
ACTION_TOPIC = f"{NAMESPACE}/action"
"""adrl_interfaces/ActionComponent: agents -> environment."""
JOINT_ACTION_TOPIC = f"{NAMESPACE}/joint_action"
"""adrl_interfaces/Transition: environment -> agents, the assembled joint action."""
DISCOVERIES_TOPIC = f"{NAMESPACE}/discoveries"
"""adrl_interfaces/Discoveries: agents -> environment (and anyone), one per agent per step."""
EPISODE_TOPIC = f"{NAMESPACE}/episode"
"""adrl_interfaces/EpisodeSummary: environment -> anyone, one per episode."""
RUN_END_TOPIC = f"{NAMESPACE}/run_end"
"""adrl_interfaces/EpisodeSummary, latched: the last episode's summary once more, when the run is over. The
oracle (and a benchmark's stopwatch) learn the end from it without hearing every episode: each reader of
EPISODE_TOPIC costs the environment a send and its own process a wake-up per episode, on the episode's
first step (docs/design.md, "Distributed speed"). Not recorded: EPISODE_TOPIC's last message is the same."""
MAP_TOPIC = f"{NAMESPACE}/map"
"""nav_msgs/OccupancyGrid in frame MAP_FRAME, latched (transient local)."""
PATH_TOPIC = f"{NAMESPACE}/path"
"""visualization_msgs/MarkerArray: the agent's or box's path of the last episode."""
TF_TOPIC = "/tf"
"""tf2_msgs/TFMessage: the moving frames (agents, box) at every step (adrl/views.py)."""
TF_STATIC_TOPIC = "/tf_static"
"""tf2_msgs/TFMessage, latched: map -> goal and map -> start."""
CLOCK_TOPIC = "/clock"
"""rosgraph_msgs/Clock: the step's time at every step, so a player can run on sim time."""
ROSOUT_TOPIC = "/rosout"
"""rcl_interfaces/Log: the nodes' log lines (rclpy publishes them; the environment records them)."""
DIAGNOSTICS_TOPIC = "/diagnostics"
"""diagnostic_msgs/DiagnosticArray: counts of rejected messages, per node."""
COST_SERVICE = f"{NAMESPACE}/cost"
"""adrl_interfaces/srv/Cost: the cost oracle c(s, s')."""
COST_BATCH_SERVICE = f"{NAMESPACE}/cost_batch"
"""adrl_interfaces/srv/CostBatch: several c(s, s') in one call."""
PLANE_COST_BATCH_SERVICE = f"{NAMESPACE}/plane_cost_batch"
"""A continuous task's cost queries (PlaneCostBatch.srv: points in metres); the oracle serves both."""
REGISTER_SERVICE = f"{NAMESPACE}/register"
"""adrl_interfaces/srv/Register: an agent joins under its configured id."""
REPLAY_RESUME_SERVICE = f"{NAMESPACE}/replay/resume"
"""std_srvs/srv/Trigger: starts a replay that was started paused."""
MAP_FRAME = "map"
RUN_CONFIG_TOPIC = f"{NAMESPACE}/run_config"
"""std_msgs/String: the run's resolved configuration and seed as JSON (written by the recorder)."""

STEP_QUEUE_DEPTH = 1000
"""Queue depth of the keep-all lockstep topics (adrl_ros.qos.STEP), also written in recordings' QoS."""



@dataclass(frozen=True)
class RecordedTopic:
    """A recorded topic's type and the QoS its publishers offer (adrl_ros.qos builds the profile)."""

    type: str
    durability: str = "volatile"
    history: str = "keep_all"
    depth: int = STEP_QUEUE_DEPTH


LATCHED_TOPIC: dict[str, Any] = dict(durability="transient_local", history="keep_last", depth=1)
"""Late joiners still get the last message: the map, /tf_static, the run record."""

RECORDED_TOPICS: dict[str, RecordedTopic] = {
    STATE_TOPIC: RecordedTopic("adrl_interfaces/msg/StepState"),
    JOINT_ACTION_TOPIC: RecordedTopic("adrl_interfaces/msg/Transition"),
    DISCOVERIES_TOPIC: RecordedTopic("adrl_interfaces/msg/Discoveries"),
    EPISODE_TOPIC: RecordedTopic("adrl_interfaces/msg/EpisodeSummary"),
    MAP_TOPIC: RecordedTopic("nav_msgs/msg/OccupancyGrid", **LATCHED_TOPIC),
    PATH_TOPIC: RecordedTopic("visualization_msgs/msg/MarkerArray"),
    DIAGNOSTICS_TOPIC: RecordedTopic("diagnostic_msgs/msg/DiagnosticArray"),
    TF_TOPIC: RecordedTopic("tf2_msgs/msg/TFMessage"),
    TF_STATIC_TOPIC: RecordedTopic("tf2_msgs/msg/TFMessage", **LATCHED_TOPIC),
    CLOCK_TOPIC: RecordedTopic("rosgraph_msgs/msg/Clock"),
    ROSOUT_TOPIC: RecordedTopic("rcl_interfaces/msg/Log", durability="transient_local", history="keep_last",
                                depth=1000),
}
"""Every topic a run records (besides RUN_CONFIG_TOPIC). The agents' answers (/adrl/action) are
left out: each Transition already holds the joint action, and recording two more messages a
step costs the learners CPU on a small machine. /rosout has rcl's own QoS (keep last 1000,
transient local), so a late subscriber still gets a node's first lines."""
RUN_CONFIG_TYPE = "std_msgs/msg/String"

# --- the files of a run folder (adrl launch, adrl launch --in-process) ---
RECORDING_FILE = "run.mcap"
"""The run's MCAP recording (rosbag2 layout)."""
BAG_METADATA_FILE = "metadata.yaml"
"""Beside a recording: rosbag2's metadata, so the run folder is a bag directory (logs/rosbag2.py)."""
EPISODES_FILE = "episodes.csv"
"""One row per finished episode (METRIC_FIELDS), flushed as it goes."""
SUMMARY_FILE = "summary.json"
"""Final-window means of the finished episodes and how the run ended."""
RESUMED_FILE = "resumed.json"
"""After `adrl run --resume`: the episode each job continued from (0: it started over)."""
RUN_KEY_FILE = "run.key"
"""An `adrl run` folder's key (64 hex digits, mode 0600, made by its first run; adrl/auth/keys.py folder_key): the
MAC of its checkpoints, so an edited checkpoint, or another run's, is refused by `adrl run --resume`."""
PUBLISHED_COUNTS_FILE = "published.json"
"""Messages per topic the environment made ("made": what the recording must hold) and of those "sent" (published
on the wire: per-step records go only to listeners); the no-loss check reads the recording back against it."""
LAST_PATH_FILE = "last_path.json"
"""The corners of the last episode's path, for the figure."""
KEYS_FOLDER = "keys"
"""A launched run's key files, one per party (mode 0600, in a folder of mode 0700; adrl/auth/keys.py)."""
LAUNCH_FILE_COPY = "launch.json"
"""The run's resolved launch configuration."""
LAUNCH_DIR_FILE = "launch_dir.txt"
"""The folder of the launch file a run came from: `adrl launch --resume` puts it on the import path again."""

# --- between the launcher and its node processes ---
LAUNCHER_PID_VARIABLE = "ADRL_LAUNCHER_PID"
"""Set by the launcher for every node: a node whose parent is no longer this PID stops (adrl_ros.lifecycle)."""
HOST_VARIABLE = "ADRL_HOST"
"""The name a node's host goes by in the environment's messages (default: the host name)."""
TEARDOWN_MARK = "adrl-teardown: exit status "
"""Starts the line a node prints, with its work's exit status, once its work is done and before it tears ROS
down: when tearing down hangs holding the GIL, only faulthandler's watchdog can end the process, with status
1, and the launcher takes the status said here instead (adrl_ros/startup.py, adrl/runtime/node_process.py)."""
STOPPED_EXIT_CODE = 130
"""A node's exit status when a signal stopped it before its work was done (128 + SIGINT, as shells report)."""
SILENT_EXIT_CODE = 75
"""The environment's exit status when an agent stayed silent beyond ``step_timeout`` in a supervised run: the
launcher then restarts the run from its last checkpoint (adrl/runtime/supervision.py)."""
SILENT_FILE = "silent.json"
"""Written by the environment with that exit: which agent was silent, on which host, for how long."""
