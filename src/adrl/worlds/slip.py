"""Noisy actions: the paper's T(s, a_ss', s''), where a decision aimed at s' may end at s'' (section 3).

An action is an intention, "go from s to s'" (``Task.displacement``); ``Environment.transition`` gives its
deterministic outcome, the intended end. A slip model then says where the decision really ends, drawing
from the environment's own slip stream (``rng.env_seeds``), never from an agent's. Each model, its formula
and the reasons are in docs/design.md, "Noisy actions":

- ``drift`` (navigation): with probability p the decision ends, instead of at the intended end s', at one
  of the atomic-move neighbours of s' that the cost oracle finds reachable in a straight line from s (not s
  itself), drawn uniformly.
- ``stall`` (navigation): a segment of n = max(|dx|, |dy|) units stops before each unit with probability
  p and ends at the last corner of the segment it passed: it succeeds with probability (1 - p)^n.
- ``push`` (box pushing): each agent's non-zero push fails (counts as no push) with probability p; the box
  moves by the pushes that happened, under the task's usual rules.

Only a decision that would move anything draws (a blocked or a no-op decision stays what it is), and with
p = 0 nothing draws at all: every deterministic result is unchanged. What a learner then discounts is
``tasks.taken_duration``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

from ..errors import ConfigError
from ..geometry import CostOracle, State
from ..maps import ATOMIC_MOVES
from ..ranges import Range, check_range
from ..rng import RandomStream
from .tasks import JointAction, Task, duration

SLIP_MODELS: dict[str, str] = {"drift": "agent", "stall": "agent", "push": "box"}
"""Each model by name, with the mover it fits (``TaskRules.mover``): a model that does not fit is refused."""
DEFAULT_MODELS: dict[str, str] = {"agent": "drift", "box": "push"}
"""The model a task gets when ``slip_model`` is left out, by its mover."""
SLIP = 0.0
"""The slip probability when none is given (no noise)."""
SLIP_RANGE = Range(0.0, 1.0, high_open=True)
GREEDY_ROLLOUTS = 10
"""Greedy rollouts per evaluation under noise (one without: it is then deterministic; adrl/worlds/greedy.py)."""
GREEDY_ROLLOUTS_RANGE = Range(1, 10_000)


@dataclass(frozen=True)
class Slip:
    """How a run's decisions may fail: probability ``p`` and ``model`` ('' = the task's default)."""

    p: float = SLIP
    model: str = ""

    def __post_init__(self) -> None:
        check_range("slip", self.p, SLIP_RANGE)
        if self.model and self.model not in SLIP_MODELS:
            raise ConfigError(f"slip_model={self.model!r} is unknown; accepted are {', '.join(SLIP_MODELS)} "
                              "(or none: the task's default)")

    @property
    def on(self) -> bool:
        return self.p > 0.0

    def model_for(self, task_kind: str) -> str:
        """The model this slip means for a task (the default when left out); one that does not fit is refused."""
        from .tasks import TASKS

        mover = TASKS[task_kind].mover
        if not self.model:
            return DEFAULT_MODELS[mover]
        if SLIP_MODELS[self.model] != mover:
            fitting = [name for name, moves in SLIP_MODELS.items() if moves == mover]
            raise ConfigError(f"slip_model={self.model!r} does not fit task {task_kind!r} (it moves the {mover}); "
                              f"accepted are {', '.join(fitting)}")
        return self.model


NO_SLIP = Slip()
"""Deterministic decisions: every run's default."""


def check_slip(p: float, model: str, task_kind: str) -> Slip:
    """A validated Slip for a task, its model resolved: every configuration (experiment, launch, node,
    Gymnasium) checks with this one function."""
    slip = Slip(p, model)
    return Slip(slip.p, slip.model_for(task_kind))


class Outcome(NamedTuple):
    """Where a decision aimed (its intended end) and where it really ended."""

    intended: State
    reached: State
    reward: float
    distance: float


Transition = Callable[[State, JointAction], "tuple[State, float, float]"]


def slipped(slip: Slip, task: Task, oracle: CostOracle, transition: Transition, state: State, joint: JointAction,
            stream: RandomStream) -> Outcome:
    """The outcome of ``joint`` at ``state`` under ``slip`` (its model resolved), drawing from ``stream``."""
    intended, reward, distance = transition(state, joint)
    if not slip.on:
        return Outcome(intended, intended, reward, distance)
    if slip.model == "push":
        executed = tuple(c if not any(c) or stream.uniform() >= slip.p else (0,) * len(c) for c in joint)
        reached, reward, distance = transition(state, executed)
        return Outcome(intended, reached, reward, distance)
    if intended == state:  # blocked, or nothing to move: nothing can slip
        return Outcome(intended, intended, reward, distance)
    reached = drift(slip.p, oracle, state, intended, stream) if slip.model == "drift" else \
        stall(slip.p, state, intended, stream)
    if reached == intended:
        return Outcome(intended, intended, reward, distance)
    moved = (reached[0] - state[0], reached[1] - state[1])
    return Outcome(intended, reached, 1.0 if reached == task.goal else 0.0, duration(moved) if moved != (0, 0) else 0.0)


def drift(p: float, oracle: CostOracle, state: State, intended: State, stream: RandomStream) -> State:
    """One draw; under p, a second picks among the neighbours of ``intended`` reachable straight from ``state``."""
    if stream.uniform() >= p:
        return intended
    options = [n for n in ((intended[0] + dx, intended[1] + dy) for dx, dy in ATOMIC_MOVES)
               if n != state and math.isfinite(oracle(state, n))]
    return options[stream.index(len(options))] if options else intended


def stall(p: float, state: State, intended: State, stream: RandomStream) -> State:
    """One draw before each of the segment's n = max(|dx|, |dy|) units; stopped before unit i, the agent is
    at the last corner of the segment it passed, corner j = floor(i g / n) of the g + 1 on it."""
    dx, dy = intended[0] - state[0], intended[1] - state[1]
    units, corners = max(abs(dx), abs(dy)), math.gcd(dx, dy)
    for i in range(units):
        if stream.uniform() < p:
            j = i * corners // units
            return state[0] + j * (dx // corners), state[1] + j * (dy // corners)
    return intended
