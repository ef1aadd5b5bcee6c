"""The environment node's outputs at the end of a run, however it ends (docs/agent-contract.md, "Stopping")."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from adrl.json_files import write_json
from adrl.names import PUBLISHED_COUNTS_FILE, SUMMARY_FILE
from adrl.runtime.report import summary_window, write_summary


def close_outputs(node: Any, ended: str) -> None:
    """Close what the run wrote, each step on its own: none needs ROS, and one failing keeps the rest.

    Order: the episode table, the recording (summary, statistics, footer and
    statistics), published.json, summary.json of the finished episodes.
    """
    out = Path(node.config.output_dir) if node.config.output_dir else None
    steps: list[tuple[str, Callable[[], object]]] = [("episode table", node.table.close)]
    if node.log is not None:
        steps.append(("recording", node.log.close))
    if out is not None:
        steps.append((PUBLISHED_COUNTS_FILE, lambda: write_json(
            out / PUBLISHED_COUNTS_FILE, {"made": dict(node.made), "sent": dict(node.sent)}, indent=1, sort_keys=True)))
        if node.finished:
            steps.append((SUMMARY_FILE, lambda: write_summary(
                out, node.finished, summary_window(node.config.episodes), ended)))
    for what, close in steps:
        try:
            close()
        except Exception as err:  # keep closing the others; say what could not be kept
            node.get_logger().error(f"could not close the {what}: {type(err).__name__}: {err}")
    node.get_logger().info(f"run {ended} after {len(node.finished)} of {node.config.episodes} episodes; "
                           f"outputs closed")
