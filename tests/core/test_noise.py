"""Noisy actions (docs/design.md, "Noisy actions"): each slip model does what its formula says, the
learners learn from where a decision ended and how long it took, the greedy evaluation never touches the
learning streams, bad settings are refused in one line, and the compiled kernels (the team kernel, and
navigation's own) draw the same slips as the readable reference, byte for byte."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from adrl.errors import ConfigError
from adrl.experiments.config import ExperimentConfig, WorldSection, paper_box_pushing, paper_navigation
from adrl.experiments.runner import run_jobs
from adrl.geometry import CostOracle
from adrl.learners.config import LearnerConfig
from adrl.learners.jal import JointActionLearner
from adrl.maps import ATOMIC_MOVES, parse_map
from adrl.rng import RandomStream, env_seeds, run_seed_of
from adrl.worlds.environment import METRIC_FIELDS, Environment, StateObservation
from adrl.worlds.slip import Slip, check_slip, slipped
from adrl.worlds.tasks import Task

OPEN = parse_map("name: open\nstart: 0 0\ngoal: 9 9\ngrid:\n" + "..........\n" * 10)
WALLED = parse_map("name: walled\nstart: 0 0\ngoal: 6 6\ngrid:\n......\n......\n..#...\n......\n......\n......\n")


def stream(seed: int = 0) -> RandomStream:
    return RandomStream(np.random.SeedSequence(seed))


def outcomes(tile_map, kind: str, model: str, p: float, state, joint, trials: int, agents: int = 1) -> Counter:
    task = Task(kind, tile_map.goal, agents, (tile_map.width, tile_map.height))
    env = Environment(tile_map, task, 100)
    s, slip = stream(), check_slip(p, model, kind)
    return Counter(slipped(slip, task, env.oracle, env.transition, state, joint, s).reached for _ in range(trials))


def test_drift_ends_at_the_intended_end_or_at_one_of_its_reachable_neighbours_uniformly():
    counts = outcomes(OPEN, "navigation", "drift", 0.3, (4, 4), ((1, 1),), 40_000)
    neighbours = {(5 + dx, 5 + dy) for dx, dy in ATOMIC_MOVES} - {(4, 4)}
    assert set(counts) == neighbours | {(5, 5)}
    assert abs(counts[(5, 5)] / 40_000 - 0.7) < 0.01
    drifted = [counts[n] / 40_000 for n in neighbours]
    assert max(drifted) - min(drifted) < 0.01 and abs(sum(drifted) - 0.3) < 0.01


def test_drift_never_ends_behind_an_obstacle_it_cannot_reach_in_a_straight_line():
    oracle = CostOracle(WALLED)
    counts = outcomes(WALLED, "navigation", "drift", 0.5, (1, 1), ((1, 0),), 5000)
    assert all(math.isfinite(oracle((1, 1), end)) for end in counts)
    assert (3, 2) not in counts or math.isfinite(oracle((1, 1), (3, 2)))


def test_a_stalled_segment_ends_at_a_corner_it_passed_and_succeeds_with_probability_one_minus_p_to_the_units():
    p, trials = 0.1, 40_000
    counts = outcomes(OPEN, "navigation", "stall", p, (0, 0), ((6, 3),), trials)  # 6 units, corners at j * (2, 1)
    assert set(counts) <= {(0, 0), (2, 1), (4, 2), (6, 3)}
    assert abs(counts[(6, 3)] / trials - (1 - p) ** 6) < 0.01
    atomic = outcomes(OPEN, "navigation", "stall", p, (0, 0), ((1, 1),), trials)  # one unit, straight or diagonal
    assert set(atomic) == {(0, 0), (1, 1)} and abs(atomic[(1, 1)] / trials - (1 - p)) < 0.01


def test_each_push_fails_on_its_own_and_the_box_moves_by_the_pushes_that_happened():
    box = parse_map("name: b\nstart: 2 2\ngoal: 4 4\ngrid:\n.....\n.....\n.....\n.....\n.....\n")
    counts = outcomes(box, "box-pushing", "push", 0.25, (2, 2), ((1,), (1,)), 40_000, agents=2)
    expected = {(3, 3): 0.75 * 0.75, (3, 2): 0.75 * 0.25, (2, 3): 0.25 * 0.75, (2, 2): 0.25 * 0.25}
    assert set(counts) == set(expected)
    assert all(abs(counts[k] / 40_000 - v) < 0.01 for k, v in expected.items())


def test_a_blocked_or_empty_decision_never_slips_and_draws_nothing():
    task = Task("navigation", WALLED.goal, 1, (6, 6))
    env = Environment(WALLED, task, 100)
    s = stream()
    before = s.generator.bit_generator.state
    outcome = slipped(check_slip(0.9, "drift", "navigation"), task, env.oracle, env.transition, (0, 0), ((-1, 0),), s)
    assert outcome.reached == outcome.intended == (0, 0) and s.unread == 0
    assert s.generator.bit_generator.state == before


def test_without_a_slip_the_environment_has_no_stream_and_draws_nothing():
    env = Environment(OPEN, Task("navigation", OPEN.goal, 1), 100, seed=run_seed_of(0, 0))
    assert env.streams is None and env.rollouts == 1


def test_the_environments_streams_are_independent_of_every_agents():
    from adrl.rng import agent_seeds

    run = run_seed_of(7, 3)
    agents = [RandomStream(s).uniform() for s in agent_seeds(run, 16)]
    env = [RandomStream(s).uniform() for s in env_seeds(run)]
    assert len(set(agents + env)) == 18


def test_a_learner_discounts_by_the_duration_the_decision_took_and_learns_at_the_state_it_reached():
    task = Task("navigation", OPEN.goal, 1, (10, 10))
    config = LearnerConfig(alpha=1.0, gamma=0.5, epsilon=0.0, discovery="none")
    learner = JointActionLearner(task, 0, config, CostOracle(OPEN), stream())
    learner.act(StateObservation(0, 0, (0, 0), 0.0, False, False, ()))
    learner.learn(((1, 1),))
    reached = (2, 2)  # aimed at (1, 1), drifted to (2, 2): the move made is 2 sqrt(2) long
    component = learner.act(StateObservation(0, 1, reached, 0.0, False, False, ()))
    learner.learn(((component,),))
    later = learner.q[reached][((component),)]
    assert learner.q[(0, 0)][((1, 1),)] == pytest.approx(0.5 ** math.sqrt(8) * later, rel=1e-12)  # not 0.5 ** sqrt(2)


@pytest.mark.parametrize("setting, message", [
    ({"world": {"slip": 1.0}}, "world.slip=1.0 is out of range; accepted is [0.0, 1.0)"),
    ({"world": {"slip": -0.5}}, "world.slip=-0.5 is out of range; accepted is [0.0, 1.0)"),
    ({"world": {"slip": 0.1, "slip_model": "wobble"}},
     "world.slip_model='wobble' is unknown; accepted are drift, stall, push"),
    ({"world": {"slip": 0.1, "slip_model": "push"}},
     "world.slip_model='push' does not fit task 'navigation' (it moves the agent); accepted are drift, stall"),
    ({"task": "box-pushing", "num_agents": 2, "maps": ["box9"], "variants": ["jal"],
      "world": {"slip": 0.1, "slip_model": "stall"}},
     "world.slip_model='stall' does not fit task 'box-pushing' (it moves the box); accepted are push"),
    ({"greedy_rollouts": 0}, "greedy_rollouts=0 is out of range; accepted is [1, 10000]"),
    ({"learner": {"window_states": "planned"}}, "learner.window_states: input should be 'reached' or 'intended', got 'planned'"),
])
def test_a_bad_slip_setting_is_refused_in_one_line_naming_it(setting, message):
    with pytest.raises(ConfigError) as err:
        ExperimentConfig.from_dict(setting)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_the_command_line_refuses_a_bad_slip_in_one_line_without_a_traceback():
    adrl = str(Path(sys.executable).parent / "adrl")
    result = subprocess.run([adrl, "run", "--slip", "1.5", "--runs", "1", "--episodes", "1"], capture_output=True,
                            text=True)
    assert result.returncode != 0 and "Traceback" not in result.stderr
    assert "world.slip=1.5 is out of range; accepted is [0.0, 1.0)" in result.stderr.strip().splitlines()[-1]


def learning_columns(rows: list[tuple]) -> list[tuple]:
    keep = [i for i, name in enumerate(METRIC_FIELDS) if not name.startswith("greedy")]
    return [tuple(r[i] for i in keep) for r in rows]


@pytest.mark.parametrize("engine", ["reference", "compiled"])
def test_greedy_evaluations_under_noise_never_touch_what_the_learners_see(engine):
    base = paper_navigation(maps=("g1",), variants=("sarsa",), runs=1, episodes=500, workers=1, engine=engine,
                            checkpoint_period=0, world=WorldSection(slip=0.2, slip_model="drift"))
    often, never = (run_jobs(dataclasses.replace(base, greedy_every=every))[0].rows for every in (50, 0))
    assert learning_columns(often) == learning_columns(never)
    evaluated = [r for r in often if r[METRIC_FIELDS.index("greedy_reached")] >= 0]
    rates = {r[METRIC_FIELDS.index("greedy_success")] for r in evaluated}
    assert len(evaluated) == 10 and rates <= {k / 10 for k in range(11)} and rates - {0.0, 1.0}


NOISY_CASES = [  # (experiment, seed): both models, both Q initialisations, both options, box pushing
    (paper_navigation(world=WorldSection(slip=0.2, slip_model="drift")), 3),
    (paper_navigation(world=WorldSection(slip=0.1, slip_model="stall"),
                      learner=LearnerConfig(alpha=0.125, gamma=0.9, epsilon=0.15, q_init="backup")), 4),
    (paper_navigation(world=WorldSection(slip=0.3, slip_model="drift"), learner=LearnerConfig(
        alpha=0.125, gamma=0.9, epsilon=0.15, window_states="intended", success_weighted=True)), 5),
    (paper_navigation(maps=("g2",), world=WorldSection(slip=0.2, slip_model="stall"), learner=LearnerConfig(
        alpha=0.125, gamma=0.9, epsilon=0.15, success_weighted=True, q_init="backup")), 6),
    (paper_box_pushing(world=WorldSection(slip=0.3)), 1),
    (paper_box_pushing(world=WorldSection(slip=0.1), learner=LearnerConfig(
        alpha=0.25, gamma=0.9, epsilon=0.01, delta=0.1, window_states="intended", success_weighted=True)), 2),
    (paper_box_pushing(task="box-pushing-n", num_agents=3, world=WorldSection(slip=0.2), variants=("jal-ad@0.1",)), 7),
]


@pytest.mark.parametrize("config, seed", NOISY_CASES, ids=[f"{c.task}-{c.world.slip}-{s}" for c, s in NOISY_CASES])
def test_the_compiled_kernel_draws_the_slips_the_reference_draws_byte_for_byte(config, seed):
    navigation = config.task == "navigation"
    short = dataclasses.replace(config, runs=2, episodes=100 if navigation else 120, maps=config.maps[:1], workers=1,
                                checkpoint_period=0, seed=seed, greedy_every=40,
                                variants=("sarsa", "sarsa-ad@0") if navigation else config.variants)
    reference = [r.rows for r in run_jobs(dataclasses.replace(short, engine="reference"))]
    compiled = [r.rows for r in run_jobs(dataclasses.replace(short, engine="compiled"))]
    assert compiled == reference
    calm = [r.rows for r in run_jobs(dataclasses.replace(short, engine="compiled", world=WorldSection()))]
    assert learning_columns(calm[0]) != learning_columns(reference[0])  # the slips did happen


def test_a_slip_of_zero_draws_nothing_and_changes_nothing():
    base = paper_box_pushing(runs=2, episodes=200, workers=1, checkpoint_period=0, engine="reference")
    zero = dataclasses.replace(base, world=WorldSection(slip=0.0, slip_model="push"), greedy_rollouts=7)
    assert [r.rows for r in run_jobs(zero)] == [r.rows for r in run_jobs(base)]
    assert Slip(0.0, "push").on is False


NAVIGATION_SLIPS = [  # (model, p, variant, q_init, seed): both models, both Q initialisations, discovery on and off
    ("drift", 0.2, "sarsa-ad@0", "state", 1), ("drift", 0.3, "sarsa-ad@1", "backup", 2),
    ("stall", 0.1, "sarsa", "backup", 3), ("stall", 0.3, "all-actions", "state", 4),
]


def navigation_kernels(model: str, p: float, variant: str, q_init: str, seed: int, episodes: int = 300):
    """Navigation's own kernel and the team kernel (a team of one) on the same slipping run of G1."""
    from adrl.kernels.navigation_run import NavigationKernel
    from adrl.kernels.team_run import TeamKernel
    from adrl.learners.compiled import member
    from adrl.maps import resolve_map
    from adrl.rng import agent_seeds

    tile_map, run_seed = resolve_map("g1"), np.random.SeedSequence(seed)
    one = member(0, variant, LearnerConfig(alpha=0.25, gamma=0.9, epsilon=0.1, q_init=q_init))
    slip = Slip(p, model)
    own = NavigationKernel(tile_map, one, 1000, agent_seeds(run_seed, 1)[0], episodes, 40, slip, run_seed)
    team = TeamKernel(tile_map, Task("navigation", tile_map.goal, 1), [one], 1000, agent_seeds(run_seed, 1), episodes,
                      40, slip, run_seed)
    return own, team


