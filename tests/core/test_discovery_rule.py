"""The discovery rule (Algorithm 1, lines 16-18) on hand-made windows, with hand-computed numbers."""

from __future__ import annotations

import math

from adrl.worlds.action_sets import ActionSets
from adrl.worlds.discovery import discover_joint, discovered_value, passes_potential_test
from adrl.worlds.tasks import Task

GOAL = (10, 0)


def euclid(a, b):
    return math.dist(a, b)


def test_a_straight_move_already_in_the_set_is_not_discovered_again():
    task = Task("navigation", GOAL, 1)
    sets = ActionSets(task)
    window = ((0, 0), (1, 0), (2, 0))
    joints = (((1, 0),), ((1, 0),))
    assert discover_joint(task, sets, euclid, "all", 0.9, 0.0, window, joints) == (((2, 0),), 2.0)
    sets.add((0, 0), ((2, 0),))
    assert discover_joint(task, sets, euclid, "all", 0.9, 0.0, window, joints) is None
    # known at s1 only: the same move from another state is still new there
    assert discover_joint(task, sets, euclid, "all", 0.9, 0.0, ((0, 1), (1, 1), (2, 1)), joints) == (((2, 0),), 2.0)


def test_the_discovered_value_adds_both_rewards_and_discounts_by_the_long_move():
    # r1 + r2 + gamma^c(s1,s3) Q(s3): 1 + 2 + 0.9^2 * 10 = 11.1
    assert math.isclose(discovered_value(1.0, 2.0, 0.9, 2.0, 10.0), 11.1)
    assert math.isclose(discovered_value(-1.0, -1.0, 0.5, 3.0, 8.0), -1.0)


def test_a_goal_s3_passes_even_when_its_discount_underflows_to_zero():
    assert 0.5 ** 2000.0 == 0.0
    assert passes_potential_test(0.5, 0.0, 2000.0, math.inf, 1.0, 1.0)
    assert passes_potential_test(0.9, 0.0, 1.0, math.inf, 1.0, 1.0)


def test_a_goal_s2_never_lets_s3_pass():
    assert not passes_potential_test(0.9, 0.0, 1.0, 100.0, 1.0, math.inf)
    assert not passes_potential_test(0.9, 0.0, 1.0, math.inf, 1.0, math.inf)
    # whatever the slack: the Gymnasium worlds (adrl.envs) pass WorldOptions.delta through unchecked
    assert not passes_potential_test(0.9, -2.0, 1.0, 100.0, 1.0, math.inf)


def test_the_potential_test_uses_its_slack_delta():
    # lhs 0.9^2 * 0.5 = 0.405; rhs (1 + delta) * 0.9 * 0.4 = 0.36 (1 + delta): passes for delta < 0.125
    assert passes_potential_test(0.9, 0.1, 2.0, 0.5, 1.0, 0.4)
    assert not passes_potential_test(0.9, 0.13, 2.0, 0.5, 1.0, 0.4)
