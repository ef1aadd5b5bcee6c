"""The agent's side of the step protocol alone: its expectation, checks, reply cache and greedy phase.

adrl/protocol/agent_side.py, driven with hand-made states and a learner that logs its calls, so every
refusal can be seen to leave the learner untouched and every repeat to be answered from the cache.
"""

from __future__ import annotations

import numpy as np
import pytest

from adrl.protocol.agent_side import AgentSide
from adrl.protocol.env_side import RejectedInput
from adrl.worlds.environment import Discovery, StateObservation
from adrl.worlds.tasks import Task

TASK = Task("box-pushing", (8, 8), 2, (9, 9))


class LoggingLearner:
    """Acts (step % 3) - 1, discovers at every learn from step 2 on, logs every call."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, int]] = []
        self.where = 0

    def act(self, obs: StateObservation) -> tuple[int, ...]:
        self.calls.append(("act", obs.step))
        self.where = obs.step
        return (obs.step % 3 - 1,)

    def learn(self, joint):
        self.calls.append(("learn", self.where))
        return [Discovery(0, 0, self.where, (1, 1), ((2,), (0,)))] if self.where >= 2 else []

    def finish(self, obs: StateObservation):
        self.calls.append(("finish", obs.step))
        return []

    def greedy_component(self, state):
        self.calls.append(("greedy", state[0]))
        return (1,)


def state(episode: int, step: int, end: bool = False, greedy: bool = False, at=(1, 1)) -> StateObservation:
    return StateObservation(episode, step, at, -1.0, end, False, (), greedy)


def joint(mine: int, other: int = 0) -> tuple[tuple[int, ...], ...]:
    return ((mine,), (other,))


def side(episodes: int = 3, rollout: bool = False, events=None) -> tuple[AgentSide, LoggingLearner]:
    learner = LoggingLearner()
    return AgentSide(learner, 0, TASK, episodes, lambda episode: rollout, events=events), learner


def answer(agent: AgentSide, obs: StateObservation, previous=None):
    """Offer and cache a reply, as the node does after encoding."""
    result = agent.offer(obs, previous)
    agent.reply = repr(result).encode()
    return result


def test_an_episode_in_lockstep_learns_acts_and_finishes_in_order():
    events: list = []
    agent, learner = side(events=events)
    first = answer(agent, state(0, 0))
    assert first.component == (-1,) and first.found == [] and not first.closes
    assert agent.expected == (0, 1, False)
    mid = answer(agent, state(0, 1), joint(-1))
    assert mid.component == (0,)
    assert answer(agent, state(0, 2), joint(0)).component == (1,)
    last = answer(agent, state(0, 3, end=True), joint(1))
    assert last.component is None and last.closes and [d.step for d in last.found] == [2]
    assert learner.calls == [("act", 0), ("learn", 0), ("act", 1), ("learn", 1), ("act", 2), ("learn", 2),
                             ("finish", 3)]
    assert agent.expected == (1, 0, False) and not agent.done
    assert events == [(0, 0, "act"), (0, 1, "learn"), (0, 1, "act"), (0, 2, "learn"), (0, 2, "act"),
                      (0, 3, "learn"), (0, 3, "finish")]


def test_the_last_episode_closed_is_the_runs_end():
    agent, _ = side(episodes=1)
    answer(agent, state(0, 0))
    assert answer(agent, state(0, 1, end=True), joint(-1)).closes and agent.done


def test_a_repeated_state_gets_the_cached_reply_and_the_learner_is_not_called_again():
    agent, learner = side()
    answer(agent, state(0, 0))
    answer(agent, state(0, 1), joint(-1))
    cached, calls = agent.reply, list(learner.calls)
    assert agent.offer(state(0, 1), joint(-1)) is None
    assert agent.offer(state(0, 1), joint(-1)) is None, "every resend, not only the first"
    assert agent.reply == cached and learner.calls == calls
    assert agent.expected == (0, 2, False)
    answer(agent, state(0, 2), joint(0))  # and the lockstep goes on
    assert learner.calls[-1] == ("act", 2)


def test_a_repeat_of_an_older_state_is_refused_not_answered():
    agent, _ = side()
    answer(agent, state(0, 0))
    answer(agent, state(0, 1), joint(-1))
    with pytest.raises(RejectedInput) as refused:
        agent.offer(state(0, 0), None)
    assert refused.value.reason == "wrong_step"


@pytest.mark.parametrize("wrong", [state(0, 3), state(0, 0), state(1, 2), state(0, 2, greedy=True)],
                         ids=["future", "past", "another episode", "a rollout's"])
def test_an_unexpected_state_is_refused_and_changes_nothing(wrong):
    agent, learner = side()
    answer(agent, state(0, 0))
    answer(agent, state(0, 1), joint(-1))
    calls = list(learner.calls)
    with pytest.raises(RejectedInput, match=r"got a state for .* expected episode 0 step 2$") as refused:
        agent.offer(wrong, joint(0))
    assert refused.value.reason == "wrong_step" and learner.calls == calls and agent.expected == (0, 2, False)
    assert answer(agent, state(0, 2), joint(0)).component == (1,)


def test_the_previous_joint_action_must_hold_this_agents_component():
    agent, learner = side()
    answer(agent, state(0, 0))  # sent -1
    calls = list(learner.calls)
    for forged in (joint(1), ((-1,),), ((-1,), (0, 0))):
        with pytest.raises(RejectedInput, match=r"previous joint action .* does not hold this agent's action") as no:
            agent.offer(state(0, 1), forged)
        assert no.value.reason == "malformed" and learner.calls == calls
    assert agent.offer(state(0, 1), joint(-1)) is not None, "the real state is no repeat of the forged one"


def test_an_episodes_first_state_follows_no_component():
    agent, _ = side()
    with pytest.raises(RejectedInput, match="does not hold this agent's action None"):
        agent.offer(state(0, 0), joint(0))


def test_a_state_off_the_map_is_refused_before_its_step_is_taken():
    agent, _ = side()
    answer(agent, state(0, 0))
    with pytest.raises(RejectedInput, match=r"state \[10, 1\] is not a corner of the 9 x 9 map") as refused:
        agent.offer(state(0, 1, at=(10, 1)), joint(-1))
    assert refused.value.reason == "malformed" and agent.expected == (0, 1, False)
    assert agent.offer(state(0, 1), joint(-1)) is not None


def test_a_greedy_rollout_follows_an_episode_it_is_due_after():
    events: list = []
    agent, learner = side(episodes=1, rollout=True, events=events)
    answer(agent, state(0, 0))
    end = answer(agent, state(0, 1, end=True), joint(-1))
    assert not end.closes and not agent.done and agent.expected == (0, 2, True)
    with pytest.raises(RejectedInput, match="expected episode 0 step 2 \\(greedy rollout\\)"):
        agent.offer(state(0, 2), None)  # the same numbers, not a rollout's
    calls = len(learner.calls)
    assert answer(agent, state(0, 2, greedy=True, at=(4, 1))).component == (1,)
    assert answer(agent, state(0, 3, greedy=True, at=(5, 1))).component == (1,)
    assert agent.offer(state(0, 3, greedy=True, at=(5, 1)), None) is None, "a rollout's repeat is cached too"
    assert learner.calls[calls:] == [("greedy", 4), ("greedy", 5)], "no learning, no draw"
    done = answer(agent, state(0, 4, end=True, greedy=True))
    assert done.component is None and done.found == [] and done.closes and agent.done
    assert agent.expected == (1, 0, False)
    assert events[-4:] == [(0, 2, "greedy"), (0, 3, "greedy"), (0, 3, "repeat"), (0, 4, "greedy end")]


class FakeFast:
    """A fast path over the side's arrays: takes the expected mid-episode state, acts 1."""

    def __init__(self, agent: AgentSide, end_at: int = 99) -> None:
        self.agent, self.end_at, self.ended, self.caught = agent, end_at, False, 0

    def take(self, raw: bytes) -> bool:
        episode, step = (int(v) for v in raw.split(b","))
        expect = self.agent.expect
        if (episode, step) != (expect[0], expect[1]):
            return False
        self.ended = step >= self.end_at
        expect[1] = step + 1
        if not self.ended:
            self.agent.sent[:] = (1,)
        return True

    def answered_at(self) -> tuple[int, int]:
        return int(self.agent.expect[0]), int(self.agent.expect[1]) - 1

    def found(self) -> list:
        return []

    def caught_up(self) -> None:
        self.caught += 1


