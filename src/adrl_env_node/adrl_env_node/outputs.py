"""The environment node's run loop, and its outputs at the end of a run however it ends
(docs/agent-contract.md, "Stopping")."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import rclpy
from adrl_ros.executors import spinning
from adrl_ros.lifecycle import CONTEXT_SHUT_DOWN, STOPPED_EXIT_CODE, StopRequest
from adrl_ros.startup import TEARDOWN_LIMIT, leave_after
from rclpy.executors import ExternalShutdownException

from adrl.experiments.tensorboard import RunTracker, run_folder, team_label
from adrl.json_files import write_json
from adrl.names import EPISODES_FILE, PUBLISHED_COUNTS_FILE, SILENT_EXIT_CODE, SUMMARY_FILE
from adrl.protocol.env_side import Phase
from adrl.runtime.report import iter_episode_table, write_summary


def close_outputs(node: Any, ended: str) -> None:
    """Close what the run wrote, each step on its own: none needs ROS, and one failing keeps the rest.

    Order: the episode table, the TensorBoard events, the recording (summary, statistics, footer and
    statistics), published.json, summary.json of the finished episodes.
    """
    out = Path(node.config.output_dir) if node.config.output_dir else None
    steps: list[tuple[str, Callable[[], object]]] = [("episode table", node.table.close)]
    if node.tracker is not None:
        steps.append(("TensorBoard events", node.tracker.close))
    if node.log is not None:
        steps.append(("recording", node.log.close))
    if out is not None:
        steps.append((PUBLISHED_COUNTS_FILE, lambda: write_json(
            out / PUBLISHED_COUNTS_FILE, {"made": dict(node.made), "sent": dict(node.sent)}, indent=1, sort_keys=True)))
        if node.summary.episodes:
            steps.append((SUMMARY_FILE, lambda: write_summary(out, node.summary, ended)))
    for what, close in steps:
        try:
            close()
        except Exception as err:  # keep closing the others; say what could not be kept
            node.get_logger().error(f"could not close the {what}: {type(err).__name__}: {err}")
    node.get_logger().info(f"run {ended} after {node.summary.episodes} of {node.config.episodes} episodes; "
                           f"outputs closed")


def open_tracker(node: Any) -> RunTracker | None:
    """The run's TensorBoard event file when config.tensorboard asks for one (None otherwise), in the folder of
    its map, team and run, holding the episodes a checkpoint gave it already."""
    if not node.config.tensorboard:
        return None
    team = team_label([node.team.registered[agent_id] for agent_id in node.config.agent_ids])
    tracker = RunTracker(run_folder(node.config.tensorboard, node.config.map, team, node.config.run),
                         node.config.run_config)
    if node.summary.episodes:  # going on from a checkpoint: the events of the episodes before it, written anew
        for metrics in iter_episode_table(Path(node.config.output_dir) / EPISODES_FILE, node.summary.episodes):
            tracker.episode(metrics.as_row())
    return tracker


def run(node: Any, stop: StopRequest) -> int:
    """Step until the run is over or a stop is requested; then close the run's files, and only then wait
    a moment for readers' acknowledgements (docs/agent-contract.md, "Stopping")."""
    with spinning(node) as executor:
        try:
            while not node.done and not stop.requested:  # requested: also when the context is shut down
                executor.spin_once(timeout_sec=0.1)
        except ExternalShutdownException:
            stop.reason = stop.reason or CONTEXT_SHUT_DOWN
    completed = node.protocol.phase == Phase.DONE
    close_outputs(node, "completed" if completed else (stop.reason or node.failure or "stopped"))
    stop.ignore_further()
    status = 0 if completed else STOPPED_EXIT_CODE if stop.requested or node.checkpoints.stopped else \
        SILENT_EXIT_CODE if node.silent_exit else 1
    wait = 5.0 if completed else 1.0
    with leave_after(wait + TEARDOWN_LIMIT, "adrl_env", status, "the wait for readers' acknowledgements"):
        if rclpy.ok():  # the outputs are closed: a wait that hangs in rmw loses nothing
            node.wait_for_delivery(timeout=wait)
    return status
