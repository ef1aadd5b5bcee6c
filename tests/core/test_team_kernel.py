"""The compiled team kernel and the compiled agent learner give the reference learners' numbers, byte for
byte: box-pushing and box-pushing-n, n = 2, 3, 4, several seeds, both Q initialisations, a map with
obstacles beside the goal, mixed teams, and sets that outgrow their first room."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from adrl.experiments.config import paper_box_pushing
from adrl.experiments.runner import run_experiment, uses_compiled_kernel
from adrl.kernels import tables
from adrl.kernels.base import pcg64_state
from adrl.learners.config import LearnerConfig
from adrl.learners.registry import build_team_run
from adrl.protocol.episode import run_episode
from adrl.worlds.environment import METRIC_FIELDS

GOAL_IN_A_CORNER = """\
name: goal-in-a-corner
start: 0 0
goal: 6 6
grid:
......
....#.
......
.#..#.
......
......
"""
"""Obstacles on two sides next to the goal's tile: blocked pushes and discoveries around the goal."""


def csv_of(tmp_path: Path, config, name: str) -> bytes:
    """episodes.csv, with the greedy paths (paths.json) appended: both must match."""
    out = run_experiment(config, tmp_path / name, show_progress=False, figures=False)
    return (out / "episodes.csv").read_bytes() + (out / "paths.json").read_bytes()


CASES = [
    ("box-pushing", 2, "box9", "state", 0, 400),
    ("box-pushing", 2, "box9", "backup", 3, 400),
    ("box-pushing", 2, "corner", "state", 1, 300),
    ("box-pushing-n", 2, "box9", "backup", 4, 300),
    ("box-pushing-n", 3, "corner", "state", 2, 200),
    ("box-pushing-n", 3, "box9", "backup", 5, 200),
    ("box-pushing-n", 4, "box9", "state", 6, 60),
]


@pytest.mark.parametrize("task, agents, map_name, q_init, seed, episodes", CASES)
def test_the_compiled_team_kernel_equals_the_reference(tmp_path, task, agents, map_name, q_init, seed, episodes):
    map_spec = "box9"
    if map_name == "corner":
        map_spec = str(tmp_path / "corner.map")
        Path(map_spec).write_text(GOAL_IN_A_CORNER)
    learner = LearnerConfig(alpha=0.25, gamma=0.9, epsilon=0.05, delta=0.1, q_init=q_init)
    base = paper_box_pushing(task=task, num_agents=agents, maps=(map_spec,), variants=("jal", "jal-ad@0.1"),
                             runs=2, episodes=episodes, window=10, seed=seed, workers=1, learner=learner,
                             checkpoint_period=0)
    assert uses_compiled_kernel(base) and not uses_compiled_kernel(dataclasses.replace(base, engine="reference"))
    fast = csv_of(tmp_path, base, "compiled")
    assert fast == csv_of(tmp_path, dataclasses.replace(base, engine="reference"), "reference")
    table = fast.decode().partition("\n{")[0]
    assert table.count("\n") == 2 * 2 * episodes
    header, *rows = [line.split(",") for line in table.splitlines()]
    new_actions = header.index("new_actions")
    assert max(int(r[new_actions]) for r in rows if r[1] == "jal-ad@0.1") > 0, "discovery was exercised"


def metrics(engine: str, members, task="box-pushing-n", episodes=150, seed=0):
    env, agents = build_team_run(task, "box9", 1000, members, seed, 0, engine)
    rows = [tuple(getattr(m, f) for f in METRIC_FIELDS) for m in (run_episode(env, agents) for _ in range(episodes))]
    return rows, [type(a).__name__ for a in agents]


def test_a_mixed_team_of_compiled_agents_equals_the_reference():
    base = LearnerConfig(alpha=0.25, gamma=0.9, epsilon=0.05, delta=0.1)
    members = [("jal-ad@0.1", base), ("independent", base), ("jal", dataclasses.replace(base, q_init="backup"))]
    fast, kinds = metrics("compiled", members)
    reference, reference_kinds = metrics("reference", members)
    assert kinds == ["CompiledLearner"] * 3
    assert reference_kinds == ["JointActionLearner", "IndependentSarsa", "JointActionLearner"]
    assert fast == reference and fast[-1][METRIC_FIELDS.index("new_actions")] > 0


