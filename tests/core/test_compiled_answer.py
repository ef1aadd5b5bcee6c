"""The agent's compiled usual step answers exactly as the general path does, and takes nothing odd."""

from __future__ import annotations

import copy
import math
import struct

import numpy as np
import pytest

from adrl.cdr_layouts import cdr_offsets, plain_state_fields
from adrl.geometry import CostOracle
from adrl.kernels.agent import CompiledLearner
from adrl.kernels.wire import CompiledAnswer
from adrl.learners.config import LearnerConfig
from adrl.learners.registry import build_learner
from adrl.maps import parse_map, resolve_map
from adrl.messages import Wire
from adrl.protocol.agent_side import AgentSide
from adrl.rng import stream_for
from adrl.worlds.environment import Environment, StateObservation
from adrl.worlds.tasks import Task

AGENTS = ("x", "y", "z")
NEXT_TO_GOAL = """\
name: next-to-goal
start: 0 0
goal: 6 6
grid:
......
....#.
......
.#..#.
......
......
"""
"""Obstacles next to the goal's tile: blocked pushes and discoveries around it."""


def padded(raw: bytes) -> bytes:
    """As DDS delivers it to another process."""
    return raw + bytes(-len(raw) % 4)


def team(task: Task, tile_map, spec: str, seed: int, q_init: str) -> list[CompiledLearner]:
    base = LearnerConfig(alpha=0.25, gamma=0.9, epsilon=0.1, delta=0.1, q_init=q_init)
    learners = [build_learner(spec, task, i, base, CostOracle(tile_map), stream_for(seed, 0, i, task.num_agents),
                              "compiled") for i in range(task.num_agents)]
    assert all(isinstance(learner, CompiledLearner) for learner in learners)
    return learners


def sides(learners: list[CompiledLearner], ids, keys) -> list[AgentSide]:
    """Each learner's side of the step protocol with the compiled answer as its fast path, as the node has it."""
    out = []
    for i, learner in enumerate(learners):
        side = AgentSide(learner, i, learner.task, 10**6, lambda episode: False)
        side.fast = CompiledAnswer(learner, ids[i], keys[i], side.expect, side.sent)
        side.session_key = keys[i]  # as the node has it once registered (adrl_agent_node/joining.py)
        out.append(side)
    return out


@pytest.mark.parametrize("kind, agents, spec, map_spec, q_init", [
    ("box-pushing", 2, "jal-ad@0.1", "box9", "state"),
    ("box-pushing", 2, "jal", "box9", "backup"),
    ("box-pushing-n", 3, "jal-ad@0.1", "next-to-goal", "state"),
    ("box-pushing", 2, "independent", "box9", "state"),
])
def test_the_compiled_step_answers_as_the_general_path(kind, agents, spec, map_spec, q_init):
    """Twin teams on the same states: one answers through the general calls (learn, act, finish, the wire's
    encoder), the other through its agent's side, whose fast path (CompiledAnswer) takes every plain state,
    an episode's first and last included, and whose general path takes the rest over the same expectation;
    every answer, discovery and table entry is the same."""
    tile_map = parse_map(NEXT_TO_GOAL, "next-to-goal") if map_spec == "next-to-goal" else resolve_map(map_spec)
    task = Task(kind, tile_map.goal, agents, (tile_map.width, tile_map.height))
    env = Environment(tile_map, task, 200)
    ids = AGENTS[:agents]
    general, compiled = team(task, tile_map, spec, 3, q_init), team(task, tile_map, spec, 3, q_init)
    keys = [bytes([i + 1]) * 32 for i in range(len(ids))]  # each agent's session key
    agent_sides = sides(compiled, ids, keys)
    wire, taken, plain, firsts, ends, found_at_end, general_path = Wire(), 0, 0, 0, 0, 0, 0
    for _ in range(12):
        obs, previous = env.reset(), None
        while True:
            raw = padded(wire.state(obs, previous, ids, keys))
            ended = obs.terminal or obs.truncated
            components, reported = [], []
            for i, side in enumerate(agent_sides):
                found = general[i].learn(previous) if previous is not None else []
                if ended:
                    found += general[i].finish(obs)
                component = general[i].act(obs) if not ended else None
                expected = wire.answer(ids[i], obs, component, found, ids, keys[i])
                if obs.discoveries:  # relayed discoveries: the general path, over the same expectation
                    assert not side.take(raw)
                    answer = side.offer(*wire.observation(raw, ids, agents))
                    assert answer is not None and (answer.component, answer.found) == (component, found)
                    general_path += 1
                else:
                    plain += 1
                    firsts += previous is None
                    ends += ended
                    taken += side.take(raw)
                    fast = side.fast
                    assert fast.ended == ended and fast.found() == found
                    assert side.last_key == (obs.episode, obs.step, False)
                    if not found:
                        assert fast.reply() == expected
                    if not ended:
                        assert fast.component == component
                    found_at_end += ended and bool(found)
                side.reply = expected
                assert side.expected == ((obs.episode + 1, 0, False) if ended else (obs.episode, obs.step + 1, False))
                components.append(component)
                reported += found
            if reported:
                env.report(reported)
            if ended:
                env.end_episode()
                break
            previous = tuple(components)
            obs = env.step(previous)
    assert plain > 100 and taken == plain and firsts >= 10 and ends >= 10
    assert (general_path > 0) == spec.startswith("jal-ad"), "states with relays go the general way"
    assert (found_at_end > 0) == spec.startswith("jal-ad"), "the last states' discoveries are compared too"
    for a, b in zip(general, compiled, strict=False):
        assert all(np.array_equal(x, y) for x, y in zip(a.__getstate__()["learners"], b.__getstate__()["learners"], strict=False))


