"""adrl: Reinforcement Learning with Action Discovery.

The pure core (no ROS): maps and the cost oracle, tasks and the environment,
learners (Sarsa-AD as the one-agent case of JAL-AD), the in-process runner and
its statistics, MCAP logs, and the ROS-free half of the distributed runtime.
Layers import one way, bottom to top: the leaf modules (geometry, errors, names,
rng, json_files, text_files, text_table, data) <- maps, validation, checkpoint
files, the party key files and tags (auth), message definitions and layouts <- worlds,
headroom <- the step protocol (protocol/), the message codec (messages) <-
the compiled twins (kernels/) <- learners, views <- the continuous worlds and their
learners (continuous/) <- experiments (with their figures)
<- runtime, logs <- api, envs <- the CLI's verbs <- cli; the ROS node packages
sit on top. pyproject.toml's [tool.importlinter] states this as contracts, and
scripts/test checks them.
"""

__version__ = "0.1.0"
__all__ = ["__version__"]
