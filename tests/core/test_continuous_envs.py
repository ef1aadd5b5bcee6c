"""adrl/ContinuousNavigation-v0 through Gymnasium's own checker, its mask and library, the goal, masked-out and
blocked actions, bad keyword arguments and determinism."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import adrl.envs  # noqa: F401 - registers adrl/ContinuousNavigation-v0
from adrl.continuous.world import discover
from adrl.envs import CONTINUOUS_NAVIGATION_ID
from adrl.envs.continuous_navigation import ContinuousNavigationEnv
from adrl.errors import ConfigError, ProtocolError
from adrl.maps import parse_map


def open_field(start: str = "1 1", goal: str = "8 1", obstacle: tuple[int, int] | None = None):
    rows = [["."] * 10 for _ in range(10)]
    if obstacle is not None:
        col, row_from_bottom = obstacle
        rows[9 - row_from_bottom][col] = "#"
    grid = "\n".join("".join(row) for row in rows)
    return parse_map(f"name: field\nstart: {start}\ngoal: {goal}\ngrid:\n{grid}\n")


def random_episode(env, rng, obs, info):
    """(positions, [(s1, d) for each discovery]) of one episode of random available actions."""
    positions, found, done = [tuple(obs["position"])], [], False
    while not done:
        obs, _reward, terminated, truncated, info = env.step(int(rng.choice(np.flatnonzero(info["action_mask"]))))
        positions.append(tuple(obs["position"]))
        found += [(positions[-3], d) for d in info["discovered"]]
        done = terminated or truncated
    return positions, found


def test_passes_gymnasium_check_env_and_gymnasium_make_builds_it():
    env = gym.make(CONTINUOUS_NAVIGATION_ID, map="g1", max_decisions=100, render_mode="ansi")
    assert CONTINUOUS_NAVIGATION_ID == "adrl/ContinuousNavigation-v0"
    assert isinstance(env.unwrapped, ContinuousNavigationEnv)
    check_env(env.unwrapped, skip_render_check=False)
    made = gym.make("adrl/ContinuousNavigation-v0", map="g1")
    obs, info = made.reset(seed=0)
    assert obs["position"].dtype == np.float64 and tuple(obs["position"]) == (1.0, 1.0)
    assert made.observation_space["position"].low.tolist() == [0.0, 0.0]
    assert made.observation_space["position"].high.tolist() == [20.0, 20.0]
    assert made.action_space.n == 256 and obs["action_mask"].shape == (256,)
    obs, reward, terminated, truncated, info = made.step(1)  # heading 1: 45 degrees
    assert obs["position"] == pytest.approx([1 + math.sqrt(0.5), 1 + math.sqrt(0.5)], abs=1e-12)
    assert (reward, terminated, truncated, info["invalid_action"]) == (0.0, False, False, False)
    assert "robot at" in env.unwrapped.render()


@pytest.mark.parametrize("headings", [8, 6])
def test_the_mask_starts_with_the_headings_and_shows_discoveries_where_they_were_made(headings: int):
    env = ContinuousNavigationEnv(open_field(goal="8 8"), max_decisions=60, discovery="all", headings=headings)
    obs, info = env.reset(seed=1)
    assert np.flatnonzero(obs["action_mask"]).tolist() == list(range(headings))
    assert (info["action_mask"] == obs["action_mask"]).all()
    assert np.allclose(env.library, env.plane.atomic_actions) and len(env.library) == headings
    rng = np.random.default_rng(0)
    found = []
    for _ in range(5):
        found += random_episode(env, rng, obs, info)[1]
        obs, info = env.reset()
    assert found, "random walks with discovery 'all' discover something"
    assert len(env.library) > headings, "an unseeded reset keeps what was discovered"
    s1, d = found[0]
    number = env.index_of(d)
    assert number >= headings and env.library[number] == pytest.approx(d, abs=1e-6)
    assert env.action_mask(s1)[number] == 1
    assert any(env.action_mask((x + 0.5, y + 0.5))[number] == 0 for x in range(10) for y in range(10)), \
        "with action_scope 'region' a discovery is not offered everywhere"
    # a displacement taken from the mask moves the robot by it
    for s1, d in found:
        number = env.index_of(d)
        aim = (s1[0] + env.library[number][0], s1[1] + env.library[number][1])
        if env.oracle.feasible(s1, aim) and not env.plane.in_goal(aim):
            env.reset()
            env.position = s1
            obs, _reward, _terminated, _truncated, info = env.step(number)
            assert not info["invalid_action"]
            assert obs["position"] == pytest.approx(aim, abs=1e-12)
            assert info["duration"] == pytest.approx(math.hypot(*env.library[number]))
            break
    else:
        pytest.fail("no discovered displacement was feasible from where it was found")
    obs, info = env.reset(seed=1)  # a seeded reset starts afresh
    assert np.flatnonzero(obs["action_mask"]).tolist() == list(range(headings)) and len(env.library) == headings
    assert env.action_mask(s1).sum() == headings


def test_a_discovery_found_again_keeps_its_number_and_everywhere_offers_it_everywhere():
    env = ContinuousNavigationEnv(open_field(goal="8 8"), discovery="all", action_scope="everywhere")
    env.reset(seed=0)
    env.step(0)
    _obs, _r, _te, _tr, info = env.step(0)  # (1, 1) -> (2, 1) -> (3, 1): (2, 0) discovered
    assert info["discovered"] == [pytest.approx((2.0, 0.0))] and env.index_of((2.0, 0.0)) == 8
    assert all(env.action_mask((x + 0.5, y + 0.5))[8] == 1 for x in range(10) for y in range(10))

    env = ContinuousNavigationEnv(open_field(start="1 5", goal="8 8"), discovery="all")
    env.reset(seed=0)
    for heading in (0, 0, 2, 4, 4, 0):  # (1, 5) (2, 5) (3, 5) (3, 6) (2, 6) (1, 6) (2, 6)
        env.step(heading)
    assert env.index_of((2.0, 0.0)) == 8 and len(env.library) == 12  # (2, 0), (1, 1), (-1, 1), (-2, 0)
    _obs, _r, _te, _tr, info = env.step(0)  # (1, 6) -> (2, 6) -> (3, 6): (2, 0) again, at another region
    assert info["discovered"] == [pytest.approx((2.0, 0.0))]
    assert len(env.library) == 12 and env.index_of((2.0, 0.0)) == 8
    assert env.action_mask((1.5, 6.5))[8] == 1 and env.action_mask((1.5, 5.5))[8] == 1
    assert env.action_mask((5.5, 5.5))[8] == 0


def test_a_full_library_drops_new_discoveries_and_counts_them():
    env = ContinuousNavigationEnv(open_field(goal="8 8"), discovery="all", max_actions=9)
    env.reset(seed=0)
    env.step(0)
    _obs, _r, _te, _tr, info = env.step(0)
    assert info["discovered"] == [pytest.approx((2.0, 0.0))] and info["dropped"] == 0
    _obs, _r, _te, _tr, info = env.step(2)  # (1, 1) would be number 9: the library is full
    assert info["discovered"] == [] and info["dropped"] == 1 and len(env.library) == 9
    _obs, _r, _te, _tr, info = env.step(2)  # (0, 2): dropped too
    assert info["discovered"] == [] and info["dropped"] == 2, "dropped is a running total"
    _obs, _r, _te, _tr, info = env.step(0)  # (3, 2) -> (3, 3) -> (4, 3): (1, 1) again, dropped again
    assert info["dropped"] == 3 and len(env.library) == 9


def test_heading_zero_reaches_the_goal_on_its_disc_boundary():
    env = ContinuousNavigationEnv(open_field(start="1 1", goal="8 1"), step_length=0.3, discovery="all")
    obs, _info = env.reset(seed=0)
    positions, durations = [tuple(obs["position"])], []
    for _ in range(100):
        obs, reward, terminated, truncated, info = env.step(0)
        positions.append(tuple(obs["position"]))
        durations.append(info["duration"])
        if terminated:
            break
        assert reward == 0.0 and not truncated
    assert terminated and reward == 1.0 and not truncated
    assert math.dist(positions[-1], env.plane.goal) == pytest.approx(env.plane.goal_radius, abs=1e-9)
    assert positions[-1] == pytest.approx((7.5, 1.0), abs=1e-9)
    assert durations[:-1] == pytest.approx([0.3] * (len(durations) - 1))
    assert durations[-1] == pytest.approx(math.dist(positions[-2], positions[-1])) and durations[-1] < 0.3
    # the window ending at the goal is never tested, though it would discover
    s1, s2, s3 = positions[-3:]
    assert discover(env.oracle.feasible, env.action_sets, "all", env.gamma, env.delta, s1, s2, s3) is not None
    assert info["discovered"] == []
    assert all(d != pytest.approx((s3[0] - s1[0], s3[1] - s1[1])) for d in env.library)


def test_a_masked_out_action_stays_put_and_spends_the_decision():
    env = ContinuousNavigationEnv("g1", max_decisions=2)
    obs, _ = env.reset(seed=0)
    after, reward, terminated, truncated, info = env.step(8)  # an empty library slot
    assert info["invalid_action"] and (after["position"] == obs["position"]).all()
    assert (reward, terminated, truncated, info["duration"]) == (0.0, False, False, 0.0)
    _after, _reward, _terminated, truncated, info = env.step(200)
    assert info["invalid_action"] and truncated, "a masked-out action spends a decision"
    with pytest.raises(ProtocolError, match=r"^action=256 is out of range"):
        env.step(256)

    env = ContinuousNavigationEnv(open_field(goal="8 8"), discovery="all")
    env.reset(seed=0)
    env.step(0)
    obs, _r, _te, _tr, info = env.step(0)  # (2, 0) discovered at (1, 1)'s region; the robot is at (3, 1)
    number = env.index_of((2.0, 0.0))
    assert info["action_mask"][number] == 0
    after, reward, _te, _tr, info = env.step(number)
    assert info["invalid_action"] and tuple(after["position"]) == tuple(obs["position"]) == (3.0, 1.0)


def test_a_blocked_move_stays_put_and_takes_its_length():
    env = ContinuousNavigationEnv(open_field(obstacle=(2, 1)))
    obs, _ = env.reset(seed=0)
    for heading in (4, 0):  # -x: off the map for the robot's radius; +x: into the tile (2, 1)
        after, reward, _te, _tr, info = env.step(heading)
        assert tuple(after["position"]) == tuple(obs["position"]) == (1.0, 1.0)
        assert not info["invalid_action"] and info["duration"] == 1.0 and reward == 0.0


@pytest.mark.parametrize(("kwargs", "named"), [
    ({"robot_radius": 0}, "robot_radius=0"),
    ({"start_xy": (2.5, 1.5)}, "start_xy=[2.5, 1.5]"),
    ({"headings": 2}, "headings=2"),
    ({"discovery": "x"}, "discovery='x'"),
    ({"action_scope": "x"}, "action_scope='x'"),
    ({"max_actions": 7}, "max_actions=7"),
    ({"gamma": 1.5}, "gamma=1.5"),
    ({"max_decisions": 0}, "max_decisions=0"),
    ({"map": 3}, "map=3"),
])
def test_bad_keyword_arguments_are_refused_in_one_line_naming_the_value(kwargs: dict, named: str):
    with pytest.raises(ConfigError) as caught:
        ContinuousNavigationEnv(**{"map": open_field(obstacle=(2, 1)), **kwargs})
    message = str(caught.value)
    assert named in message and "\n" not in message
    with pytest.raises(ConfigError):
        gym.make(CONTINUOUS_NAVIGATION_ID, **{"map": open_field(obstacle=(2, 1)), **kwargs})


def test_the_same_seed_and_actions_give_the_same_observations():
    def trace(env: ContinuousNavigationEnv, seed: int) -> list:
        rng = np.random.default_rng(seed)
        obs, info = env.reset(seed=seed)
        out = [(obs["position"].tolist(), obs["action_mask"].tolist())]
        for _ in range(150):
            obs, reward, terminated, truncated, info = env.step(int(rng.choice(np.flatnonzero(info["action_mask"]))))
            out.append((obs["position"].tolist(), obs["action_mask"].tolist(), reward, terminated, truncated,
                        info["duration"], info["discovered"], info["dropped"]))
            if terminated or truncated:
                obs, info = env.reset()
        return out

    one, two = ContinuousNavigationEnv("g1", max_decisions=50), ContinuousNavigationEnv("g1", max_decisions=50)
    first = trace(one, 3)
    assert first == trace(two, 3)
    assert first == trace(one, 3), "a seeded reset starts afresh"
    assert any(step[6] for step in first[1:]), "the trace discovers something, so the masks are compared"
    assert first != trace(two, 4)