def test_a_resent_state_after_a_compiled_answer_gets_the_cached_reply():
    """The general path finds the key the fast path answered and its component: a repeat is answered from the
    cache without touching the learner, and the next state goes through the fast path again."""
    tile_map = resolve_map("box9")
    task = Task("box-pushing", tile_map.goal, 2, (tile_map.width, tile_map.height))
    (side, _) = sides(team(task, tile_map, "jal-ad@0.1", 0, "state"), AGENTS[:2], [None, None])
    wire = Wire()
    first = StateObservation(0, 0, tile_map.start, 0.0, False, False, ())
    assert side.take(padded(wire.state(first, None, AGENTS[:2])))
    side.reply = side.fast.reply()
    component = side.fast.component
    second = first._replace(step=1, reward=-1.0)
    raw = padded(wire.state(second, (component, (0,)), AGENTS[:2]))
    assert side.take(raw)
    side.reply, before = side.fast.reply(), copy.deepcopy(side.learner.__getstate__()["learners"])
    assert not side.take(raw), "a repeat is not the fast path's"
    assert side.offer(*wire.observation(raw, AGENTS[:2], 2)) is None
    assert all(np.array_equal(x, y) for x, y in zip(before, side.learner.__getstate__()["learners"], strict=False))
    third = second._replace(step=2)
    assert side.take(padded(wire.state(third, (side.fast.component, (0,)), AGENTS[:2])))


def not_finite(raw: bytes) -> bytes:
    at = cdr_offsets(plain_state_fields(2))[10]  # the reward
    return raw[:at] + struct.pack("<d", math.nan) + raw[at + 8:]


def not_a_bool(raw: bytes) -> bytes:
    at = cdr_offsets(plain_state_fields(2))[11]  # the terminal flag
    return raw[:at] + b"\x02" + raw[at + 1:]


