"""adrl: Reinforcement Learning with Action Discovery.

The pure core (no ROS): maps and the cost oracle, tasks and the environment,
learners (Sarsa-AD as the one-agent case of JAL-AD), the in-process runner and
its statistics, MCAP logs, and the ROS-free half of the distributed runtime.
Layers import one way: geometry/maps <- worlds <- learners <- experiments <-
runtime/logs <- plots/cli; the ROS node packages sit on top.
"""

__version__ = "0.1.0"
__all__ = ["__version__"]
