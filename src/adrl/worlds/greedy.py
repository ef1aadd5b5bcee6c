"""The greedy (learned) path: the team's policy followed from the start, without exploration or learning.

The paper judges *learned* solution quality; the exploratory path length of an episode (epsilon > 0) also
carries the cost of exploring a larger action set. So every ``every`` episodes (default 100) and after the
last one, each agent's ``greedy_component`` is followed from the start: no random draw, no update, no
discovery, and no relay (docs/design.md, "The greedy path"). The policy is a function of the state alone, so
a rollout that comes back to a state it has been at can never reach the goal: it ends there, as failed,
as does one that reaches the decision cap. Every runtime follows these rules: the step protocol
(adrl/protocol/env_side.py, for the in-process loop and the environment node) with ``Rollout``, the
compiled kernels with the same checks in the same order (tests compare the numbers byte for byte).
"""

from __future__ import annotations

from collections.abc import Callable, Hashable

from ..geometry import State
from .tasks import JointAction

GREEDY_EVERY = 100
"""Episodes between greedy rollouts (0: none); ExperimentConfig, LaunchConfig and the env node take it."""
NOT_EVALUATED, FAILED, REACHED = -1, 0, 1
"""``EpisodeMetrics.greedy_reached``: no rollout after this episode; one that did not reach the goal; one that did."""


def greedy_due(episode: int, episodes: int, every: int) -> bool:
    """True when a rollout follows episode ``episode`` (0-based) of a run of ``episodes``."""
    return every > 0 and ((episode + 1) % every == 0 or episode + 1 == episodes)


class Rollout:
    """One greedy rollout's bookkeeping: where it is, how far it went, and how it ended.

    ``revisit_fails``: a deterministic rollout that comes back to a state can never reach the goal, so it
    ends there; under noise (adrl/worlds/slip.py) it may, so it goes on to the goal or the cap."""

    def __init__(self, start: State, goal: State, cap: int, revisit_fails: bool = True,
                 key: Callable[[State], Hashable] = lambda state: state) -> None:
        self.goal, self.cap, self.revisit_fails, self.key = goal, cap, revisit_fails, key
        """``key``: what makes two states the same one (a continuous task's: the same micrometre)."""
        self.state = start
        self.path = [start]
        self.length = 0.0
        self.decisions = 0
        self._seen = {key(start)}
        self.reached = REACHED if start == goal else NOT_EVALUATED
        """NOT_EVALUATED while it goes on, then REACHED or FAILED."""

    @property
    def ended(self) -> bool:
        return self.reached != NOT_EVALUATED

    def advance(self, state: State, distance: float, stuck: bool = False, goal: bool | None = None) -> None:
        """The joint action chosen at ``self.state`` led to ``state`` over ``distance``; ``stuck``: it was
        blocked or moved nothing (its intended end is where it was), so no slip can ever move it on: failed
        (without noise the revisit rule says the same at the same decision). ``goal``: whether ``state`` is
        at the goal, when the state alone does not say (None: it is when it is the goal corner)."""
        self.decisions += 1
        self.length += distance
        self.path.append(state)
        self.state = state
        key = self.key(state)
        if (state == self.goal) if goal is None else goal:
            self.reached = REACHED
        elif stuck or (self.revisit_fails and key in self._seen) or self.decisions >= self.cap:
            self.reached = FAILED
        self._seen.add(key)


class Evaluation:
    """The rollouts of one evaluation, summed up: under noise a rollout is a random experiment, so an
    evaluation runs several (``Environment.greedy_rollouts``) and reports how many reached the goal and
    how long those were; without noise one rollout stands for all."""

    def __init__(self, rollouts: int) -> None:
        self.rollouts = rollouts
        self.lengths: list[float] = []
        self.reached: list[bool] = []

    @property
    def done(self) -> bool:
        return len(self.lengths) == self.rollouts

    def add(self, rollout: Rollout) -> None:
        self.lengths.append(rollout.length)
        self.reached.append(rollout.reached == REACHED)

    def summary(self) -> tuple[float, int, float]:
        """(greedy path length, greedy_reached, success rate): the mean length of the rollouts that reached
        the goal (of all of them when none did), REACHED when any did, and the fraction that did."""
        reached = [length for length, ok in zip(self.lengths, self.reached, strict=True) if ok]
        lengths = reached or self.lengths
        return sum(lengths) / len(lengths), REACHED if reached else FAILED, len(reached) / len(self.lengths)


def roll_out(start: State, goal: State, cap: int, choose: Callable[[State], JointAction],
             move: Callable[[State, JointAction], tuple[State, float, float]], revisit_fails: bool = True) -> Rollout:
    """A whole rollout in one call: ``choose`` gives the team's greedy joint action at a state, ``move`` the
    environment's (next state, reward, distance) for it (Environment.transition, or under noise
    Environment.rollout_move)."""
    rollout = Rollout(start, goal, cap, revisit_fails)
    while not rollout.ended:
        state, _, distance = move(rollout.state, choose(rollout.state))
        rollout.advance(state, distance)
    return rollout