def test_odd_states_are_left_to_the_general_path_and_change_nothing():
    tile_map = resolve_map("box9")
    task = Task("box-pushing", tile_map.goal, 2, (tile_map.width, tile_map.height))
    (learner, _) = team(task, tile_map, "jal-ad@0.1", 0, "state")
    wire = Wire()
    component = learner.act(StateObservation(0, 0, tile_map.start, 0.0, False, False, ()))
    expect, sent = np.zeros(3, np.int64), np.zeros(1, np.int64)
    answer = CompiledAnswer(learner, "x", None, expect, sent)
    good = StateObservation(0, 1, tile_map.start, -1.0, False, False, ())
    before = copy.deepcopy(learner.__getstate__()["learners"])
    other = ((component[0] + 1) % 3,)
    odd = {
        "wrong step": (padded(wire.state(good, (component, (0,)), AGENTS[:2])), 0, 2, component),
        "another agent's component as this one's": (padded(wire.state(good, (other, (0,)), AGENTS[:2])), 0, 1,
                                                    component),
        "off the map": (padded(wire.state(good._replace(state=(99, 1)), (component, (0,)), AGENTS[:2])), 0, 1,
                        component),
        "a terminal flag that is not a bool": (not_a_bool(padded(wire.state(good, (component, (0,)), AGENTS[:2]))),
                                               0, 1, component),
        "an episode that ends at its first state": (padded(wire.state(good._replace(step=0, terminal=True), None,
                                                                      AGENTS[:2])), 0, 0, None),
        "a greedy rollout's": (padded(wire.state(good._replace(greedy=True), None, AGENTS[:2])), 0, 1, component),
        "not finite": (not_finite(padded(wire.state(good, (component, (0,)), AGENTS[:2]))), 0, 1, component),
        "truncated bytes": (padded(wire.state(good, (component, (0,)), AGENTS[:2]))[:40], 0, 1, component),
        "more than padding": (wire.state(good, (component, (0,)), AGENTS[:2]) + bytes(7), 0, 1, component),
        "a mid-episode state without its joint action": (padded(wire.state(good, None, AGENTS[:2])), 0, 1,
                                                         component),
        "a first state with a joint action": (padded(wire.state(good._replace(step=0), (component, (0,)),
                                                                AGENTS[:2])), 0, 0, None),
        "a first state of another episode": (padded(wire.state(good._replace(episode=1, step=0), None,
                                                               AGENTS[:2])), 0, 0, None),
    }
    for why, (raw, episode, step, last) in odd.items():
        expect[:], sent[:] = (episode, step, 0), last if last is not None else 0
        assert not answer.take(raw), why
        assert list(expect) == [episode, step, 0] and list(sent) == list(last or (0,)), why  # nothing moved
    after = learner.__getstate__()["learners"]
    assert all(np.array_equal(x, y) for x, y in zip(before, after, strict=False)), "a state not taken changed the learner"
    expect[:], sent[:] = (0, 1, 0), component
    assert answer.take(padded(wire.state(good, (component, (0,)), AGENTS[:2])))
    assert answer.answer.tobytes() == wire.answer("x", good, answer.component, [], AGENTS[:2])


def test_the_compiled_step_takes_only_a_state_with_this_agents_tag_from_the_environment():
    """A run with keys: the fast path checks the state's tag for this agent (adrl/auth/tags.py) before anything
    else. Without it, with another agent's, another run's, or the bytes changed, nothing is taken or learnt
    (the general path then refuses it by name), and the real state is taken after them."""
    from adrl.auth import state_tag_problem

    tile_map = resolve_map("box9")
    task = Task("box-pushing", tile_map.goal, 2, (tile_map.width, tile_map.height))
    keys = [bytes([1]) * 32, bytes([2]) * 32]
    (x, y) = sides(team(task, tile_map, "jal-ad@0.1", 0, "state"), AGENTS[:2], keys)
    wire = Wire()
    first = StateObservation(0, 0, tile_map.start, 0.0, False, False, ())
    real = wire.state(first, None, AGENTS[:2], keys)

    def forged(index: int) -> dict[str, bytes]:
        other = keys[1 - index]
        return {
            "untagged": wire.state(first, None, AGENTS[:2]),
            "the other agent's key in both places": wire.state(first, None, AGENTS[:2], [other, other]),
            "the tags swapped": wire.state(first, None, AGENTS[:2], keys[::-1]),
            "another run's keys": wire.state(first, None, AGENTS[:2], [bytes([9]) * 32, bytes([8]) * 32]),
            "a false reward, made-up tags": wire.state(first._replace(reward=5.0), None, AGENTS[:2], [bytes(32)] * 2),
            "a byte changed": real[:20] + bytes([real[20] ^ 1]) + real[21:],
            "zeroed tags": real[:-64] + bytes(64),
        }

    for side, index in ((x, 0), (y, 1)):
        before = copy.deepcopy(side.learner.__getstate__()["learners"])
        for what, raw in forged(index).items():
            assert not side.take(raw), (index, what)
            assert side.admit(raw) in ("state_bad_tag", "state_missing_tag"), (index, what)
            assert side.expected == (0, 0, False)
        assert all(np.array_equal(a, b) for a, b in zip(before, side.learner.__getstate__()["learners"], strict=True))
        assert state_tag_problem(keys[index], real, index, 2) is None and side.take(real), index
        assert side.expected == (0, 1, False)
