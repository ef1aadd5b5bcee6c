"""``check_learner`` for plugin authors: the learner contract (adrl/protocol/learner.py) tried for real.

docs/agent-contract.md explains the contract in prose; the in-process loop
(adrl/protocol/episode.py), the agent node and the launch preflight all call
exactly its methods. ``check_learner`` is to a learner what PettingZoo's API
tests are to an environment: it builds the class as adrl would, runs a few
short episodes with it in a team through the real step protocol, and says in
one line what is wrong, or that the contract is kept.
"""

from __future__ import annotations

from ..errors import AdrlError, ConfigError
from ..protocol.learner import LEARNER_METHODS, Learner, as_component
from ..worlds.tasks import TASKS

__all__ = ["DEFAULT_MAPS", "LEARNER_METHODS", "ContractBroken", "Learner", "as_component", "check_learner"]

DEFAULT_MAPS = {"navigation": "g1", "box-pushing": "box9", "box-pushing-n": "box9"}


class ContractBroken(ConfigError):
    """A learner class does not keep the learner contract."""


def check_learner(learner: type | str, task: str = "navigation", agent: int = 0, num_agents: int | None = None,
                  map: str | None = None, episodes: int = 3, max_decisions: int = 150, seed: int = 0) -> str:
    """Run ``learner`` (a class, or a learner spec) as agent ``agent`` of a short run; ContractBroken in one
    line if it breaks the contract, else a one-line report. The other agents are JAL-AD."""
    from ..learners.config import LearnerConfig
    from ..protocol.episode import run_episode
    from .registry import build_team_run

    name = learner if isinstance(learner, str) else f"{learner.__module__}:{learner.__qualname__}"
    if task not in TASKS:
        raise ConfigError(f"task={task!r} is unknown; accepted are {', '.join(TASKS)}")
    low, high = TASKS[task].agents
    n = num_agents or min(max(2, low), high)
    members: list[tuple[str | type, LearnerConfig]] = [(learner if i == agent else "jal-ad", LearnerConfig())
                                                       for i in range(n)]
    try:
        env, team = build_team_run(task, map or DEFAULT_MAPS.get(task, "g1"), max_decisions, members, seed, 0)
    except AdrlError:
        raise
    except Exception as err:
        raise ContractBroken(f"{name}: building it as cls(task, agent, config, cost, rng) raised "
                             f"{type(err).__name__}: {err}") from None
    built = team[agent]
    if getattr(built, "observes_only", False):
        missing = [m for m in ("observe", "learn", "finish") if not callable(getattr(built, m, None))]
        if missing:
            raise ContractBroken(f"{name}: an observer needs {', '.join(missing)}")
        return f"{name} is an observer: it watches runs (never a team member)"
    missing = [m for m in LEARNER_METHODS if not callable(getattr(built, m, None))]
    if missing:
        raise ContractBroken(f"{name}: it lacks {', '.join(missing)}; a learner has {', '.join(LEARNER_METHODS)}")
    for episode in range(episodes):
        try:
            run_episode(env, team, greedy=episode == episodes - 1)  # the last with a greedy rollout
        except AdrlError as err:
            raise ContractBroken(f"{name}: episode {episode}: {err}") from None
        except Exception as err:
            raise ContractBroken(f"{name}: episode {episode}: {type(err).__name__}: {err}") from None
    return (f"{name} keeps the learner contract: {episodes} episodes of {task} on {env.tile_map.name} as agent "
            f"{agent} of {n}")
