"""The ROS-free side of the distributed runtime: launch files, node configs, the launcher and its
supervision, preflight, network and discovery, checkpoints of nodes, low latency, reports.

Each module is public API; ``__all__`` names them (import what you use, e.g.
``from adrl.runtime.launcher import ...``: importing the package alone loads nothing heavy)."""

__all__ = [
    "domain_locks", "in_process", "launch_config", "launcher", "low_latency", "network", "node_configs", "node_process",
    "preflight", "report", "run_checkpoints", "step_timeline", "supervision"
]
