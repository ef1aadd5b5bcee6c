"""The learners' updates (Sarsa-AD/JAL-AD, independent Sarsa, the joint table) on hand-made steps.

Every expected number is worked out by hand in the comments: the tests pin what the updates do, not how.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from adrl.learners.config import LearnerConfig
from adrl.learners.independent import IndependentSarsa
from adrl.learners.jal import JointActionLearner
from adrl.learners.joint_table import JointTable, contract
from adrl.maps import TileMap, potential
from adrl.rng import RandomStream
from adrl.worlds.environment import Discovery, Environment, StateObservation
from adrl.worlds.tasks import Task

GAMMA, ALPHA = 0.9, 0.5
LINE = TileMap("line", ("......",) * 4, (0, 0), (5, 0))
BOX = TileMap("box", (".....",) * 5, (0, 0), (4, 4))


class Draws:
    """A random stream that answers the given uniforms in turn (and index 0)."""

    def __init__(self, *uniforms: float) -> None:
        self.uniforms = list(uniforms)

    def uniform(self) -> float:
        return self.uniforms.pop(0)

    def index(self, n: int) -> int:
        return 0


def rng(seed: int = 0) -> RandomStream:
    return RandomStream(np.random.SeedSequence(seed))


def sarsa(tile_map=LINE, **kw):
    config = LearnerConfig(alpha=ALPHA, gamma=GAMMA, epsilon=kw.pop("epsilon", 0.0), **kw)
    task = Task("navigation", tile_map.goal, 1)
    env = Environment(tile_map, task, max_decisions=100)
    return env, JointActionLearner(task, 0, config, env.oracle, rng())


def obs(state, episode=0, step=0, reward=0.0, terminal=False, discoveries=()):
    return StateObservation(episode, step, state, reward, terminal, False, tuple(discoveries))


def drive(env, agent, moves):
    found = []
    o = env.reset()
    for move in moves:
        agent.act(o)
        found += agent.learn((move,))
        env.report(found[-1:] if found else [])
        o = env.step((move,))
    return found, o


# --- Sarsa-AD / JAL-AD ----------------------------------------------------------------------------------------


def test_a_discovery_names_its_finder_episode_and_step():
    env, agent = sarsa(discovery="all")
    for step in range(4):
        agent.act(obs((0, step), episode=1, step=step))
        found = agent.learn(((0, 1),))
    assert found == [Discovery(0, 1, 3, (0, 0), ((0, 2),))]


def test_the_final_window_adds_both_rewards_and_nothing_past_the_goal():
    # (3,0) -> (4,0) pays 0, (4,0) -> (5,0) = goal pays 1: Q((3,0), (2,0)) = 0 + 1 + gamma^2 * Q(goal) = 1
    env, agent = sarsa(discovery="all", test_final_window=True, q_init="state")
    o = env.reset()
    for _ in range(5):
        agent.act(o)
        env.report(agent.learn(((1, 0),)))
        o = env.step(((1, 0),))
    assert o.terminal
    final = agent.finish(o)
    # offset 1: (2,0) -> (3,0) -> (4,0), both pay 0: Q = gamma^2 Q((4,0), (1,0)), the latter just backed up
    # to Phi(4,0) + alpha (1 - Phi(4,0)) = 1 (Phi(4,0) = 1): 0.81; offset 0 (the flag): (3,0) -> (4,0) -> goal
    assert [(d.state, d.joint) for d in final] == [((2, 0), ((2, 0),)), ((3, 0), ((2, 0),))]
    assert agent.q[(2, 0)][((2, 0),)] == pytest.approx(0.81)
    assert agent.q[(3, 0)][((2, 0),)] == pytest.approx(1.0)


def test_q_of_the_goal_is_zero():
    env, agent = sarsa()
    assert agent._q(LINE.goal, ((1, 0),)) == 0.0


def test_a_draw_equal_to_epsilon_exploits():
    # explore when u < epsilon: u = epsilon is the greedy choice (the compiled kernels draw the same way)
    task = Task("navigation", LINE.goal, 1)
    env = Environment(LINE, task, max_decisions=10)
    config = LearnerConfig(alpha=ALPHA, gamma=GAMMA, epsilon=0.5, q_init="backup")  # (1, 0) is the best start
    agent = JointActionLearner(task, 0, config, env.oracle, Draws(0.5))  # type: ignore[arg-type]
    o = env.reset()
    assert agent.act(o) == agent.greedy_component(o.state) == (1, 0)
    explorer = JointActionLearner(task, 0, config, env.oracle, Draws(0.4999))  # type: ignore[arg-type]
    first = explorer.sets.get(o.state)[0][0]
    assert explorer.act(o) == first != (1, 0)


def test_a_joint_with_a_component_another_agent_just_discovered_grows_the_sets():
    task = Task("box-pushing", BOX.goal, 2)
    env = Environment(BOX, task, max_decisions=50)
    config = LearnerConfig(alpha=ALPHA, gamma=GAMMA, epsilon=0.0, discovery="none", q_init="state")
    agent = JointActionLearner(task, 1, config, env.oracle, rng(1))
    o = env.reset()
    agent.act(o)
    agent.learn(((2,), (1,)))  # agent 0 used (2,), found while learning, before its relay arrives
    assert agent.sets.get((0, 0))[0] == [(-1,), (0,), (1,), (2,)]
    assert agent.sets.get((0, 0))[1] == [(-1,), (0,), (1,)]
    assert agent.counts[(0, 0)][0] == {(-1,): 1, (0,): 1, (1,): 1, (2,): 2}, "its new component counts from 1, +1 seen"
    assert len(agent.q[(0, 0)]) == 12
    assert agent.q[(0, 0)][((2,), (1,))] == pytest.approx(potential((0, 0), BOX.goal))
    # the next step backs it up like any joint action: Q += alpha (r + gamma^c Q' - Q), c = |(2, 1)| = sqrt 5
    agent.act(obs((2, 1), step=1))
    agent.learn(((0,), (1,)))
    phi0, phi1 = potential((0, 0), BOX.goal), potential((2, 1), BOX.goal)
    expected = phi0 + ALPHA * (0.0 + GAMMA ** math.sqrt(5) * phi1 - phi0)
    assert agent.q[(0, 0)][((2,), (1,))] == pytest.approx(expected)
