"""adrl's worlds through Gymnasium's and PettingZoo's own API checkers, and discovery in the mask."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test, parallel_seed_test

import adrl.envs  # noqa: F401 - registers adrl/Navigation-v0
from adrl.envs import box_pushing_v0
from adrl.maps import ATOMIC_MOVES


def test_navigation_passes_gymnasium_check_env():
    env = gym.make("adrl/Navigation-v0", map="g1", max_decisions=100)
    check_env(env.unwrapped, skip_render_check=False)


def test_navigation_starts_with_the_atomic_moves_and_shows_discoveries_in_the_mask():
    env = gym.make("adrl/Navigation-v0", map="g2", max_decisions=300).unwrapped
    obs, info = env.reset(seed=1)
    assert env.displacements[:8] == ATOMIC_MOVES
    assert np.flatnonzero(obs["action_mask"]).tolist() == list(range(8))
    assert (info["action_mask"] == obs["action_mask"]).all()
    rng = np.random.default_rng(0)
    discovered: list[tuple[tuple[int, int], tuple[int, int]]] = []
    for _ in range(20):
        obs, info = env.reset()
        corners, done = [tuple(obs["corner"])], False
        while not done:
            obs, _reward, terminated, truncated, info = env.step(int(rng.choice(np.flatnonzero(info["action_mask"]))))
            corners.append(tuple(obs["corner"]))
            discovered += [(corners[-3], d) for d in info["discovered"]]
            done = terminated or truncated
    assert discovered, "random walks on G2 discover longer moves"
    corner, move = discovered[0]
    env.world.env.state = corner  # look at the mask where the first discovery was made
    assert env.world.masks()[0][env.displacements.index(move)] == 1


def test_a_masked_out_action_stays_put_and_says_so():
    env = gym.make("adrl/Navigation-v0", map="g1").unwrapped
    obs, _ = env.reset(seed=0)
    far = env.displacements.index((5, 5))
    after, reward, _terminated, _truncated, info = env.step(far)
    assert info["invalid_action"] and (after["corner"] == obs["corner"]).all() and reward == 0.0


@pytest.mark.parametrize("num_agents", [2, 3])
def test_box_pushing_passes_the_pettingzoo_parallel_tests(num_agents: int):
    parallel_api_test(box_pushing_v0.parallel_env(num_agents=num_agents, max_decisions=100), num_cycles=300)
    parallel_seed_test(lambda: box_pushing_v0.parallel_env(num_agents=num_agents, max_decisions=100))


def test_box_pushing_masks_are_per_agent():
    env = box_pushing_v0.parallel_env(num_agents=2)
    observations, infos = env.reset(seed=0)
    assert env.components("agent_0")[:3] == ((-1,), (0,), (1,))
    for agent in env.agents:
        assert observations[agent]["action_mask"].sum() == 3
        assert (infos[agent]["action_mask"] == observations[agent]["action_mask"]).all()


@pytest.mark.parametrize("model", ["drift", "stall"])
def test_navigation_with_slips_passes_gymnasium_check_env_and_tells_where_a_move_aimed(model: str):
    env = gym.make("adrl/Navigation-v0", map="g1", max_decisions=200, slip=0.3, slip_model=model).unwrapped
    check_env(env, skip_render_check=False)
    rng = np.random.default_rng(1)
    slipped = 0
    for seed in (4, 4):
        obs, info = env.reset(seed=seed)
        trace = []
        for _ in range(200):
            before = tuple(obs["corner"])
            obs, _reward, terminated, truncated, info = env.step(int(rng.choice(np.flatnonzero(info["action_mask"]))))
            trace.append((before, tuple(info["intended"]), tuple(obs["corner"]), info["duration"]))
            if terminated or truncated:
                break
        slipped += sum(aimed != reached for _, aimed, reached, _ in trace)
        moved = [(a, r, d) for a, _, r, d in trace if a != r]
        assert all(d == pytest.approx(np.hypot(r[0] - a[0], r[1] - a[1])) for a, r, d in moved)
    assert slipped > 0, "with p = 0.3 some moves slip"


def test_box_pushing_with_failing_pushes_passes_the_pettingzoo_tests_and_is_seeded():
    parallel_api_test(box_pushing_v0.parallel_env(num_agents=2, max_decisions=100, slip=0.3), num_cycles=300)
    parallel_seed_test(lambda: box_pushing_v0.parallel_env(num_agents=3, max_decisions=100, slip=0.3))
    env = box_pushing_v0.parallel_env(num_agents=2, slip=0.5)
    env.reset(seed=0)
    _obs, _rewards, _terms, _truncs, infos = env.step({"agent_0": env.components("agent_0").index((1,)),
                                                       "agent_1": env.components("agent_1").index((1,))})
    assert tuple(infos["agent_0"]["intended"]) == (env.world.tile_map.start[0] + 1, env.world.tile_map.start[1] + 1)


def test_a_slip_model_that_does_not_fit_the_world_is_refused_in_one_line():
    from adrl.errors import ConfigError

    with pytest.raises(ConfigError, match=r"^slip_model='push' does not fit task 'navigation'"):
        gym.make("adrl/Navigation-v0", slip=0.1, slip_model="push")
