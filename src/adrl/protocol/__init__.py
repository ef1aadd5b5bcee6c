"""The step protocol, ROS-free, for every runtime: the environment's side (``env_side``: what it
expects, checks, grants and relays at each step), the agent's side (``agent_side``: what it expects
next, its checks, its reply cache, the greedy phase; the compiled answer is its fast path), what it
asks of a learner (``learner``), the in-process loop that drives both without transport (``episode``)
and the sides' ordered events (``events``). The in-process runner, the compiled
kernels' twin and the nodes follow the order these modules define (docs/design.md, "The step protocol (one definition for both runtimes)").

Layer: above ``worlds`` (it steps an Environment), below ``learners``, ``experiments`` and ``runtime``.
"""

from .agent_side import AgentSide, Answer, FastPath
from .env_side import EnvProtocol, Phase, RejectedInput
from .episode import EpisodeTap, run_episode, run_episodes
from .learner import LEARNER_METHODS, Learner, as_component

__all__ = ["LEARNER_METHODS", "AgentSide", "Answer", "EnvProtocol", "EpisodeTap", "FastPath", "Learner", "Phase",
           "RejectedInput", "as_component", "run_episode", "run_episodes"]
