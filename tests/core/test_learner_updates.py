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
        self.asked: list[int] = []

    def uniform(self) -> float:
        return self.uniforms.pop(0)

    def index(self, n: int) -> int:
        self.asked.append(n)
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
    _env, agent = sarsa(discovery="all")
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
    _env, agent = sarsa()
    assert agent._q(LINE.goal, ((1, 0),)) == 0.0


def test_a_draw_equal_to_epsilon_exploits():
    # explore when u < epsilon: u = epsilon is the greedy choice (the compiled kernels draw the same way)
    task = Task("navigation", LINE.goal, 1)
    env = Environment(LINE, task, max_decisions=10)
    config = LearnerConfig(alpha=ALPHA, gamma=GAMMA, epsilon=0.5, q_init="backup")  # (1, 0) is the best start
    agent = JointActionLearner(task, 0, config, env.oracle, Draws(0.5))  # type: ignore[arg-type]
    o = env.reset()
    assert agent.act(o) == agent.greedy_component(o.state) == (1, 0)
    draws = Draws(0.4999)
    explorer = JointActionLearner(task, 0, config, env.oracle, draws)  # type: ignore[arg-type]
    first = explorer.sets.get(o.state)[0][0]
    assert explorer.act(o) == first != (1, 0)
    assert draws.asked == [8], "one of the 8 atomic moves, uniformly"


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


# --- the joint table --------------------------------------------------------------------------------------------


def test_a_joint_tables_cells_start_at_the_value_of_their_own_joint_action():
    table = JointTable([["a", "b"], ["x", "y", "z"]], lambda joint: {"a": 10, "b": 20}[joint[0]] + len(joint[1]) * 0)
    assert table.values.tolist() == [[10, 10, 10], [20, 20, 20]]
    named = JointTable([["a", "b"], ["x", "y"]], lambda joint: float(ord(joint[1]) - ord("x")) + 10 * (joint[0] == "b"))
    assert named[("a", "x")] == 0.0 and named[("a", "y")] == 1.0 and named[("b", "x")] == 10.0 and named[("b", "y")] == 11.0
    assert len(named) == 4


def test_two_agents_with_different_sets_index_their_own_axes():
    table = JointTable([["a", "b"], ["b", "a", "c"]], lambda joint: 0.0)
    table[("a", "b")] = 1.0
    table[("b", "c")] = 2.0
    assert table.values.tolist() == [[1.0, 0.0, 0.0], [0.0, 0.0, 2.0]]
    assert table[("a", "b")] == 1.0 and table[("b", "a")] == 0.0
    three = JointTable([["p"], ["q", "r"], ["s", "t"]], lambda joint: 0.0)
    three[("p", "r", "s")] = 5.0
    assert three.values[0, 1, 0] == 5.0 and three[("p", "r", "s")] == 5.0
    one = JointTable([["u", "v"]], lambda joint: 0.0)
    one[("v",)] = 3.0
    assert one.values.tolist() == [0.0, 3.0]


def test_growing_keeps_old_cells_and_starts_new_ones_from_their_joint_action():
    seen = []

    def init(joint):
        seen.append(joint)
        return {"a": 1.0, "b": 2.0, "c": 3.0}[joint[0]] * 10 + {"x": 1.0, "y": 2.0}[joint[1]]

    table = JointTable([["a", "b"], ["x"]], init)
    table[("a", "x")] = -5.0
    seen.clear()
    table.grow([["a", "b", "c"], ["x", "y"]], init)
    assert table.values.tolist() == [[-5.0, 12.0], [21.0, 22.0], [31.0, 32.0]]
    assert sorted(seen) == [("a", "y"), ("b", "y"), ("c", "x"), ("c", "y")], "only the new cells are initialised"
    assert table[("c", "y")] == 32.0
    table.grow([["a", "b", "c"], ["x", "y"]], init)
    assert table.values.shape == (3, 2), "nothing appended: nothing changes"


