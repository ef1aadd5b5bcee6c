"""Continuous maps: the compiled segment test and move equal the shapely oracle's, the compiled run's exploration
equals a readable replay of Algorithm 1's order step for step, runs are seeded and resume byte for byte, and bad
worlds are refused in one line (docs/design.md, "Continuous maps")."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from adrl.continuous.oracle import SegmentOracle
from adrl.continuous.plane import plane_of
from adrl.continuous.readable_run import ReadableRun
from adrl.continuous.run import ContinuousKernel
from adrl.continuous.segments import move as compiled_move, segment_clear
from adrl.continuous.tasks import TEAM_TASK
from adrl.continuous.team_run import ContinuousTeam
from adrl.continuous.world import ActionLibrary, discover, move
from adrl.errors import ConfigError
from adrl.experiments.config import ExperimentConfig, WorldSection
from adrl.learners.config import LearnerConfig
from adrl.learners.variants import variant_config
from adrl.maps import parse_map, resolve_map, shipped_map
from adrl.rng import RandomStream, agent_seeds, run_seed_of
from adrl.runtime.in_process import run_in_process
from adrl.runtime.launch_config import LaunchConfig
from adrl.runtime.report import metric_rows
from adrl.worlds.environment import METRIC_FIELDS

ROOT = Path(__file__).resolve().parents[2]

MAPS = ("g1", "g2", "office")


def random_segments(plane, count: int, seed: int) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """Random segments over the map, half from points on the tiles' lattice (where edges and corners are touched
    exactly), half anywhere."""
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = plane.bounds
    out = []
    for i in range(count):
        if i % 2:
            p = (rng.uniform(x0, x1), rng.uniform(y0, y1))
            q = (p[0] + rng.normal(0, 3 * plane.tile), p[1] + rng.normal(0, 3 * plane.tile))
        else:
            p = (x0 + plane.tile * (rng.integers(0, 40) / 2 + 0.1 * rng.integers(0, 3)),
                 y0 + plane.tile * (rng.integers(0, 40) / 2 + 0.1 * rng.integers(0, 3)))
            q = (p[0] + plane.tile * rng.integers(-4, 5) / 2, p[1] + plane.tile * rng.integers(-4, 5) / 2)
        out.append((p, q))
    return out


@pytest.mark.parametrize("name", MAPS)
def test_the_compiled_segment_test_equals_the_shapely_oracle(name: str):
    plane = plane_of(shipped_map(name))
    oracle = SegmentOracle(plane)
    segments = random_segments(plane, 4000, seed=len(name))
    compiled = [segment_clear(plane.occupancy, plane.tile, plane.origin[0], plane.origin[1], plane.robot_radius,
                              *p, *q) for p, q in segments]
    readable = [oracle.feasible(p, q) for p, q in segments]
    assert compiled == readable
    assert 0.2 < sum(readable) / len(readable) < 0.95  # both kinds of answer are tried


@pytest.mark.parametrize("name", MAPS)
def test_the_compiled_move_equals_the_readable_one(name: str):
    plane = plane_of(shipped_map(name), goal_radius=1.5)
    oracle = SegmentOracle(plane)
    for p, q in random_segments(plane, 1500, seed=7):
        d = (q[0] - p[0], q[1] - p[1])
        if not oracle.feasible(p, p):
            continue
        (x, y), distance, reached = move(oracle, p, d)
        cx, cy, cdistance, creached = compiled_move(plane.occupancy, plane.tile, plane.origin[0], plane.origin[1],
                                                    plane.robot_radius, plane.goal[0], plane.goal[1],
                                                    plane.goal_radius, p[0], p[1], d[0], d[1])
        assert (cx, cy, cdistance, creached) == (x, y, distance, reached)


def test_passing_an_obstacle_at_exactly_the_radius_is_allowed_and_nearer_is_not():
    """The tiles' rule (touching an obstacle's edge is allowed) for a disc: both twins, at a binary-exact radius."""
    plane = plane_of(shipped_map("g1"), robot_radius=0.125)  # G1's block spans x 10..16, y 14..17
    oracle = SegmentOracle(plane)
    for y, clear in ((17.125, True), (17.0625, False), (13.875, True), (13.9375, False)):
        p, q = (9.0, y), (17.0, y)
        assert oracle.feasible(p, q) is clear
        assert segment_clear(plane.occupancy, plane.tile, 0.0, 0.0, plane.robot_radius, *p, *q) is clear


def test_a_move_into_the_goal_disc_stops_where_it_enters():
    field = parse_map("name: field\nstart: 1 1\ngoal: 8 1\ngrid:\n" + "\n".join(["." * 10] * 4) + "\n", "field")
    plane = plane_of(field, step_length=3.0)
    oracle = SegmentOracle(plane)
    (x, y), distance, reached = move(oracle, (6.0, 1.0), (3.0, 0.0))
    assert reached and (x, y) == (7.5, 1.0) and distance == 1.5
    (x, y), distance, reached = move(oracle, (1.0, 1.0), (3.0, 0.0))
    assert not reached and (x, y) == (4.0, 1.0) and distance == 3.0
    assert tuple(move(oracle, (1.0, 1.0), (0.0, -3.0))) == ((1.0, 1.0), 0.0, False)  # off the map: blocked


def readable_exploration(plane, learner: LearnerConfig, max_decisions: int, seed: np.random.SeedSequence,
                         episodes: int) -> list[tuple]:
    """Algorithm 1 with epsilon = 1 in the compiled run's order (kernel.py), on the readable world: each decision
    draws a uniform and an index among the state's actions; the window ending at the previous state is tested
    after the choice; at the goal, the last one."""
    oracle = SegmentOracle(plane)
    library = ActionLibrary(plane, learner.action_scope == "everywhere")
    rng = RandomStream(seed)
    rows, steps = [], 0

    def window(states: list, end: int) -> int:
        if end < 2:
            return 0
        found = discover(oracle.feasible, library, learner.discovery, learner.gamma, learner.delta, *states[end - 2:end + 1])
        if found is None:
            return 0
        library.add(states[end - 2], found)
        return 1

    for episode in range(episodes):
        p, states, path, decisions, complexity, reached = plane.start, [plane.start], 0.0, 0, 0, False
        while True:
            actions = library.actions(p)
            assert rng.uniform() < learner.epsilon
            d = actions[rng.index(len(actions))]
            decisions += 1
            complexity += len(actions)
            if len(states) >= 2:
                window(states, len(states) - 2)
            p, distance, reached = move(oracle, p, d)
            states.append(p)
            path += distance
            steps += 1
            if reached:
                window(states, len(states) - 2)
                break
            if decisions >= max_decisions:
                break
        rows.append((episode, path, decisions, complexity, library.total, float(reached), steps, not reached))
    return rows


@pytest.mark.parametrize(("variant", "approximator", "scope", "name"), [
    ("sarsa-ad@0", "per-action", "region", "g1"), ("all-actions", "displacement", "region", "office"),
    ("sarsa-ad@0.25", "displacement", "everywhere", "g2"), ("sarsa", "per-action", "region", "g1")])
def test_the_compiled_run_explores_as_the_readable_world_does(variant: str, approximator: str, scope: str, name: str):
    plane = plane_of(shipped_map(name), goal_radius=1.0)
    learner = variant_config(variant, LearnerConfig(epsilon=1.0, approximator=approximator, action_scope=scope))
    seed = np.random.SeedSequence(11)
    kernel = ContinuousKernel(plane, learner, 300, seed, 40, 0)
    compiled = [(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7]) for r in kernel.advance(40)]
    assert compiled == readable_exploration(plane, learner, 300, seed, 40)
    if variant != "sarsa":
        assert compiled[-1][4] > 0  # something was discovered, so the sets' growth was compared too


@pytest.mark.parametrize(("variant", "approximator", "scope", "name", "episodes"), [
    ("sarsa-ad@0", "per-action", "region", "g1", 120), ("sarsa-ad@0", "displacement", "region", "open", 120),
    ("all-actions", "per-action", "everywhere", "office", 25), ("sarsa", "displacement", "region", "g2", 120)])
def test_the_compiled_run_learns_as_its_readable_twin_does(variant: str, approximator: str, scope: str, name: str,
                                                          episodes: int):
    """Every episode's metrics and the greedy path, to the bit: Q values, Sarsa's updates, the per-action start of
    a new action, ties, the greedy rollouts (kernel.py against learner.py)."""
    plane = plane_of(shipped_map(name))
    learner = variant_config(variant, LearnerConfig(approximator=approximator, action_scope=scope))
    seed = np.random.SeedSequence(21)
    compiled = ContinuousKernel(plane, learner, 200, seed, episodes, episodes // 3)
    readable = ReadableRun(plane, learner, 200, seed, episodes, episodes // 3)
    assert compiled.advance(episodes) == readable.advance(episodes)
    assert compiled.greedy_path() == readable.greedy_path()


def run_rows(plane, learner: LearnerConfig, episodes: int, parts: tuple[int, ...]) -> tuple[list, list]:
    kernel = ContinuousKernel(plane, learner, 1000, np.random.SeedSequence(5), episodes, 50)
    rows = []
    for n in parts:
        rows += kernel.advance(n)
        restored = ContinuousKernel(plane, learner, 1000, np.random.SeedSequence(99), episodes, 50)
        restored.restore(kernel.state())  # every part goes on in a kernel built afresh, as after a restart
        kernel = restored
    return rows, kernel.greedy_path()


@pytest.mark.parametrize("approximator", ["per-action", "displacement"])
def test_a_run_resumed_from_its_state_is_the_unbroken_run(approximator: str):
    plane = plane_of(shipped_map("g1"))
    learner = variant_config("sarsa-ad@0", LearnerConfig(approximator=approximator))
    unbroken, path = run_rows(plane, learner, 300, (300,))
    resumed, resumed_path = run_rows(plane, learner, 300, (120, 60, 120))
    assert resumed == unbroken and resumed_path == path
    assert unbroken[-1][METRIC_FIELDS.index("new_actions")] > 0


def test_the_same_seed_gives_the_same_run_and_another_seed_another():
    plane = plane_of(shipped_map("g2"))
    learner = variant_config("sarsa-ad@0", LearnerConfig())
    rows = [ContinuousKernel(plane, learner, 1000, np.random.SeedSequence(s), 100, 10).advance(100) for s in (1, 1, 2)]
    assert rows[0] == rows[1] and rows[0] != rows[2]


def test_discovery_learns_a_path_fixed_headings_cannot():
    """On the open field the 8 headings' best path is 8% above the straight line; Sarsa-AD's greedy path goes
    below that bound (the capability the continuous task is for)."""
    from adrl.continuous.optimum import shortest_path

    plane = plane_of(shipped_map("open"))
    best = shortest_path(plane).length
    theta = math.atan2(plane.goal[1] - plane.start[1], plane.goal[0] - plane.start[0])
    headings_bound = (best + plane.goal_radius) * (math.cos(theta) + math.sin(theta) * (math.sqrt(2) - 1)) \
        - plane.goal_radius
    learner = variant_config("sarsa-ad@0", LearnerConfig())
    kernel = ContinuousKernel(plane, learner, 1000, np.random.SeedSequence(0), 1500, 100)
    rows = kernel.advance(1500)
    greedy = [r[METRIC_FIELDS.index("greedy_path_length")] for r in rows
              if r[METRIC_FIELDS.index("greedy_reached")] == 1]
    assert min(greedy) < headings_bound - 0.3


def continuous_config(**world) -> ExperimentConfig:
    return ExperimentConfig(task="continuous-navigation", maps=("g1",), variants=("sarsa",), runs=1, episodes=1,
                            world=WorldSection(**world))


@pytest.mark.parametrize(("world", "named"), [
    ({"start_xy": (12.5, 15.5)}, "world.start_xy=[12.5, 15.5] is inside an obstacle"),
    ({"goal_xy": (25.0, 5.0)}, "world.goal_xy=[25.0, 5.0] is off the map"),
    ({"robot_radius": 0.0}, "world.robot_radius=0.0 is out of range"),
    ({"goal_radius": -1.0}, "world.goal_radius=-1.0 is out of range"),
    ({"step_length": 0.0}, "world.step_length=0.0 is out of range"),
    ({"headings": 2}, "world.headings=2 is out of range"),
    ({"robot_radius": 3.0}, "for robot_radius 3.0"),
    ({"slip": 0.1}, "the continuous tasks have no slip model"),
])
def test_a_bad_continuous_world_is_refused_in_one_line(world: dict, named: str):
    with pytest.raises(ConfigError) as caught:
        continuous_config(**world)
    assert named in str(caught.value) and "\n" not in str(caught.value)


def test_a_goal_the_robot_cannot_reach_is_refused():
    """A wall whose one way through is a squeeze between two diagonally touching tiles: open on tiles, closed
    to a robot with any radius."""
    walled = parse_map("name: walled\nstart: 1 1\ngoal: 7 1\ngrid:\n.....#...\n.....#...\n....#....\n....#....\n",
                       "walled")
    with pytest.raises(ConfigError, match=r"cannot be reached from start_xy \[1.0, 1.0\]"):
        plane_of(walled)


@pytest.mark.parametrize(("learner", "named"), [
    ({"approximator": "cubic"}, "approximator='cubic' is not accepted; use 'per-action' or 'displacement'"),
    ({"action_scope": "room"}, "action_scope='room' is not accepted; use 'region' or 'everywhere'"),
    ({"tilings": 0}, "tilings=0 is out of range"),
    ({"tile_width": 0.0}, "tile_width=0.0 is out of range")])
def test_a_bad_approximator_setting_is_refused_in_one_line(learner: dict, named: str):
    with pytest.raises(ConfigError, match=named):
        LearnerConfig(**learner)


def test_a_tile_task_refuses_the_continuous_keys_and_records_none_of_them():
    with pytest.raises(ConfigError, match=r"world\.goal_radius=2\.0 applies to the continuous tasks only"):
        ExperimentConfig(world=WorldSection(goal_radius=2.0))
    with pytest.raises(ConfigError, match=r"learner\.approximator='displacement' applies to the continuous tasks"):
        ExperimentConfig(learner=LearnerConfig(approximator="displacement"))
    record = ExperimentConfig().to_json()
    assert "goal_radius" not in record and "approximator" not in record
    continuous = continuous_config(goal_radius=0.75)
    assert ExperimentConfig.from_dict(__import__("json").loads(continuous.to_json())) == continuous
    assert dataclasses.replace(continuous, world=WorldSection(goal_radius=0.75)).world.goal_radius == 0.75


def test_the_same_point_is_one_key_and_points_micrometres_apart_are_not():
    """point_key identifies a discovered displacement and a rollout's revisit: the same point computed in another
    order (apart in its last bits), one action or one state; a coordinate apart by micrometres, another."""
    from adrl.continuous.moves import QUANTUM, point_key

    rng = np.random.default_rng(4)
    for x, y in rng.uniform(-50.0, 50.0, size=(200, 2)).tolist():
        assert point_key(x, y) == point_key(x + 1e-12, y - 1e-12)
        keys = {point_key(x, y), point_key(x + 3 * QUANTUM, y), point_key(x, y + 3 * QUANTUM),
                point_key(-x, y), point_key(x, -y), point_key(y, x)}
        assert len(keys) == 6
    assert point_key(0.0, 0.0) == 0 and point_key(0.0, 2 * QUANTUM) != 0 and point_key(2 * QUANTUM, 0.0) != 0


def test_a_discovery_is_offered_in_its_own_one_step_square_and_no_other():
    """ActionLibrary.region (the readable rule of 'region' scope): the same square, the same actions; a
    neighbouring square in x or in y, or far away, none of them; everywhere: the same in all."""
    plane = plane_of(shipped_map("open"))
    library = ActionLibrary(plane)
    found_at, d = (3.2, 4.7), (1.5, 0.5)
    library.add(found_at, d)
    for p, offered in (((3.9, 4.1), True), ((3.01, 4.99), True), ((4.2, 4.7), False), ((3.2, 5.3), False),
                       ((2.5, 4.7), False), ((3.2, 3.9), False), ((15.5, 12.2), False)):
        assert (d in library.actions(p)) is offered, p
    assert len({library.region((x + 0.5, y + 0.5)) for x in range(20) for y in range(20)}) == 400
    everywhere = ActionLibrary(plane, everywhere=True)
    everywhere.add(found_at, d)
    assert all(d in everywhere.actions((x + 0.5, y + 0.5)) for x in range(20) for y in range(20))


def compiled_rows(config: LaunchConfig) -> list[tuple]:
    """The same run on the compiled kernel the experiments use (adrl/continuous/run.py, the team's team_run.py)."""
    agent, plane = config.agents[0], config.world.plane(resolve_map(config.world.map))
    learner = variant_config(agent.learner, config.agent_learner_config(agent))
    seeds = agent_seeds(run_seed_of(config.seed, config.run), len(config.agents))
    if config.world.task == TEAM_TASK:
        kernel: ContinuousKernel | ContinuousTeam = ContinuousTeam(plane, learner, config.world.max_decisions, seeds,
                                                                  config.episodes, config.greedy_every)
    else:
        kernel = ContinuousKernel(plane, learner, config.world.max_decisions, seeds[0], config.episodes,
                                  config.greedy_every)
    return [tuple(row) for row in kernel.advance(config.episodes)]


def test_a_continuous_launch_file_runs_in_process_as_the_compiled_run():
    """The launch file's run without ROS (what the nodes must reproduce: tests/ros/test_continuous_nodes.py) is the
    experiments' compiled run of the same seed, episode by episode, greedy rollouts included."""
    for name in ("continuous_navigation.yaml", "continuous_box_pushing.yaml"):
        config = dataclasses.replace(LaunchConfig.load(ROOT / "launch" / name), episodes=6, greedy_every=3)
        assert metric_rows(run_in_process(config)) == compiled_rows(config), name
