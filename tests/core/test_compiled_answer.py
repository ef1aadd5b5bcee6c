"""The agent's compiled usual step answers exactly as the general path does, and takes nothing odd."""

from __future__ import annotations

import copy
import math
import struct

import numpy as np
import pytest

from adrl.auth import agent_key
from adrl.cdr_layouts import cdr_offsets, plain_state_fields
from adrl.geometry import CostOracle
from adrl.kernels.agent import CompiledLearner
from adrl.kernels.wire import CompiledAnswer
from adrl.learners.config import LearnerConfig
from adrl.learners.registry import build_learner
from adrl.maps import parse_map, resolve_map
from adrl.messages import Wire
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


@pytest.mark.parametrize("kind, agents, spec, map_spec, q_init", [
    ("box-pushing", 2, "jal-ad@0.1", "box9", "state"),
    ("box-pushing", 2, "jal", "box9", "backup"),
    ("box-pushing-n", 3, "jal-ad@0.1", "next-to-goal", "state"),
    ("box-pushing", 2, "independent", "box9", "state"),
])
def test_the_compiled_step_answers_as_the_general_path(kind, agents, spec, map_spec, q_init):
    """Twin teams on the same states: one answers through the general calls (learn, act, finish, the wire's
    encoder), the other through CompiledAnswer wherever it takes the state; every answer, discovery and
    table entry is the same, and it takes every plain state, an episode's first and last included."""
    tile_map = parse_map(NEXT_TO_GOAL, "next-to-goal") if map_spec == "next-to-goal" else resolve_map(map_spec)
    task = Task(kind, tile_map.goal, agents, (tile_map.width, tile_map.height))
    env = Environment(tile_map, task, 200)
    ids = AGENTS[:agents]
    general, compiled = team(task, tile_map, spec, 3, q_init), team(task, tile_map, spec, 3, q_init)
    keys = [agent_key(bytes(32), a) for a in ids]
    answers = [CompiledAnswer(learner, ids[i], keys[i]) for i, learner in enumerate(compiled)]
    for answer in answers:
        answer.arm(0, 0, None)  # as the node arms it when it starts
    wire, taken, plain, firsts, ends, found_at_end = Wire(), 0, 0, 0, 0, 0
    for _ in range(12):
        obs, previous, sent = env.reset(), None, [None] * agents
        answered_since_arm = [False] * agents
        while True:
            raw = padded(wire.state(obs, previous, ids))
            ended = obs.terminal or obs.truncated
            components, reported = [], []
            for i in range(agents):
                found = general[i].learn(previous) if previous is not None else []
                if ended:
                    found += general[i].finish(obs)
                if obs.discoveries:  # the general path, as the agent node takes it: handed over first
                    assert not answers[i].take(raw)
                    handed = answers[i].disarm()
                    assert handed == (((obs.episode, obs.step), sent[i]) if answered_since_arm[i] else None)
                    assert (compiled[i].learn(previous) if previous is not None else []) + (
                        compiled[i].finish(obs) if ended else []) == found
                    if ended:
                        answers[i].arm(obs.episode + 1, 0, None)  # the next episode's first state
                        reported += found
                        continue
                    component = general[i].act(obs)
                    assert compiled[i].act(obs) == component
                    answers[i].arm(obs.episode, obs.step + 1, component)  # as the node arms it after its act
                    answered_since_arm[i] = False
                else:
                    component = general[i].act(obs) if not ended else None
                    plain += 1
                    firsts += previous is None
                    ends += ended
                    taken += answers[i].take(raw)
                    answered_since_arm[i] = True
                    assert answers[i].ended == ended and answers[i].armed == (not ended)
                    assert answers[i].found() == found and answers[i].answered_at() == (obs.episode, obs.step)
                    if not found:
                        assert answers[i].reply() == wire.answer(ids[i], obs, component, found, ids, keys[i])
                    if ended:  # it disarmed itself: the node arms it for what comes next
                        found_at_end += bool(found)
                        answers[i].arm(obs.episode + 1, 0, None)
                        reported += found
                        continue
                    assert answers[i].component == component
                sent[i] = component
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
    assert (found_at_end > 0) == spec.startswith("jal-ad"), "the last states' discoveries are compared too"
    for a, b in zip(general, compiled, strict=False):
        assert all(np.array_equal(x, y) for x, y in zip(a.__getstate__()["learners"], b.__getstate__()["learners"], strict=False))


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
    answer = CompiledAnswer(learner, "x", None)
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
    for why, (raw, episode, step, sent) in odd.items():
        answer.arm(episode, step, sent)
        assert not answer.take(raw), why
        assert answer.disarm() is None, why  # nothing answered: the caller's expectation stands
    after = learner.__getstate__()["learners"]
    assert all(np.array_equal(x, y) for x, y in zip(before, after, strict=False)), "a state not taken changed the learner"
    answer.arm(0, 1, component)
    assert answer.take(padded(wire.state(good, (component, (0,)), AGENTS[:2])))
    assert answer.answer.tobytes() == wire.answer("x", good, answer.component, [], AGENTS[:2])


def test_only_an_episodes_first_state_follows_no_component():
    tile_map = resolve_map("box9")
    task = Task("box-pushing", tile_map.goal, 2, (tile_map.width, tile_map.height))
    answer = CompiledAnswer(team(task, tile_map, "jal", 0, "state")[0], "x", None)
    with pytest.raises(ValueError, match="only an episode's first state"):
        answer.arm(3, 4, None)
    with pytest.raises(ValueError, match="only an episode's first state"):
        answer.arm(3, 0, (1,))