def test_sets_that_outgrow_their_room_are_widened_with_the_same_numbers(monkeypatch):
    monkeypatch.setattr(tables, "capacity", lambda task, width, height: 6)  # A0 is 5: room for one more
    members = [("jal-ad@0.1", LearnerConfig(alpha=0.25, gamma=0.9, epsilon=0.05, delta=0.1))] * 3
    fast, _ = metrics("compiled", members, episodes=200, seed=11)
    reference, _ = metrics("reference", members, episodes=200, seed=11)
    assert fast == reference and fast[-1][METRIC_FIELDS.index("new_actions")] > 3


def test_learners_outside_the_kernel_stay_on_the_reference():
    members = [("observer", LearnerConfig()), ("jal-ad", LearnerConfig())]
    _, kinds = metrics("compiled", members, task="box-pushing", episodes=0)
    assert kinds == ["Observer", "CompiledLearner"]


def test_the_compiled_random_stream_is_numpys_pcg64():
    import numba

    from adrl.kernels.base import pcg64_double

    @numba.njit
    def draws(state, n):
        out = np.empty(n)
        for i in range(n):
            out[i] = pcg64_double(state)
        return out

    for seed in range(3):
        generator = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))
        state = pcg64_state(generator)
        assert (draws(state, 10_000) == generator.random(10_000)).all()
    generator = np.random.Generator(np.random.PCG64(7))
    generator.random(10)
    assert (draws(pcg64_state(generator, unread=3), 5) == np.random.Generator(np.random.PCG64(7)).random(15)[7:12]).all()


def test_a_fresh_process_loads_the_compiled_kernels_from_the_cache():
    """Compiled once per machine (bootstrap, or the runner's parent): another process compiles nothing."""
    code = ("from adrl.kernels import warm, team_run, agent, move, navigation_run; "
            "warm.compile_all(); print(sum(len(f.stats.cache_misses) for f in (team_run.run_team, "
            "agent.step_learn, agent.step_act_component, move.step, navigation_run.run)))")
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, timeout=600)  # warm, if cold
    again = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True, timeout=120)
    assert again.stdout.strip() == "0"


def test_the_environment_moves_on_the_compiled_step_with_the_same_numbers():
    """engine 'compiled': the environment (in-process, as in the environment node) moves the box with the compiled
    step of the team kernel; the episodes are the readable Environment.step's."""
    base = LearnerConfig(alpha=0.25, gamma=0.9, epsilon=0.2, delta=0.1)
    members = [("jal-ad@0.1", base), ("jal", base)]
    env, _ = build_team_run("box-pushing-n", "box9", 1000, members, 3, 0, "compiled")
    assert env.move is not None
    fast, _ = metrics("compiled", members, episodes=120, seed=3)
    reference, _ = metrics("reference", members, episodes=120, seed=3)
    assert fast == reference
    blocked = [row for row in fast if row[METRIC_FIELDS.index("episode_return")] < 1]
    assert blocked, "blocked pushes (reward -1) were exercised"


@pytest.mark.parametrize("variant, q_init", [("sarsa", "state"), ("all-actions", "backup"), ("sarsa-ad@1", "state")])
def test_navigation_as_a_team_of_one_on_the_team_kernel_equals_navigations_kernel(variant, q_init):
    """Navigation's compiled rules run on the team kernel to the numbers of navigation's own kernel (and so
    the reference's: test_experiments.py holds that one to it)."""
    from adrl.kernels.navigation_run import NavigationKernel
    from adrl.kernels.team_run import TeamKernel
    from adrl.learners.compiled import member
    from adrl.maps import resolve_map
    from adrl.worlds.tasks import Task

    tile_map = resolve_map("g1")
    task = Task("navigation", tile_map.goal, 1, extent=(tile_map.width, tile_map.height))
    one = member(0, variant, LearnerConfig(alpha=0.25, gamma=0.9, epsilon=0.1, q_init=q_init))
    seed = np.random.SeedSequence(5)
    rows = TeamKernel(tile_map, task, [one], 1000, [seed], 300, 50).advance(300)
    assert rows == NavigationKernel(tile_map, one, 1000, seed, 300, 50).advance(300)
    assert rows[-1][METRIC_FIELDS.index("new_actions")] > 0 or variant == "sarsa"