def test_expected_values_weigh_the_other_agents_components_by_their_probabilities():
    table = JointTable([["a", "b"], ["x", "y"]], lambda joint: 0.0)
    for joint, value in {("a", "x"): 1.0, ("a", "y"): 3.0, ("b", "x"): 5.0, ("b", "y"): 7.0}.items():
        table[joint] = value
    # agent 0: a -> 0.25 * 1 + 0.75 * 3 = 2.5, b -> 0.25 * 5 + 0.75 * 7 = 6.5
    assert table.expected_values(0, [np.array([0.25, 0.75])]) == [2.5, 6.5]
    # agent 1: x -> 0.5 * 1 + 0.5 * 5 = 3, y -> 0.5 * 3 + 0.5 * 7 = 5
    assert table.expected_values(1, [np.array([0.5, 0.5])]) == [3.0, 5.0]
    assert contract(np.array([[1.0, 2.0], [3.0, 4.0]]), 0, np.array([0.5, 0.25])).tolist() == [1.25, 2.0]


# --- independent Sarsa ------------------------------------------------------------------------------------------


def independent(agent=0, epsilon=0.0, random=None):
    task = Task("box-pushing", BOX.goal, 2)
    env = Environment(BOX, task, max_decisions=50)
    config = LearnerConfig(alpha=ALPHA, gamma=GAMMA, epsilon=epsilon)
    return task, IndependentSarsa(task, agent, config, env.oracle, random or rng(agent))


def phi(state):
    return potential(state, BOX.goal)


def test_an_independent_table_starts_at_the_potential_and_at_zero_at_the_goal():
    _, learner = independent()
    assert learner._table((1, 2)) == {(-1,): phi((1, 2)), (0,): phi((1, 2)), (1,): phi((1, 2))}
    assert learner._table(BOX.goal) == {(-1,): 0.0, (0,): 0.0, (1,): 0.0}


def test_independent_sarsa_backs_up_its_own_component_discounted_by_the_joint_move():
    # agent 1 takes (1,) with agent 0's (1,): a diagonal, c = sqrt 2; then (0,) at (1,1) after a reward of 0.25:
    # Q((0,0), (1,)) = Phi00 + alpha (0.25 + gamma^sqrt2 Q((1,1), (0,)) - Phi00), Q((1,1), (0,)) = Phi11
    _, learner = independent(agent=1)
    learner.act(obs((0, 0)))
    assert learner.learn(((1,), (1,))) == []
    assert learner.q[(0, 0)] == {c: phi((0, 0)) for c in [(-1,), (0,), (1,)]}, "nothing to back up after one step"
    learner.act(obs((1, 1), step=1, reward=0.25))
    learner.learn(((-1,), (0,)))  # a move of length 1 this time
    expected = phi((0, 0)) + ALPHA * (0.25 + GAMMA ** math.sqrt(2) * phi((1, 1)) - phi((0, 0)))
    assert learner.q[(0, 0)][(1,)] == pytest.approx(expected)
    assert learner.q[(0, 0)][(0,)] == phi((0, 0)) and learner.q[(0, 0)][(-1,)] == phi((0, 0))
    # then the terminal state: the target is the reward alone
    assert learner.finish(obs((0, 2), step=2, reward=-1.0, terminal=True)) == []
    assert learner.q[(1, 1)][(0,)] == pytest.approx(phi((1, 1)) + ALPHA * (-1.0 - phi((1, 1))))
    # the discount of the second move (length 1) was kept for it but not needed: a terminal target has none


def test_the_discount_follows_each_joint_moves_length():
    _, learner = independent(agent=0)
    learner.act(obs((0, 0)))
    learner.learn(((1,), (0,)))  # length 1
    learner.act(obs((1, 0), step=1, reward=0.0))
    learner.learn(((1,), (1,)))
    assert learner.q[(0, 0)][(1,)] == pytest.approx(phi((0, 0)) + ALPHA * (GAMMA * phi((1, 0)) - phi((0, 0))))
    learner.act(obs((2, 1), step=2, reward=0.0))
    learner.learn(((0,), (1,)))
    assert learner.q[(1, 0)][(1,)] == pytest.approx(phi((1, 0)) + ALPHA * (GAMMA ** math.sqrt(2) * phi((2, 1))
                                                                           - phi((1, 0))))


