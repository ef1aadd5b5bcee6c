"""The agent's side of the step protocol, free of ROS so it can be tested alone.

An agent answers every StepState in lockstep (docs/agent-contract.md, "The step protocol"): it
expects one (episode, step, greedy) next and refuses anything else; it checks that the state is on
the map and that the previous joint action holds its own last component; it learns from that joint
action, then acts, or at the episode's end makes its final update, or in a greedy rollout answers
with ``greedy_component`` alone; and it keeps its last reply, so a resent state gets the same answer
again and the learner's random stream never advances twice for one step.

The expectation lives in two small arrays (``expect``: episode, step, greedy; ``sent``: the
component last sent) so that a compiled fast path (``FastPath``; the agent node's is
adrl/kernels/wire.py) answers the usual plain state over the same state, checking and
moving it in place: nothing is handed back and forth. This side says what follows an episode's end,
and fills in what the fast path does not keep (the key it answered, the learner's position) only when
the general path is next.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple, Protocol

import numpy as np

from ..auth.tags import state_tag_problem
from ..worlds.environment import Discovery, StateObservation
from ..worlds.tasks import Component, JointAction, Task
from .env_side import RejectedInput
from .events import Event
from .learner import Learner

Key = tuple[int, int, bool]
"""A state's (episode, step, greedy): what the lockstep order expects next."""


class FastPath(Protocol):
    """A compiled answer over the side's ``expect`` and ``sent`` (it moves them itself when it answers)."""

    ended: bool
    """Whether the state last taken was the episode's last (its answer is the acknowledgement)."""

    def take(self, raw: bytes) -> bool:
        """Answer the StepState bytes if they are plain and pass every check, this agent's tag from the
        environment first (a run with keys: ``AgentSide.admit``'s check, compiled); False: nothing changed."""
        ...

    def answered_at(self) -> tuple[int, int]:
        """The (episode, step) of the state last taken."""
        ...

    def found(self) -> list[Discovery]:
        """What the learner discovered answering it."""
        ...

    def caught_up(self) -> None:
        """Leave the learner where the last plain answer left it (the general path calls it next)."""
        ...


class Answer(NamedTuple):
    """What the general path answers a state with (a NamedTuple: built once a step)."""

    obs: StateObservation
    component: Component | None
    """None: the episode's (or rollout's) last state, acknowledged with an empty action."""
    found: list[Discovery]
    closes: bool = False
    """This agent's last answer of the episode (after its rollout, if one follows): a checkpoint's place."""


def describe(key: Key) -> str:
    return f"episode {key[0]} step {key[1]}{' (greedy rollout)' if key[2] else ''}"


