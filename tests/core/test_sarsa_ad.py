"""Algorithm 1 (Sarsa-AD), pinned line by line on hand-made trajectories."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adrl.errors import ConfigError
from adrl.learners.config import LearnerConfig
from adrl.learners.jal import JointActionLearner
from adrl.maps import TileMap, potential
from adrl.rng import RandomStream
from adrl.worlds.discovery import discovered_value, passes_potential_test
from adrl.worlds.environment import Environment
from adrl.worlds.tasks import Task

GAMMA, ALPHA = 0.9, 0.5
OPEN = TileMap("open", ("......",) * 4, (0, 0), (5, 0))


def setup(discovery: str = "all", tile_map: TileMap = OPEN, **kw):
    config = LearnerConfig(alpha=ALPHA, gamma=GAMMA, epsilon=0.0, discovery=discovery, **kw)
    task = Task("navigation", tile_map.goal, 1)
    env = Environment(tile_map, task, max_decisions=100)
    agent = JointActionLearner(task, 0, config, env.oracle, RandomStream(np.random.SeedSequence(0)))
    return env, agent


def drive(env, agent, moves, finish=True):
    """Feed a scripted trajectory through the step protocol; returns discoveries per learn call."""
    found = []
    obs = env.reset()
    for move in moves:
        agent.act(obs)
        discoveries = agent.learn((move,))
        env.report(discoveries)
        found.append(discoveries)
        obs = env.step((move,))
    if finish:
        final = agent.finish(obs)
        env.report(final)
        found.append(final)
    return found, obs


def test_first_window_is_tested_after_the_third_move():
    env, agent = setup()
    found, _ = drive(env, agent, [(0, 1), (0, 1), (0, 1), (0, 1)], finish=False)
    # learn() calls at s1, s2, s3 test nothing; the call at s4 tests (s1, s2, s3)
    assert [len(f) for f in found] == [0, 0, 0, 1]
    (d,) = found[3]
    assert d.state == (0, 0) and d.joint == ((0, 2),)


def test_window_ending_at_the_goal_is_tested_only_with_the_flag():
    moves = [(1, 0)] * 5  # (0,0) -> (5,0) = goal
    env, agent = setup()
    found, obs = drive(env, agent, moves)
    assert obs.terminal
    states = [d.state for f in found for d in f]
    # windows (s1,s2,s3) ... (s3,s4,s5) are tested; (s4,s5,goal) is not
    assert states == [(0, 0), (1, 0), (2, 0)]
    env, agent = setup(test_final_window=True)
    found, _ = drive(env, agent, moves)
    assert [d.state for f in found for d in f] == [(0, 0), (1, 0), (2, 0), (3, 0)]


def test_no_action_is_added_when_s3_equals_s1():
    env, agent = setup()
    found, _ = drive(env, agent, [(1, 0), (-1, 0), (1, 0), (0, 1)], finish=False)
    assert all(d.state != (0, 0) for f in found for d in f), "(0,0)->(1,0)->(0,0) adds nothing"


def test_atomic_displacement_is_not_rediscovered():
    env, agent = setup()
    found, _ = drive(env, agent, [(1, 0), (0, 1), (1, 0), (0, 1)], finish=False)
    assert found[3] == [], "(0,0)->(1,0)->(1,1): a_(s1 s3) = (1,1) is already atomic"


def test_infeasible_shortcut_is_not_added():
    wall = TileMap("wall", ("......", ".#....", "......"), (0, 0), (5, 0))  # obstacle tile (1, 1)
    env, agent = setup(tile_map=wall)
    found, _ = drive(env, agent, [(0, 1), (1, 1), (1, 0), (1, 0)], finish=False)
    assert [d.joint for d in found[3]] == [((1, 2),)], "(0,0)->(1,2) passes left of the obstacle"
    env, agent = setup(tile_map=wall)
    found, _ = drive(env, agent, [(1, 0), (1, 1), (0, 1), (0, 1), (0, 1)], finish=False)
    assert [d.state for d in found[3]] == [(0, 0)]
    assert found[4] == [], "(1,0)->(2,2) crosses the obstacle tile: c is infinite"


def test_potential_test_is_strict_at_its_boundary():
    phi2, c12 = 0.25, 1.0
    equal_phi3 = (1 + 0.5) * GAMMA**c12 * phi2 / GAMMA**2.0
    assert not passes_potential_test(GAMMA, 0.5, 2.0, equal_phi3, c12, phi2)
    assert passes_potential_test(GAMMA, 0.5, 2.0, equal_phi3 * (1 + 1e-9), c12, phi2)
    assert passes_potential_test(GAMMA, 0.0, 1.0, math.inf, 1.0, 0.5), "a goal s3 always passes"


@pytest.mark.parametrize(
    "moves, delta, added",
    [
        ([(1, 0)] * 4, 0.0, 1),  # towards the goal: 0.9^2 / 3 > 0.9 / 4
        ([(1, 0)] * 4, 10.0, 0),  # the same window fails a large slack
        ([(0, 1)] * 4, 0.0, 0),  # away from the goal never passes
    ],
)
def test_delta_filters_discoveries(moves, delta, added):
    env, agent = setup("potential", delta=delta)
    found, _ = drive(env, agent, moves, finish=False)
    assert sum(len(f) for f in found) == added


def test_new_action_value_uses_the_updated_q_of_s3():
    env, agent = setup(q_init="state")
    s1, s3 = (0, 0), (2, 0)
    found, _ = drive(env, agent, [(1, 0), (1, 0), (1, 0), (1, 0)], finish=False)
    assert found[3][0].joint == ((2, 0),)
    # Q(s3, a3) was updated at the same learn() call, before the test: r3 = 0, Q(s4, a4) = Phi(s4)
    q3 = potential(s3, OPEN.goal) + ALPHA * (0.0 + GAMMA * potential((3, 0), OPEN.goal) - potential(s3, OPEN.goal))
    assert agent.q[s3][((1, 0),)] == pytest.approx(q3)
    expected = GAMMA**2.0 * q3  # r1 = r2 = 0 here (non-zero rewards: the test above)
    assert agent.q[s1][((2, 0),)] == pytest.approx(expected)
    assert agent.sets.get(s1)[0][-1] == (2, 0) and len(agent.sets.get(s1)[0]) == 9


def test_a_discovered_action_is_valued_by_the_two_rewards_of_its_window_by_hand():
    """r_hat = r1 + r2 (Algorithm 1, line 18), with non-zero rewards fed to the learner: the window
    (0,0) -> (1,0) -> (2,0), rewards -0.25 then 0.5, then (3,0) with reward 0; Q0 = Phi = 1/distance."""
    from adrl.worlds.environment import StateObservation

    _, agent = setup("all", q_init="state")
    right = ((1, 0),)
    for step, (state, reward) in enumerate([((0, 0), 0.0), ((1, 0), -0.25), ((2, 0), 0.5), ((3, 0), 0.0)]):
        agent.act(StateObservation(1, step, state, reward, False, False, ()))
        found = agent.learn(right)
    assert [d.joint for d in found] == [((2, 0),)]
    # Q((2,0), right) just updated: 1/3 + 0.5 (0 + 0.9 * 1/2 - 1/3) = 0.391666...
    assert agent.q[(2, 0)][right] == pytest.approx(0.3916666666666667)
    # Q((0,0), (2,0)) = -0.25 + 0.5 + 0.9^2 * 0.391666... = 0.56725
    assert agent.q[(0, 0)][((2, 0),)] == pytest.approx(0.56725)
    assert discovered_value(-0.25, 0.5, 0.9, 2.0, 0.3916666666666667) == pytest.approx(0.56725)
    assert discovered_value(1.0, -2.0, 0.5, 3.0, 4.0) == pytest.approx(-0.5), "1 - 2 + 0.5^3 * 4"


def test_smdp_discount_and_terminal_update():
    goal_map = TileMap("g", ("...",) * 3, (0, 0), (2, 2))
    env, agent = setup("none", tile_map=goal_map)
    phi = lambda s: potential(s, goal_map.goal)  # noqa: E731
    drive(env, agent, [(1, 1), (1, 1)])
    # first update, diagonal: gamma ** sqrt(2)
    q11 = agent.q[(1, 1)][((1, 1),)]
    expected_first = phi((0, 0)) + ALPHA * (0.0 + GAMMA ** math.sqrt(2) * phi((1, 1)) - phi((0, 0)))
    assert agent.q[(0, 0)][((1, 1),)] == pytest.approx(expected_first)
    # terminal update: target is the reward alone (Q(goal, .) = 0)
    assert q11 == pytest.approx(phi((1, 1)) + ALPHA * (1.0 - phi((1, 1))))
    assert (2, 2) not in agent.q


def test_blocked_move_stays_and_is_a_decision():
    env, agent = setup("none")
    _, obs = drive(env, agent, [(0, -1), (1, 0)], finish=False)
    assert obs.state == (1, 0)
    assert env.metrics.decisions == 2 and env.metrics.path_length == 1.0
    assert env.metrics.sample_complexity == 16
    # the blocked move backs up with its nominal duration: gamma ** 1 Q((0,0), (1,0))
    q0 = potential((0, 0), OPEN.goal)
    assert agent.q[(0, 0)][((0, -1),)] == pytest.approx(q0 + ALPHA * (GAMMA * q0 - q0))


def test_action_sets_persist_and_metrics_count_them():
    env, agent = setup()
    drive(env, agent, [(1, 0)] * 5)
    first = env.end_episode()
    assert first.new_actions == 3 and first.decisions == 5 and first.sample_complexity == 5 * 8
    drive(env, agent, [(1, 0)] * 5)
    second = env.end_episode()
    assert len(agent.sets.get((0, 0))[0]) == 9, "discoveries persist across episodes"
    # decisions at (0,0), (1,0), (2,0) now see 9 actions each
    assert second.sample_complexity == 3 * 9 + 2 * 8
    assert second.new_actions == 3, "the same windows find nothing new"


def test_out_of_range_parameters_are_named():
    with pytest.raises(ConfigError, match=r"alpha=1.5 is out of range; accepted is \(0.0, 1.0\]"):
        LearnerConfig(alpha=1.5)
    with pytest.raises(ConfigError, match=r"epsilon=nan is out of range"):
        LearnerConfig(epsilon=float("nan"))
    with pytest.raises(ConfigError, match=r"q_init='zero' is not accepted"):
        LearnerConfig(q_init="zero")  # type: ignore[arg-type]