def test_a_truncated_episode_ends_without_a_terminal_update_and_the_next_starts_afresh():
    _, learner = independent(agent=0)
    learner.act(obs((0, 0)))
    learner.learn(((1,), (0,)))
    learner.finish(StateObservation(0, 1, (1, 0), 0.5, False, True, ()))
    assert learner.q[(0, 0)] == {c: phi((0, 0)) for c in [(-1,), (0,), (1,)]}
    # a new episode: its first learn() has nothing from the last episode to back up
    learner.act(obs((0, 0), episode=1))
    learner.learn(((0,), (1,)))
    assert learner.q[(0, 0)] == {c: phi((0, 0)) for c in [(-1,), (0,), (1,)]}
    learner.act(obs((0, 1), episode=1, step=1))
    learner.learn(((0,), (1,)))
    assert learner.q[(0, 0)][(0,)] == pytest.approx(phi((0, 0)) + ALPHA * (GAMMA * phi((0, 1)) - phi((0, 0))))


def test_independent_sarsa_acts_greedily_on_its_own_table_and_explores_below_epsilon():
    draws = Draws(0.5, 0.5, 0.4999)
    _, learner = independent(agent=0, epsilon=0.5, random=draws)  # type: ignore[arg-type]
    table = learner._table((0, 0))
    table[(0,)] = 9.0
    assert learner.act(obs((0, 0))) == (0,), "u = epsilon: greedy"
    assert learner.greedy_component((0, 0)) == (0,)
    table[(1,)] = 9.0
    assert learner.act(obs((0, 0))) == (0,), "a tie goes to the stream's pick among the best: index 0 of [(0,), (1,)]"
    assert learner.act(obs((0, 0))) == (-1,), "u < epsilon: index 0 of the whole set"
    assert draws.asked == [2, 3], "a pick among the 2 best, then among all 3"


def test_ties_are_broken_by_the_stream_and_a_single_best_needs_no_draw():
    class Picks(Draws):
        def __init__(self) -> None:
            super().__init__(0.9, 0.9)

        def index(self, n: int) -> int:
            self.asked.append(n)
            return n - 1

    picks = Picks()
    _, learner = independent(agent=0, epsilon=0.5, random=picks)  # type: ignore[arg-type]
    table = learner._table((0, 0))
    assert learner.act(obs((0, 0))) == (1,) and picks.asked == [3], "three-way tie: the last of them"
    table[(-1,)] = 5.0
    assert learner.act(obs((0, 0))) == (-1,) and picks.asked == [3]


def test_a_relayed_discovery_adds_the_own_component_at_the_potential():
    _, learner = independent(agent=1)
    learner.act(obs((0, 0)))
    found = Discovery(0, 0, 1, (1, 1), ((2,), (2,)))
    learner.act(obs((0, 1), step=1, discoveries=[found]))
    assert learner.sets.get((1, 1)) == [[(-1,), (0,), (1,)], [(-1,), (0,), (1,), (2,)]]
    assert learner.q[(1, 1)][(2,)] == phi((1, 1))
    learner.q[(1, 1)][(2,)] = 7.0
    learner.apply(found)  # known already: nothing changes
    assert learner.q[(1, 1)][(2,)] == 7.0 and len(learner.sets.get((1, 1))[1]) == 4
    learner.apply(Discovery(0, 0, 1, (1, 1), ((3,), (2,))))  # another agent's new component: not ours to track
    assert learner.sets.get((1, 1))[0] == [(-1,), (0,), (1,)] and learner.q[(1, 1)][(2,)] == 7.0
    assert learner.greedy_component((1, 1)) == (2,)


def test_independent_sarsa_chooses_among_its_components_at_the_state_discoveries_included():
    _, learner = independent(agent=0)
    found = Discovery(1, 0, 0, (0, 0), ((2,), (0,)))
    learner.act(obs((0, 0), discoveries=[found]))
    learner._table((0, 0))[(2,)] = 9.0
    assert learner.act(obs((0, 0))) == (2,) == learner.greedy_component((0, 0))


def test_learning_before_any_state_is_a_programming_error():
    _, learner = independent(agent=0)
    with pytest.raises(AssertionError):
        learner.learn(((1,), (1,)))
