"""The continuous pushing team as a PettingZoo ParallelEnv (adrl/envs/continuous_box_pushing.py): PettingZoo's own
API and seed tests, the masks and what discovery adds to them, the goal, pushes that cancel or are blocked, and bad
keyword arguments."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

import adrl.envs
from adrl.continuous.moves import NO_ENTRY, goal_entry
from adrl.continuous.team import PUSHES, combine
from adrl.envs import continuous_box_pushing
from adrl.envs.continuous_box_pushing import ContinuousBoxPushingParallelEnv, parallel_env
from adrl.errors import ConfigError
from adrl.maps import parse_map

X_PLUS, X_MINUS, Y_PLUS, NONE = PUSHES.index((0, 1)), PUSHES.index((0, -1)), PUSHES.index((1, 1)), PUSHES.index((0, 0))


def open_field(start: str = "1 1", goal: str = "8 8", obstacle: tuple[int, int] | None = None):
    rows = [["."] * 10 for _ in range(10)]
    if obstacle is not None:
        col, row_from_bottom = obstacle
        rows[9 - row_from_bottom][col] = "#"
    grid = "\n".join("".join(row) for row in rows)
    return parse_map(f"name: field\nstart: {start}\ngoal: {goal}\ngrid:\n{grid}\n")


def five(mask: np.ndarray) -> bool:
    return np.flatnonzero(mask).tolist() == list(range(len(PUSHES)))


@pytest.mark.parametrize("num_agents", [2, 3])
def test_passes_the_pettingzoo_parallel_tests_on_box9(num_agents: int):
    assert "continuous_box_pushing" in adrl.envs.__all__
    env = continuous_box_pushing.parallel_env(num_agents=num_agents, map="box9", max_decisions=100)
    assert env.possible_agents == [f"agent_{i}" for i in range(num_agents)]
    parallel_api_test(env, num_cycles=300)
    parallel_seed_test(lambda: continuous_box_pushing.parallel_env(num_agents=num_agents, max_decisions=100))


def test_masks_start_with_a0_and_show_discoveries_whose_pushes_move_the_box_by_their_sum():
    env = parallel_env(num_agents=2, map=open_field(), discovery="all", max_decisions=60)
    observations, infos = env.reset(seed=1)
    for agent in env.agents:
        assert five(observations[agent]["action_mask"])
        assert (infos[agent]["action_mask"] == observations[agent]["action_mask"]).all()
        assert env.library(agent) == PUSHES and observations[agent]["action_mask"].shape == (16,)
    rng = np.random.default_rng(0)
    found = []  # (s1, each agent's combined push, what each agent was told it discovered)
    for _ in range(5):
        states, taken = [tuple(env.position)], []
        while env.agents:
            actions = {a: int(rng.choice(np.flatnonzero(infos[a]["action_mask"]))) for a in env.agents}
            taken.append([env.library(a)[actions[a]] for a in env.possible_agents])
            observations, _rewards, _terms, _truncs, infos = env.step(actions)
            states.append(tuple(observations["agent_0"]["position"]))
            told = [infos[a]["discovered"] for a in env.possible_agents]
            if any(told):  # the window ending at the previous state: s1 = states[-4], pushes at s1 and s2
                parts = [combine(first, second) for first, second in zip(taken[-3], taken[-2], strict=True)]
                found.append((states[-4], parts, told))
        observations, infos = env.reset()
    assert found, "random pushes with discovery 'all' discover something"
    assert any(len(env.library(a)) > len(PUSHES) for a in env.possible_agents), "an unseeded reset keeps discoveries"
    for s1, parts, told in found:
        for agent, part, new in zip(env.possible_agents, parts, told, strict=True):
            assert new in ([], [part])
            if new:
                number = env.index_of(agent, part)
                assert number >= len(PUSHES) and env.library(agent)[number] == part
                assert env.action_mask(agent, s1)[number] == 1
    s1, parts, told = next(f for f in found if any(f[2]))
    agent = env.possible_agents[next(i for i, new in enumerate(told) if new)]
    number = env.index_of(agent, told[env.possible_agents.index(agent)][0])
    assert any(env.action_mask(agent, (x + 0.5, y + 0.5))[number] == 0 for x in range(10) for y in range(10)), \
        "with action_scope 'region' a discovery is not offered everywhere"
    for s1, parts, _told in found:  # the combined pushes, taken where they were found, move the box by their sum
        step = env.plane.step_length
        aim = (s1[0] + step * sum(c for axis, c in parts if axis == 0),
               s1[1] + step * sum(c for axis, c in parts if axis == 1))
        if goal_entry(*s1, *aim, *env.plane.goal, env.plane.goal_radius) == NO_ENTRY and env.oracle.feasible(s1, aim):
            env.reset()
            env.position = s1
            actions = {a: env.index_of(a, p) for a, p in zip(env.agents, parts, strict=True)}
            observations, rewards, _terms, _truncs, infos = env.step(actions)
            assert not any(infos[a]["invalid_action"] for a in env.possible_agents)
            assert observations["agent_0"]["position"] == pytest.approx(aim, abs=1e-12)
            assert infos["agent_0"]["duration"] == pytest.approx(math.dist(s1, aim)) and rewards["agent_0"] == 0.0
            break
    else:
        pytest.fail("no discovery was feasible away from the goal where it was found")
    observations, _infos = env.reset(seed=1)  # a seeded reset starts afresh
    for agent in env.possible_agents:
        assert env.library(agent) == PUSHES and five(observations[agent]["action_mask"])
        assert five(env.action_mask(agent, s1))


@pytest.mark.parametrize("num_agents", [2, 3])
def test_everyone_pushing_plus_x_reaches_the_goal_on_its_disc_boundary(num_agents: int):
    env = parallel_env(num_agents=num_agents, map=open_field(goal="8 1"), discovery="all", start_xy=(1.5, 1.0),
                       goal_xy=(8.0, 1.0), step_length=0.5)
    env.reset(seed=0)
    states, step_size = [env.position], num_agents * 0.5
    for _ in range(100):
        observations, rewards, terms, truncs, infos = env.step(dict.fromkeys(env.agents, X_PLUS))
        states.append(tuple(observations["agent_0"]["position"]))
        assert all(info["duration"] == pytest.approx(step_size) for info in infos.values())
        if terms["agent_0"]:
            break
        assert set(rewards.values()) == {0.0} and not any(truncs.values())
    assert set(rewards) == set(terms) == set(env.possible_agents) and env.agents == []
    assert set(rewards.values()) == {1.0} and all(terms.values()) and not any(truncs.values())
    assert math.dist(states[-1], env.plane.goal) == pytest.approx(env.plane.goal_radius, abs=1e-9)
    assert states[-1] == pytest.approx((7.5, 1.0), abs=1e-9)
    # the window ending at the previous state is tested (each agent's two +x make (0, 2)), the one ending at the
    # goal is not, though it would discover (0, 2) at its s1
    number = env.index_of("agent_0", (0, 2))
    assert number == len(PUSHES) and all(info["discovered"] == [(0, 2)] for info in infos.values())
    for agent in env.possible_agents:
        assert env.action_mask(agent, states[-4])[number] == 1
        assert env.action_mask(agent, states[-3])[number] == 0, "the window ending at the goal was tested"
    env.reset()  # (0, 2) is in every agent's library, but masked out at states[-3]: no push
    env.position = states[-3]
    observations, rewards, _terms, _truncs, infos = env.step(dict.fromkeys(env.agents, number))
    assert all(info["invalid_action"] and info["duration"] == 0.0 for info in infos.values())
    assert tuple(observations["agent_0"]["position"]) == states[-3] and set(rewards.values()) == {0.0}
    env.position = states[-4]  # and available at states[-4]: each agent pushes 2 steps
    observations, _rewards, _terms, _truncs, infos = env.step(dict.fromkeys(env.agents, number))
    assert not any(info["invalid_action"] for info in infos.values())
    assert observations["agent_0"]["position"] == pytest.approx((states[-4][0] + 2 * step_size, 1.0), abs=1e-12)


def test_pushes_that_cancel_stay_with_0_a_blocked_push_stays_with_minus_1_and_a_masked_out_one_is_no_push():
    env = parallel_env(num_agents=2, map=open_field(obstacle=(2, 2)), discovery="all")
    env.reset(seed=0)
    observations, rewards, _terms, _truncs, infos = env.step({"agent_0": X_PLUS, "agent_1": X_MINUS})
    assert tuple(observations["agent_0"]["position"]) == (1.0, 1.0) and set(rewards.values()) == {0.0}
    assert infos["agent_0"]["duration"] == 0.0 and not infos["agent_1"]["invalid_action"]
    # +y and +x aim the box at (2, 2), the obstacle tile's corner: blocked
    observations, rewards, _terms, _truncs, infos = env.step({"agent_0": Y_PLUS, "agent_1": X_PLUS})
    assert tuple(observations["agent_1"]["position"]) == (1.0, 1.0) and set(rewards.values()) == {-1.0}
    assert infos["agent_0"]["duration"] == pytest.approx(math.sqrt(2))
    observations, rewards, _terms, _truncs, infos = env.step({"agent_0": Y_PLUS, "agent_1": NONE})
    assert tuple(observations["agent_0"]["position"]) == (1.0, 2.0) and set(rewards.values()) == {0.0}
    # the window (1, 1) -> (1, 1) -> (1, 2): agent_0's (1, 2) and agent_1's +x do not make (0, 1), the first step
    # was blocked: nothing is discovered
    observations, rewards, _terms, _truncs, infos = env.step({"agent_0": NONE, "agent_1": NONE})
    assert all(info["discovered"] == [] for info in infos.values()) and set(rewards.values()) == {0.0}
    assert all(env.library(a) == PUSHES for a in env.possible_agents)
    # off the map: both push -x from (1, 2)
    observations, rewards, _terms, _truncs, infos = env.step({"agent_0": X_MINUS, "agent_1": X_MINUS})
    assert tuple(observations["agent_0"]["position"]) == (1.0, 2.0) and set(rewards.values()) == {-1.0}
    # slot 7 is empty: agent_0's push counts as no push
    observations, rewards, _terms, _truncs, infos = env.step({"agent_0": 7, "agent_1": Y_PLUS})
    assert infos["agent_0"]["invalid_action"] and not infos["agent_1"]["invalid_action"]
    assert tuple(observations["agent_0"]["position"]) == (1.0, 3.0) and infos["agent_1"]["duration"] == 1.0


@pytest.mark.parametrize(("kwargs", "named"), [
    ({"num_agents": 1}, "num_agents=1"),
    ({"num_agents": 5}, "num_agents=5"),
    ({"robot_radius": 0}, "robot_radius=0"),
    ({"discovery": "x"}, "discovery='x'"),
    ({"max_pushes": 4}, "max_pushes=4"),
    ({"action_scope": "x"}, "action_scope='x'"),
    ({"gamma": 1.5}, "gamma=1.5"),
    ({"max_decisions": 0}, "max_decisions=0"),
    ({"map": 3}, "map=3"),
])
def test_bad_keyword_arguments_are_refused_in_one_line_naming_the_value(kwargs: dict, named: str):
    with pytest.raises(ConfigError) as caught:
        ContinuousBoxPushingParallelEnv(**{"map": open_field(), **kwargs})
    message = str(caught.value)
    assert named in message and "\n" not in message
