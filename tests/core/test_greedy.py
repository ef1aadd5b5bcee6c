"""The greedy path (issue #14): the learned policy rolled out from the start, without exploring or learning."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

from adrl.experiments.config import box_pushing_n, paper_box_pushing, paper_navigation
from adrl.experiments.jobs import Job
from adrl.experiments.runner import episodes_csv, run_job
from adrl.learners.config import LearnerConfig
from adrl.maps import TileMap
from adrl.protocol.episode import run_episode
from adrl.worlds.environment import METRIC_FIELDS, Environment
from adrl.worlds.greedy import FAILED, NOT_EVALUATED, REACHED, greedy_due
from adrl.worlds.tasks import Task

EMPTY = TileMap("empty", ("....",) * 3, (0, 0), (4, 3))


class Heads:
    """A plugin whose greedy policy is known by hand: diagonal while both gaps are open, then straight."""

    def __init__(self, task, agent, config, cost, rng):
        self.task = task

    def greedy_component(self, state):
        gx, gy = self.task.goal
        return ((gx > state[0]) - (gx < state[0]), (gy > state[1]) - (gy < state[1]))

    def act(self, obs):
        return self.greedy_component(obs.state)

    def learn(self, joint):
        return []

    def finish(self, obs):
        return []


class Paces(Heads):
    """Right on even x, left on odd x: its greedy policy comes back to the start and never reaches the goal."""

    def greedy_component(self, state):
        return (1, 0) if state[0] % 2 == 0 else (-1, 0)


class Walls(Heads):
    """Always down: at y = 0 that leaves the map, so nothing moves."""

    def greedy_component(self, state):
        return (0, -1)


def rollout_of(learner: type) -> tuple[float, int]:
    task = Task("navigation", EMPTY.goal, 1, (EMPTY.width, EMPTY.height))
    env = Environment(EMPTY, task, 1000)
    metrics = run_episode(env, [learner(task, 0, LearnerConfig(), env.oracle, None)], greedy=True)
    return metrics.greedy_path_length, metrics.greedy_reached


def test_a_greedy_rollout_measures_the_learned_path_known_by_hand():
    length, reached = rollout_of(Heads)
    assert reached == REACHED and length == pytest.approx(3 * math.sqrt(2) + 1)


@pytest.mark.parametrize("learner, length", [(Paces, 2.0), (Walls, 0.0)])
def test_a_rollout_that_comes_back_to_a_state_has_failed(learner, length):
    """The policy depends on the state alone: a revisit (or a move that goes nowhere) repeats forever."""
    assert rollout_of(learner) == (length, FAILED)


def test_the_schedule_is_every_k_episodes_and_after_the_last():
    assert [e for e in range(250) if greedy_due(e, 250, 100)] == [99, 199, 249]
    assert [e for e in range(200) if greedy_due(e, 200, 100)] == [99, 199]
    assert not any(greedy_due(e, 50, 0) for e in range(50))


CASES = {
    "navigation": paper_navigation(runs=1, episodes=120, greedy_every=6),
    "box-pushing": paper_box_pushing(runs=1, episodes=120, greedy_every=4, maps=("box9",)),
    "box-pushing-backup": paper_box_pushing(runs=1, episodes=120, greedy_every=3, learner=LearnerConfig(
        alpha=0.25, gamma=0.9, epsilon=0.05, delta=0.1, q_init="backup")),
    "three-agents": box_pushing_n(3, runs=1, episodes=80, greedy_every=5),
}


@pytest.mark.parametrize("name", CASES)
def test_rollouts_are_the_same_in_every_engine_and_change_no_learning(name):
    """Compiled kernels and the readable learners give the same rollouts, byte for byte; and a run with
    rollouts learns exactly as one without (no draw, no update, no discovery, no relay)."""
    config = CASES[name]
    for variant in config.variants:
        job = Job(config.maps[0], variant, 0)
        fast = run_job((config, job, None))
        reference = run_job((dataclasses.replace(config, engine="reference"), job, None))
        assert episodes_csv([fast]) == episodes_csv([reference])
        assert fast.greedy_path == reference.greedy_path
        reached = METRIC_FIELDS.index("greedy_reached")
        outcomes = [row[reached] for row in fast.rows]
        assert [e for e, o in enumerate(outcomes) if o != NOT_EVALUATED] == [
            e for e in range(config.episodes) if greedy_due(e, config.episodes, config.greedy_every)]
        without = run_job((dataclasses.replace(config, greedy_every=0), job, None))
        learning = METRIC_FIELDS.index("greedy_path_length")
        assert [row[:learning] for row in without.rows] == [row[:learning] for row in fast.rows]
        assert all(row[reached] == NOT_EVALUATED for row in without.rows)


def test_the_summary_tests_the_greedy_path_like_the_other_metrics(tmp_path):
    from adrl.experiments.runner import run_experiment

    config = paper_box_pushing(runs=4, episodes=200, window=100, greedy_every=20, workers=1)
    out = run_experiment(config, tmp_path / "run", show_progress=False, figures=False)
    entry = json.loads((out / "summary.json").read_text())["maps"]["box9"]
    greedy = entry["jal-ad@0.1"]["greedy_path_length"]
    assert greedy["rollouts"] == 4 * 5 and 0 <= greedy["failed"] <= greedy["rollouts"]
    assert set(greedy["vs_jal"]) >= {"diff", "p", "hedges_g", "significant"}
    assert greedy["plateau"] is not None and "greedy_path_length" in entry["jal"]