def test_the_fast_path_answers_over_the_same_expectation():
    events: list = []
    agent, learner = side(events=events)
    fast = agent.fast = FakeFast(agent, end_at=4)
    assert agent.take(b"0,0") and agent.take(b"0,1")
    agent.reply = b"fast reply"
    assert not agent.take(b"0,1"), "a repeat is not the fast path's"
    assert agent.offer(state(0, 1), joint(1)) is None and agent.reply == b"fast reply"
    assert fast.caught == 1 and learner.calls == [], "the general path found the fast path's key and component"
    with pytest.raises(RejectedInput, match="does not hold this agent's action \\(1,\\)"):
        agent.offer(state(0, 2), joint(-1))
    assert answer(agent, state(0, 2), joint(1)).component == (1,)  # general, the expectation moves on
    assert agent.take(b"0,3") and agent.take(b"0,4") and fast.ended and agent.closes
    assert agent.expected == (1, 0, False) and agent.last_key == (0, 4, False)
    assert fast.caught == 1, "an episode's end leaves the learner caught up"
    with pytest.raises(RejectedInput, match="does not hold this agent's action None"):
        agent.offer(state(1, 0), joint(1))
    assert events[:3] == [(0, 0, "act"), (0, 1, "learn"), (0, 1, "act")]
    assert events[-3:] == [(0, 4, "learn"), (0, 4, "finish"), (1, 0, "rejected malformed")]


def test_the_fast_path_is_not_asked_during_a_rollout():
    agent, _ = side(rollout=True)
    fast = agent.fast = FakeFast(agent, end_at=1)
    assert agent.take(b"0,0") and agent.take(b"0,1") and not agent.closes
    assert agent.expected == (0, 2, True)
    assert not agent.take(b"0,2"), "a rollout's numbers, but the fast path answers no rollout"
    assert isinstance(agent.expect, np.ndarray) and fast.caught == 0
