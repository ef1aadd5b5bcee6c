"""The environment's side over time, alone: when it resends, when a refusal is a disagreement, when a
silence stops the run (adrl/protocol/env_policy.py; the nodes' runs: tests/ros/test_teams.py, test_faults.py)."""

from __future__ import annotations

import pytest

from adrl.maps import shipped_map
from adrl.protocol.env_policy import DISAGREE_AFTER, EnvPolicy
from adrl.protocol.env_side import EnvProtocol, RejectedInput
from adrl.worlds.environment import Environment
from adrl.worlds.tasks import Task


def policy(step_timeout: float = 0.0) -> EnvPolicy:
    tile_map = shipped_map("box9")
    protocol = EnvProtocol(Environment(tile_map, Task("box-pushing-n", tile_map.goal, 2), max_decisions=100),
                           ("a", "b"), episodes=3)
    protocol.start()
    return EnvPolicy(protocol, resend_period=1.0, peer_timeout=10.0, step_timeout=step_timeout)


def invalid(watch: EnvPolicy) -> RejectedInput:
    with pytest.raises(RejectedInput) as refused:
        watch.protocol.offer("a", 0, 0, [2, 0])
    return refused.value


def test_a_resend_is_due_a_resend_period_after_the_last_send():
    watch = policy()
    assert not watch.resend_due(5.0), "nothing sent yet"
    watch.sent(5.0)
    assert not watch.resend_due(6.0) and watch.resend_due(6.01)
    watch.sent(6.01)  # the resend itself starts the next period
    assert not watch.resend_due(7.0) and watch.resend_due(7.02)
    assert watch.resends_of(watch.protocol.observation) == 2


def test_an_invalid_action_is_a_disagreement_only_after_two_resends_of_its_step():
    watch = policy()
    before = watch.protocol.observation
    err = invalid(watch)
    assert err.reason == "invalid_action"
    watch.sent(0.0)
    for resends in range(DISAGREE_AFTER):
        assert watch.disagreement(err, before) is None, f"after {resends} resends: counted, the run waits"
        assert watch.resend_due(1.5 * (resends + 1))
        watch.sent(1.5 * (resends + 1))
    assert watch.disagreement(err, before) == f"an agent and the environment disagree about its action set: {err}"
    assert watch.disagreement(RejectedInput("wrong_step", "late"), before) is None, "only an invalid action"
    assert watch.disagreement(err, None) is None
    # the resends of another step do not count for this one
    assert watch.disagreement(err, before._replace(step=before.step + 1)) is None


def test_a_silence_is_noticed_when_it_ends_and_stops_the_run_beyond_the_timeout():
    watch = policy()
    watch.asked(100.0)
    assert watch.silence_stop({"a": "host-a"}, 101.5) is None  # noticed: both silent 1.5 s
    assert watch.heard("a", "host-a", 102.0) == ("agent 'a' on host-a was silent for 2.0 s; the run goes on",
                                                 "longest 2.0 s of 1 (on host-a)")
    assert watch.heard("a", "host-a", 102.1) is None
    watch.protocol.offer("a", 0, 0, [0, 0])  # a has answered: only b is waited for
    watch.sent(105.0)  # a resend: b's silence still counts from the state's first send
    stop = watch.silence_stop({"a": "host-a"}, 110.5)
    assert stop is not None and (stop.agent_id, stop.host, stop.silent, stop.restartable) == (
        "b", "an unknown host", 10.5, False)
    assert stop.failure == "agent 'b' on an unknown host has been silent for 10.5 s (peer_timeout 10.0 s): the run stops"


def test_with_a_step_timeout_a_silence_ends_the_run_for_its_launcher_to_restart():
    watch = policy(step_timeout=3.0)
    watch.asked(0.0)
    assert watch.silence_stop({}, 2.9) is None
    stop = watch.silence_stop({"a": "h"}, 3.5)
    assert stop is not None and stop.restartable and (stop.agent_id, stop.host, stop.silent) == ("a", "h", 3.5)
    assert stop.failure == ("agent 'a' on h has been silent for 3.5 s (step_timeout 3.0 s): the run stops (its "
                            "launcher may restart it)")


def test_resends_are_counted_per_step():
    """A step never resent has none; the resends of one step do not carry over to the next."""
    watch = policy()
    first = watch.protocol.observation
    assert watch.resends_of(first) == 0
    watch.sent(0.0)
    assert watch.resend_due(1.5)
    watch.sent(1.5)
    watch.protocol.offer("a", 0, 0, [0, 0])
    watch.protocol.offer("b", 0, 0, [0, 0])  # the step is answered: the next state goes out
    after = watch.protocol.observation
    assert (after.episode, after.step) != (first.episode, first.step)
    assert watch.resends_of(after) == 0
    assert watch.resend_due(3.0)
    assert watch.resends_of(after) == 1 and watch.resends_of(first) == 0
