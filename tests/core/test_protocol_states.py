"""No message wedges the step protocol: every transition of its state machine, under hostile input.

The protocol (adrl/runtime/env_protocol.py) is, per step, a set of agents that have answered,
at a state that is running or ended, until the run is DONE. Its transitions: an answer is
refused (unknown agent, wrong episode, a past or future step, a malformed or invalid action, a
different second answer), an identical second answer is ignored, a genuine answer is recorded,
the last genuine answer executes the step, ends the episode, or ends the run, and anything after
that is refused. Answers from outside the team cannot be forged once answers are tagged
(adrl/runtime/auth.py); everything else an outsider or a confused agent can send is tried here, at
every state of real runs, and the run must finish exactly as an undisturbed one.
"""

from __future__ import annotations

import random

import pytest

from adrl.learners.config import LearnerConfig
from adrl.experiments.runner import build_team_run
from adrl.runtime.env_protocol import EnvProtocol, Phase, RejectedInput
from adrl.worlds.environment import EpisodeMetrics

EPISODES = 4
HOSTILE = ("unknown_agent", "next_episode", "past_step", "future_step", "wrong_length", "invalid_action",
           "different_duplicate", "identical_duplicate", "bad_discovery")


def hostile_offer(protocol: EnvProtocol, kind: str, agent_id: str, genuine: tuple[int, ...], answered: bool) -> None:
    """One hostile message of ``kind``; it must leave no trace (refused, or ignored for an identical repeat)."""
    obs = protocol.observation
    assert obs is not None
    ended = obs.terminal or obs.truncated
    length = 0 if ended else protocol.env.task.component_length
    offers = {
        "unknown_agent": ("mallory", obs.episode, obs.step, genuine, "unknown_agent"),
        "next_episode": (agent_id, obs.episode + 1, 0, genuine, "wrong_step"),
        "past_step": (agent_id, obs.episode, obs.step - 1, genuine, "wrong_step"),
        "future_step": (agent_id, obs.episode, obs.step + 1, genuine, "wrong_step"),
        "wrong_length": (agent_id, obs.episode, obs.step, (1,) * (length + 1), "malformed"),
        "invalid_action": (agent_id, obs.episode, obs.step, (9,) * length, "invalid_action"),
    }
    if kind in ("different_duplicate", "identical_duplicate", "bad_discovery"):
        if not answered:
            return
        if kind == "identical_duplicate":
            assert protocol.offer(agent_id, obs.episode, obs.step, genuine) is None
            return
        if kind == "bad_discovery":
            # a repeat that carries a discovery: the repeat is ignored, and so is what it carries
            before = protocol.env.sets.get(obs.state)
            assert protocol.offer(agent_id, obs.episode, obs.step, genuine, [([0, 0], [1] * 9, 1)]) is None
            protocol.take_dropped()
            assert protocol.env.sets.get(obs.state) == before
            return
        if ended:
            return  # the only answer at an episode's end is the empty one
        other = tuple(v + 1 for v in genuine)
        offers[kind] = (agent_id, obs.episode, obs.step, other, "duplicate")
    if kind == "invalid_action" and ended:
        return
    if kind == "past_step" and obs.step == 0:
        return
    who, episode, step, action, reason = offers[kind]
    with pytest.raises(RejectedInput) as refused:
        protocol.offer(who, episode, step, action)
    accepted_reasons = {reason} | ({"duplicate"} if answered else set())  # a second answer is a duplicate first
    assert refused.value.reason in accepted_reasons, (kind, refused.value)


def run(task: str, variant: str, hostile_seed: int | None) -> list[EpisodeMetrics]:
    """A real team run through the protocol; with ``hostile_seed``, hostile messages come before and
    after every genuine answer, in a random order of kinds."""
    members = [(variant, LearnerConfig(delta=0.1))] * 2
    env, agents = build_team_run(task, "box9", 60, members, seed=3, run=0)
    ids = ("x", "y")
    protocol = EnvProtocol(env, ids, EPISODES)
    chaos = random.Random(hostile_seed)
    finished: list[EpisodeMetrics] = []
    obs, joint = protocol.start(), None
    while obs is not None:
        ended = obs.terminal or obs.truncated
        result = None
        for i, (agent_id, agent) in enumerate(zip(ids, agents)):
            found = agent.learn(joint) if joint is not None else []
            component = None
            if ended:
                found = found + agent.finish(obs)
            else:
                component = agent.act(obs)
            genuine = tuple(component or ())
            if hostile_seed is not None:
                for kind in chaos.sample(HOSTILE, 3):
                    hostile_offer(protocol, kind, agent_id, genuine, answered=False)
            result = protocol.offer(agent_id, obs.episode, obs.step, genuine, [
                (d.state, [v for c in d.joint for v in c], len(d.joint[0])) for d in found])
            assert not protocol.take_dropped()
            if hostile_seed is not None and i < len(ids) - 1:
                for kind in chaos.sample(HOSTILE, 3):
                    hostile_offer(protocol, kind, agent_id, genuine, answered=True)
        assert result is not None
        if result.finished is not None:
            finished.append(result.finished)
        obs, joint = result.observation, result.joint
    assert protocol.phase == Phase.DONE
    with pytest.raises(RejectedInput) as late:
        protocol.offer("x", EPISODES, 0, ())
    assert late.value.reason == "unexpected", "after the run, nothing is taken"
    return finished


@pytest.mark.parametrize("task, variant", [("box-pushing", "jal-ad"), ("box-pushing", "jal"),
                                           ("box-pushing-n", "jal-ad")])
@pytest.mark.parametrize("hostile_seed", [0, 1, 2])
def test_hostile_messages_at_every_state_change_nothing(task: str, variant: str, hostile_seed: int):
    assert run(task, variant, hostile_seed) == run(task, variant, None)
