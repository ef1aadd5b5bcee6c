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


# --- the agents' side: hostile states at every state ----------------------------------------------------------

AGENT_IDS = ("x", "y")
SESSION_KEYS = [bytes([1]) * 32, bytes([2]) * 32]
"""Each agent's session key with the environment (adrl/auth/tags.py), as registration leaves them."""


def deliver(side, raw: bytes, wire):  # type: ignore[no-untyped-def]
    """What the agent node does with StepState bytes (adrl_agent_node/agent_node.py, state_callback) when its
    learner has no fast path: the tag, then the parsed state offered; an Answer, None (a repeat: the reply
    again) or the reason it was refused. (The fast path checks the tag itself: tests/core/test_compiled_answer.py.)"""
    from adrl.errors import ProtocolError

    assert not side.take(raw), "reference learners: no fast path"
    problem = side.admit(raw)
    if problem is not None:
        return problem
    try:
        obs, previous = wire.observation(raw, AGENT_IDS, 2)
        return side.offer(obs, previous)
    except RejectedInput as err:
        return err.reason
    except ProtocolError:
        return "malformed"


def hostile_states(raw: bytes, obs, previous, index: int, earlier: list[bytes], wire, chaos: random.Random
                   ) -> list[tuple[str, bytes]]:
    """States a forger on the domain (holding agent ``1 - index``'s keys) or a replayer can send agent ``index``
    before the real ``raw``: false contents under tags it can make, and this run's earlier states as they were
    sent (valid tags: the environment's own)."""
    from adrl.worlds.environment import Discovery

    other = SESSION_KEYS[1 - index]
    false_reward = obs._replace(reward=obs.reward + 100.0)
    false_found = obs._replace(discoveries=(Discovery(0, obs.episode, obs.step, (2, 2), ((1,), (-1,))),))
    false_joint = ((1,), (1,)) if previous is not None else None
    forged = [
        ("false reward, untagged", wire.state(false_reward, previous, AGENT_IDS)),
        ("false reward, the other agent's key", wire.state(false_reward, previous, AGENT_IDS, [other, other])),
        ("false joint action, tags swapped", wire.state(obs, false_joint, AGENT_IDS, SESSION_KEYS[::-1])),
        ("false discoveries, another run's keys", wire.state(false_found, previous, AGENT_IDS,
                                                             [bytes([9]) * 32, bytes([8]) * 32])),
        ("the real state, its tags cut", raw[:-7]),
        ("the real state, a byte changed", raw[:12] + bytes([raw[12] ^ 1]) + raw[13:]),
        ("the real state, tags zeroed", raw[:-64] + bytes(64)),
    ]
    replays = [("an earlier state of this run", state) for state in chaos.sample(earlier, min(3, len(earlier)))]
    return forged + replays


def wired_run(task: str, variant: str, hostile_seed: int | None, greedy_every: int = 2) -> list[EpisodeMetrics]:
    """A real team run whose every state and answer goes through the wire and the agents' sides, tagged as a
    launched run's; with ``hostile_seed``, hostile states go to each agent before every real one, and each
    must be refused, or answered as a repeat of the state last answered (the same reply: nothing learnt)."""
    from adrl.messages import Wire
    from adrl.protocol.agent_side import AgentSide
    from adrl.worlds.greedy import greedy_due

    env, agents = build_team_run(task, "box9", 60, [(variant, LearnerConfig(delta=0.1))] * 2, seed=3, run=0)
    rollout = lambda episode: greedy_due(episode, EPISODES, greedy_every)  # noqa: E731
    protocol = EnvProtocol(env, AGENT_IDS, EPISODES, rollout)
    sides = [AgentSide(agent, i, env.task, EPISODES, rollout) for i, agent in enumerate(agents)]
    for side, key in zip(sides, SESSION_KEYS, strict=True):
        side.session_key = key
    wire, chaos, earlier, finished = Wire(), random.Random(hostile_seed), [], []
    obs, previous = protocol.start(), None
    while obs is not None:
        raw = wire.state(obs, previous, AGENT_IDS, SESSION_KEYS)
        result = None
        for i, side in enumerate(sides):
            if hostile_seed is not None:
                for what, hostile in hostile_states(raw, obs, previous, i, earlier, wire, chaos):
                    got = deliver(side, hostile, wire)
                    assert got is None or isinstance(got, str), (what, got)
            answer = deliver(side, raw, wire)
            assert answer is not None and not isinstance(answer, str), answer
            sent = wire.answer(AGENT_IDS[i], answer.obs, answer.component, answer.found, AGENT_IDS, SESSION_KEYS[i])
            result = protocol.offer(*wire.answer_fields(sent))
        earlier.append(raw)
        assert result is not None
        if result.finished is not None:
            finished.append(result.finished)
        obs, previous = result.observation, result.joint
    return finished


@pytest.mark.parametrize("task, variant", [("box-pushing", "jal-ad"), ("box-pushing-n", "jal-ad")])
@pytest.mark.parametrize("hostile_seed", [0, 1])
def test_hostile_states_at_every_state_change_nothing_an_agent_learns(task: str, variant: str, hostile_seed: int,
                                                                      monkeypatch):
    """Forged states (false rewards, joint actions and discoveries, under every tag a forger can make) and this
    run's earlier states replayed, sent to each agent before every real state: the run is the undisturbed one,
    through the wire and the agents' sides, and the in-process one."""
    undisturbed = wired_run(task, variant, None)
    assert wired_run(task, variant, hostile_seed) == undisturbed
    assert wired_run(task, variant, None, greedy_every=0) == run(task, variant, None, monkeypatch)