class AgentSide:
    """One agent's expectation, checks and reply cache around its learner."""

    def __init__(self, learner: Learner, index: int, task: Task, episodes: int,
                 rollout_after: Callable[[int], bool], first_episode: int = 0,
                 events: list[Event] | None = None) -> None:
        self.learner, self.index, self.task, self.episodes = learner, index, task, episodes
        self.rollout_after = rollout_after
        """Whether a greedy rollout follows an episode (greedy_due of the run's schedule)."""
        self.expect = np.array([first_episode, 0, 0], np.int64)
        """The next state's (episode, step, greedy); the fast path moves the first two in place."""
        self.sent = np.zeros(task.component_length, np.int64 if task.number is int else np.float64)
        """The component last sent (the previous joint action must hold it); the fast path writes it."""
        self._sent_none = True
        """No component was sent since the episode's last state (an episode's first state is next)."""
        self.fast: FastPath | None = None
        self.reply: bytes | None = None
        """The last answer's bytes, for a repeated state (the caller encodes and stores them)."""
        self._last_key: Key | None = None
        self._fast_last = False
        """The fast path answered last, mid-episode: the key it answered is one behind ``expect``."""
        self.closes = False
        """The fast path's last answer closed the episode."""
        self.done = False
        """The run's last episode is closed: this agent's work is over."""
        self.events = events
        self.session_key: bytes | None = None
        """With keys, the session key this agent shares with the environment (adrl/auth/tags.py): a state
        without its tag for this agent is not the environment's, or not this run's (``admit``)."""

    def admit(self, raw: bytes) -> str | None:
        """None when the StepState bytes carry this agent's tag from the environment (or the run has no keys);
        else why not (state_missing_tag, state_bad_tag): then the state is as if it never came, whatever it
        says, so a forger cannot use up the real state's (episode, step). The general path asks it first; the
        fast path (``take``) checks the same tag itself."""
        if self.session_key is None:
            return None
        problem = state_tag_problem(self.session_key, raw, self.index, self.task.num_agents)
        return None if problem is None else f"state_{problem}"

    @property
    def expected(self) -> Key:
        return int(self.expect[0]), int(self.expect[1]), bool(self.expect[2])

    @property
    def last_key(self) -> Key | None:
        """The state last answered (a repeat of it gets ``reply`` again)."""
        if self._fast_last:
            return int(self.expect[0]), int(self.expect[1]) - 1, False
        return self._last_key

    # --- the fast path ------------------------------------------------------------------------

    def take(self, raw: bytes) -> bool:
        """The fast path answers ``raw`` if it can (then its reply, or with ``found`` or at an episode's end
        the caller's encoding of it, is the answer to ``last_key``, and ``closes`` says whether it closed
        the episode); False: nothing changed, ``offer`` the parsed state."""
        fast = self.fast
        if fast is None or self.expect[2] or not fast.take(raw):
            return False
        if self.events is not None:
            self._record_fast(fast)
        if fast.ended:  # the fast path moved the step on; what follows the end is this side's to say
            episode, step = fast.answered_at()
            self._fast_last, self._last_key, self._sent_none = False, (episode, step, False), True
            self.closes = self._after_the_end(episode, step)
        else:
            self._fast_last = True
        return True

    def _record_fast(self, fast: FastPath) -> None:
        """The events of the general path's answer to the same state (one compiled call made them all)."""
        episode, step = fast.answered_at()
        events = self.events
        assert events is not None
        if step > 0:
            events.append((episode, step, "learn"))
        events.append((episode, step, "finish" if fast.ended else "act"))

    def _settle(self) -> None:
        """The general path is next after plain fast answers: its key and the learner's position, filled in."""
        if self._fast_last:
            self._last_key, self._fast_last, self._sent_none = self.last_key, False, False
            assert self.fast is not None
            self.fast.caught_up()

    # --- the general path ---------------------------------------------------------------------

    def offer(self, obs: StateObservation, previous: JointAction | None) -> Answer | None:
        """Check a parsed state and answer it; None: a repeat of the last state (answer ``reply`` again).
        RejectedInput names what is wrong (``malformed``, ``wrong_step``); the learner is then untouched."""
        self._settle()
        off_map = [why for why in map(self.task.off_map, (obs.state, *(d.state for d in obs.discoveries))) if why]
        if off_map:  # before the step is taken: a forged state must not use up the real one's (episode, step)
            self._rejected(obs, "malformed", f"StepState: state {off_map[0]}")
        key = (obs.episode, obs.step, obs.greedy)
        if key == self._last_key and self.reply is not None:
            self._record(obs, "repeat")
            return None
        if key != self.expected:
            self._rejected(obs, "wrong_step", f"got a state for {describe(key)}, expected {describe(self.expected)}")
        self._last_key = key
        if previous is not None and (self._sent_none or previous[self.index] != self._sent_component()
                                     or not self.task.contains(previous)):
            self._last_key = None
            self._rejected(obs, "malformed", f"StepState: previous joint action {previous} does not hold this "
                                             f"agent's action {None if self._sent_none else self._sent_component()}")
        if obs.greedy:
            return self._greedy(obs)
        return self._learn_and_act(obs, previous)

    def _learn_and_act(self, obs: StateObservation, previous: JointAction | None) -> Answer:
        found = self.learner.learn(previous) if previous is not None else []
        if previous is not None:
            self._record(obs, "learn")
        if not (obs.terminal or obs.truncated):  # most steps
            component = self.learner.act(obs)
            self._record(obs, "act")
            self._sent_as(component, (obs.episode, obs.step + 1, False))
            return Answer(obs, component, found)
        found = found + self.learner.finish(obs)
        self._record(obs, "finish")
        self._sent_none = True
        closes = self._after_the_end(obs.episode, obs.step)
        return Answer(obs, None, found, closes)

    def _greedy(self, obs: StateObservation) -> Answer:
        """A rollout of the learned policy: no learning, no discoveries."""
        if obs.terminal or obs.truncated:
            self._record(obs, "greedy end")
            self._sent_none = True
            self._move((obs.episode + 1, 0, False))
            return Answer(obs, None, [], self._closing(obs.episode))
        component = self.learner.greedy_component(obs.state)
        self._record(obs, "greedy")
        self._sent_as(component, (obs.episode, obs.step + 1, True))
        return Answer(obs, component, [])

    # --- internals -----------------------------------------------------------------------------

    def _after_the_end(self, episode: int, step: int) -> bool:
        """The episode's last state is answered: expect the greedy rollout that follows it, if one does, or
        the next episode's first state; True when this answer closes the episode (no rollout follows)."""
        rollout = self.rollout_after(episode)
        self._move((episode, step + 1, True) if rollout else (episode + 1, 0, False))
        return False if rollout else self._closing(episode)

    def _closing(self, episode: int) -> bool:
        self.done = episode + 1 >= self.episodes
        return True

    def _sent_as(self, component: Component, next_key: Key) -> None:
        self.sent[:] = component
        self._sent_none = False
        self._move(next_key)

    def _move(self, key: Key) -> None:
        self.expect[0], self.expect[1], self.expect[2] = key[0], key[1], key[2]

    def _sent_component(self) -> Component:
        return self.task.component_of(self.sent.tolist())  # type: ignore[arg-type]

    def _rejected(self, obs: StateObservation, reason: str, detail: str) -> None:
        self._record(obs, f"rejected {reason}")
        raise RejectedInput(reason, detail)

    def _record(self, obs: StateObservation, what: str) -> None:
        if self.events is not None:
            self.events.append((obs.episode, obs.step, what))
