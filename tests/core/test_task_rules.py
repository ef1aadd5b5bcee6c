"""Every registered task's compiled rules equal its readable ones, the compiled engine refuses a task that
names none, and Phi and the potential test have one definition in both engines."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numba
import numpy as np
import pytest

from adrl.errors import ConfigError
from adrl.kernels import discovery as compiled_discovery, geometry
from adrl.kernels.rules import CompiledTask, combine_rule, displacement_rule
from adrl.learners.config import LearnerConfig
from adrl.learners.registry import build_team_run
from adrl.maps import tile_map
from adrl.worlds import discovery, tasks
from adrl.worlds.tasks import TASKS, Task

COMPILED_KINDS = [kind for kind, rules in TASKS.items() if rules.compiled is not None]


@numba.njit
def _displacement(rules, joint):
    return displacement_rule(rules, joint)


@numba.njit
def _combine(rules, first, second, dx, dy, out):
    return combine_rule(rules, first, second, dx, dy, out)


def as_array(joint) -> np.ndarray:
    return np.array([c + (0,) * (2 - len(c)) for c in joint], np.int64)


def joints(task: Task) -> list[tuple]:
    """Every joint action of A0 and of A0 + A0 (components a discovery can make), per agent."""
    per_agent = []
    for agent in range(task.num_agents):
        a0 = task.initial_components(agent)
        sums = {tuple(a + b for a, b in zip(x, y, strict=True)) for x in a0 for y in a0}
        per_agent.append(sorted(set(a0) | sums))
    return list(itertools.islice(itertools.product(*per_agent), 3000))


def test_every_shipped_task_names_compiled_rules():
    assert set(COMPILED_KINDS) == {"navigation", "box-pushing", "box-pushing-n"}


@pytest.mark.parametrize("kind", COMPILED_KINDS)
def test_the_compiled_rules_of_each_registered_task_equal_its_readable_rules(kind):
    low, high = TASKS[kind].agents
    for agents in sorted({low, min(high, 3)}):
        task = Task(kind, (0, 0), agents)
        rules, all_joints = CompiledTask(kind), joints(task)
        out = np.zeros((agents, 2), np.int64)
        for joint in all_joints:
            assert tuple(_displacement(rules, as_array(joint))) == task.displacement(joint), joint
        for first, second in itertools.islice(itertools.product(all_joints, repeat=2), 4000):
            dx, dy = task.displacement(first)[0] + task.displacement(second)[0], \
                task.displacement(first)[1] + task.displacement(second)[1]
            expected = task.combine(first, second, (dx, dy))
            found = _combine(rules, as_array(first), as_array(second), dx, dy, out)
            assert found == (expected is not None), (first, second)
            if expected is not None:
                assert (out == as_array(expected)).all(), (first, second)


@pytest.fixture
def plain_task():
    """A registered task whose module names no compiled rules (navigation's rules without them)."""
    rules = tasks.register_task(dataclasses.replace(TASKS["navigation"], name="plain-navigation", compiled=None))
    yield rules
    del TASKS[rules.name]


def test_the_compiled_engine_refuses_a_task_without_compiled_rules_in_one_line(plain_task):
    members = [("sarsa-ad", LearnerConfig())]
    with pytest.raises(ConfigError) as refused:
        build_team_run("plain-navigation", "g1", 100, members, 0, 0, "compiled")
    message = str(refused.value)
    assert "\n" not in message and "'plain-navigation' has no compiled rules" in message
    assert "engine 'reference'" in message
    env, _ = build_team_run("plain-navigation", "g1", 100, members, 0, 0, "reference")
    assert env.move is None


def test_phi_and_the_potential_test_are_compiled_from_their_one_definition():
    assert geometry.potential_of.py_func is tile_map.potential
    assert compiled_discovery.potential_test.py_func is discovery.passes_potential_test
    assert compiled_discovery.window_value.py_func is discovery.discovered_value
    for (x, y), goal in itertools.product(itertools.product(range(4), repeat=2), [(0, 0), (3, 1)]):
        assert geometry.phi(x, y, *goal) == tile_map.potential((x, y), goal)
    for args in itertools.product((0.5, 0.9), (0.0, 1.0), (1.0, math.sqrt(2)), (0.25, math.inf), (1.0, 2.0),
                                  (0.2, math.inf)):
        assert compiled_discovery.potential_test(*args) == discovery.passes_potential_test(*args)
