"""No message wedges the step protocol: every transition of its state machine, under hostile input.

The protocol (adrl/protocol/env_side.py) is, per step, a set of agents that have answered,
at a state that is running or ended, until the run is DONE. Its transitions: an answer is
refused (unknown agent, wrong episode, a past or future step, a malformed or invalid action, a
different second answer), an identical second answer is ignored, a genuine answer is recorded,
the last genuine answer executes the step, ends the episode, or ends the run, and anything after
that is refused. Answers from outside the team cannot be forged once answers are tagged
(adrl/auth.py); everything else an outsider or a confused agent can send is tried here, at
every state of real runs, and the run must finish exactly as an undisturbed one.
"""

from __future__ import annotations

import random

import pytest

from adrl.learners.config import LearnerConfig
from adrl.learners.registry import build_team_run
from adrl.protocol.env_side import EnvProtocol, Phase, RejectedInput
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
            assert EnvProtocol.offer(protocol, agent_id, obs.episode, obs.step, genuine) is None
            return
        if kind == "bad_discovery":
            # a repeat that carries a discovery: the repeat is ignored, and so is what it carries
            before = protocol.env.sets.get(obs.state)
            assert EnvProtocol.offer(protocol, agent_id, obs.episode, obs.step, genuine, [([0, 0], [1] * 9, 1)]) is None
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
        EnvProtocol.offer(protocol, who, episode, step, action)
    accepted_reasons = {reason} | ({"duplicate"} if answered else set())  # a second answer is a duplicate first
    assert refused.value.reason in accepted_reasons, (kind, refused.value)


class HostileProtocol(EnvProtocol):
    """The real protocol, with hostile messages offered before and after every genuine answer."""

    chaos: random.Random

    def offer(self, agent_id, episode, step, action, discoveries=()):  # type: ignore[no-untyped-def]
        genuine = tuple(action)
        for kind in self.chaos.sample(HOSTILE, 3):
            hostile_offer(self, kind, agent_id, genuine, answered=False)
        last = len(self._answers) == len(self.agent_ids) - 1
        result = super().offer(agent_id, episode, step, action, discoveries)
        if not last:  # the step has not moved on: hostile repeats of the answer just taken
            for kind in self.chaos.sample(HOSTILE, 3):
                hostile_offer(self, kind, agent_id, genuine, answered=True)
        return result


def run(task: str, variant: str, hostile_seed: int | None, monkeypatch: pytest.MonkeyPatch) -> list[EpisodeMetrics]:
    """A real team run through the in-process step loop; with ``hostile_seed``, through HostileProtocol."""
    from adrl.protocol import episode

    with monkeypatch.context() as patch:
        if hostile_seed is not None:
            patch.setattr(HostileProtocol, "chaos", random.Random(hostile_seed), raising=False)
            patch.setattr(episode, "EnvProtocol", HostileProtocol)
        members = [(variant, LearnerConfig(delta=0.1))] * 2
        env, agents = build_team_run(task, "box9", 60, members, seed=3, run=0)
        return episode.run_episodes(env, agents, EPISODES)


def test_after_the_run_nothing_is_taken():
    env, _ = build_team_run("box-pushing", "box9", 60, [("jal", LearnerConfig())] * 2, seed=0, run=0)
    protocol = EnvProtocol(env, ("x", "y"), 1)
    obs = protocol.start()
    while protocol.phase != Phase.DONE:
        ended = obs.terminal or obs.truncated
        action = () if ended else (0,)
        protocol.offer("x", obs.episode, obs.step, action)
        result = protocol.offer("y", obs.episode, obs.step, action)
        obs = result.observation
    with pytest.raises(RejectedInput) as late:
        protocol.offer("x", 1, 0, ())
    assert late.value.reason == "unexpected"


@pytest.mark.parametrize("task, variant", [("box-pushing", "jal-ad"), ("box-pushing", "jal"),
                                           ("box-pushing-n", "jal-ad")])
@pytest.mark.parametrize("hostile_seed", [0, 1, 2])
def test_hostile_messages_at_every_state_change_nothing(task: str, variant: str, hostile_seed: int, monkeypatch):
    assert run(task, variant, hostile_seed, monkeypatch) == run(task, variant, None, monkeypatch)
