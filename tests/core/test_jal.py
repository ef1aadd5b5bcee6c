"""JAL and JAL-AD on hand-made joint trajectories: tables, values, shared action sets."""

from __future__ import annotations

import numpy as np
import pytest

from adrl.learners.config import LearnerConfig
from adrl.learners.jal import JointActionLearner
from adrl.maps import TileMap, potential
from adrl.rng import RandomStream
from adrl.worlds.environment import Environment
from adrl.worlds.tasks import Task

OPEN = TileMap("open9", (".........",) * 9, (0, 0), (8, 8))
GAMMA, ALPHA = 0.9, 0.25


def team(discovery="all", num_agents=2, kind="box-pushing", tile_map=OPEN, **kw):
    task = Task(kind, tile_map.goal, num_agents)
    env = Environment(tile_map, task, max_decisions=200)
    config = LearnerConfig(alpha=ALPHA, gamma=GAMMA, epsilon=0.0, discovery=discovery, delta=0.1, **kw)
    seeds = np.random.SeedSequence(1).spawn(num_agents)
    agents = [JointActionLearner(task, i, config, env.oracle, RandomStream(seeds[i])) for i in range(num_agents)]
    return env, agents


def drive(env, agents, joints):
    found = []
    obs = env.reset()
    for joint in joints:
        for agent in agents:
            agent.act(obs)
        step_found = []
        for agent in agents:
            discoveries = agent.learn(joint)
            env.report(discoveries)
            step_found += discoveries
        found.append(step_found)
        obs = env.step(joint)
    return found, obs


DIAGONAL = ((1,), (1,))


def test_discovery_grows_every_agents_sets_and_joint_table():
    env, agents = team()
    found, _obs = drive(env, agents, [DIAGONAL] * 4)
    assert [len(f) for f in found] == [0, 0, 0, 2], "both agents run the test and find the same action"
    assert {d.joint for d in found[3]} == {((2,), (2,))}
    for agent in agents:
        sets = agent.sets.get((0, 0))
        assert sets == [[(-1,), (0,), (1,), (2,)], [(-1,), (0,), (1,), (2,)]]
        assert len(agent.q[(0, 0)]) == 16, "the joint table grows from 3 x 3 to 4 x 4"
    # the environment's ledger (which counts sample complexity) agrees once the reports are in
    assert env.sets.get((0, 0)) == agents[0].sets.get((0, 0))


def test_new_joint_cells_get_their_initial_values():
    env, agents = team(q_init="state")
    drive(env, agents, [DIAGONAL] * 4)
    s1, s3 = (0, 0), (2, 2)
    for agent in agents:
        table = agent.q[s1]
        q3 = agent.q[s3][DIAGONAL]
        assert table[((2,), (2,))] == pytest.approx(0.0 + 0.0 + GAMMA ** np.hypot(2, 2) * q3)
        # cells that only combine the new component with old ones start from Phi(s1)
        assert table[((2,), (0,))] == pytest.approx(potential(s1, OPEN.goal))
        assert table[((-1,), (2,))] == pytest.approx(potential(s1, OPEN.goal))


def test_relayed_discovery_is_applied_by_a_learner_that_did_not_find_it():
    env, agents = team()
    found, _ = drive(env, agents, [DIAGONAL] * 4)
    outsider = team(discovery="none")[1][1]
    for d in found[3]:
        outsider.apply(d)
    assert outsider.sets.get((0, 0)) == agents[1].sets.get((0, 0))
    assert outsider.counts[(0, 0)][0][(2,)] == 1, "a new component of the other agent starts at count 1"


def test_counts_model_the_other_agent():
    env, (x_agent, y_agent) = team("none")
    drive(env, [x_agent, y_agent], [((1,), (0,)), ((-1,), (0,)), ((1,), (1,))])
    # at (0, 0) the y-agent was seen playing 0, then +1 (prior 1 each for -1, 0, +1)
    assert x_agent.counts[(0, 0)][1] == {(-1,): 1, (0,): 2, (1,): 2}
    values = x_agent.expected_values((0, 0))
    table = x_agent.q[(0, 0)]
    expected = [sum(table[((a,), (b,))] * p for b, p in ((-1, 0.2), (0, 0.4), (1, 0.4))) for a in (-1, 0, 1)]
    assert values == pytest.approx(expected)


def test_potential_test_runs_on_the_joint_trajectory():
    near_goal = TileMap("near", (".........",) * 9, (5, 5), (8, 8))
    env, agents = team("potential", tile_map=near_goal)
    found, _ = drive(env, agents, [DIAGONAL] * 3 + [((0,), (1,))])
    assert {d.joint for d in found[3]} == {((2,), (2,))}, "near the goal the diagonal pair passes"
    env, agents = team("potential")
    found, _ = drive(env, agents, [DIAGONAL] * 4)
    assert found[3] == [], "far from the goal gamma^c outweighs the gain in Phi (delta 0.1)"


def test_blocked_box_gets_minus_one():
    env, agents = team("none")
    _, obs = drive(env, agents, [((-1,), (0,))])
    assert obs.state == (0, 0) and obs.reward == -1.0


def test_n_agent_pushes_split_per_agent():
    task = Task("box-pushing-n", OPEN.goal, 3)
    joint1 = ((1, 0), (0, 1), (0, 0))
    joint2 = ((1, 0), (0, 0), (0, 1))
    assert task.combine(joint1, joint2, (2, 2)) == ((2, 0), (0, 1), (0, 1))
    assert task.combine(((1, 0),) * 3, ((0, 1),) * 3, (3, 3)) is None, "orientations differ"
    assert task.combine(joint1, joint2, (1, 1)) is None, "a blocked step: the pushes do not add up"
    env, agents = team(num_agents=3, kind="box-pushing-n")
    found, _ = drive(env, agents, [((1, 0), (0, 1), (0, 0))] * 4)
    assert {d.joint for d in found[3]} == {((2, 0), (0, 2), (0, 0))}
    assert [len(s) for s in agents[2].sets.get((0, 0))] == [6, 6, 5]