@pytest.mark.parametrize("model, p, variant, q_init, seed", NAVIGATION_SLIPS)
def test_navigations_own_kernel_slips_as_the_team_kernel_does_byte_for_byte(model, p, variant, q_init, seed):
    """The team kernel is held to the reference above; navigation's own kernel, which the runner picks for these
    runs, draws the same slips, learns the same durations and evaluates with the same rollouts."""
    own, team = navigation_kernels(model, p, variant, q_init, seed)
    rows = own.advance(300)
    assert rows == team.advance(300)
    assert own.greedy_path() == team.greedy_path()
    calm, _ = navigation_kernels(model, 0.0, variant, q_init, seed)
    calm_rows = calm.advance(300)
    assert learning_columns(calm_rows) != learning_columns(rows)  # the slips did happen
    greedy = [i for i, name in enumerate(METRIC_FIELDS) if name.startswith("greedy")]
    assert [[r[i] for i in greedy] for r in calm_rows] != [[r[i] for i in greedy] for r in rows]


def test_a_slipping_navigation_kernel_goes_on_from_its_checkpoints_to_the_same_episodes():
    """The slip streams are part of the kernel's state: a run parted at checkpoints, each part in a kernel built
    afresh (as after a restart), equals the run in one piece."""
    whole, _ = navigation_kernels("drift", 0.2, "sarsa-ad@0", "state", 7)
    rows = whole.advance(300)
    kernel, parted = navigation_kernels("drift", 0.2, "sarsa-ad@0", "state", 7)[0], []
    for n in (90, 110, 100):
        parted += kernel.advance(n)
        fresh, _ = navigation_kernels("drift", 0.2, "sarsa-ad@0", "state", 99)
        fresh.restore(kernel.state())
        kernel = fresh
    assert parted == rows


@pytest.mark.parametrize("options, kernel", [({}, "NavigationKernel"), ({"window_states": "intended"}, "TeamKernel"),
                                             ({"success_weighted": True}, "TeamKernel")])
def test_a_slipping_navigation_run_goes_to_navigations_own_kernel_unless_its_learners_take_a_noise_option(options,
                                                                                                          kernel):
    from adrl.experiments.jobs import jobs_of
    from adrl.experiments.runner import compiled_kernel

    config = paper_navigation(world=WorldSection(slip=0.2, slip_model="stall"),
                              learner=LearnerConfig(alpha=0.125, gamma=0.9, epsilon=0.15, **options))
    assert type(compiled_kernel(config, jobs_of(config)[0])).__name__ == kernel
