"""The pushing team on a continuous plane (adrl/continuous/team*.py): the pushes split as the tile task's, runs are
seeded and resume byte for byte, the team learns to push the box home and discovers combined pushes, and bad
teams are refused in one line."""

from __future__ import annotations

import numpy as np
import pytest

from adrl.continuous.plane import plane_of
from adrl.continuous.team import NO_PUSH, combine
from adrl.continuous.team_run import ContinuousTeam
from adrl.errors import ConfigError
from adrl.experiments.config import ExperimentConfig
from adrl.learners.config import LearnerConfig
from adrl.learners.variants import variant_config
from adrl.maps import shipped_map
from adrl.worlds.environment import METRIC_FIELDS

BOX = LearnerConfig(alpha=0.25, gamma=0.9, epsilon=0.01, delta=0.1)


def test_an_agents_two_pushes_combine_along_one_axis_or_not_at_all():
    assert combine((0, 1), (0, 1)) == (0, 2)
    assert combine((1, -1), NO_PUSH) == (1, -1) and combine(NO_PUSH, (0, 1)) == (0, 1)
    assert combine((0, 1), (0, -1)) == NO_PUSH
    assert combine((0, 1), (1, 1)) is None  # x then y: no single push of this agent does both


def team(n: int, variant: str, approximator: str = "per-action", seed: int = 3, episodes: int = 300) -> ContinuousTeam:
    learner = variant_config(variant, LearnerConfig(**{**BOX.__dict__, "approximator": approximator}))
    return ContinuousTeam(plane_of(shipped_map("box9")), learner, 500, np.random.SeedSequence(seed).spawn(n),
                          episodes, 50)


@pytest.mark.parametrize(("n", "approximator"), [(2, "per-action"), (3, "displacement")])
def test_a_team_run_resumed_from_its_state_is_the_unbroken_run(n: int, approximator: str):
    unbroken = team(n, "jal-ad@0.1", approximator)
    rows, path = unbroken.advance(300), unbroken.greedy_path()
    parted = team(n, "jal-ad@0.1", approximator)
    resumed = parted.advance(110)
    for part in (90, 100):
        fresh = team(n, "jal-ad@0.1", approximator, seed=99)
        fresh.restore(parted.state())  # every part in a run built afresh, as after a restart
        parted = fresh
        resumed += parted.advance(part)
    assert resumed == rows and parted.greedy_path() == path
    assert rows[-1][METRIC_FIELDS.index("new_actions")] > 0


def test_the_same_seeds_give_the_same_team_run_and_others_another():
    runs = [team(2, "jal", seed=s, episodes=80).advance(80) for s in (1, 1, 2)]
    assert runs[0] == runs[1] and runs[0] != runs[2]


@pytest.mark.parametrize("n", [2, 4])
def test_the_team_learns_to_push_the_box_to_the_goal(n: int):
    kernel = team(n, "jal-ad@0.1", episodes=400)
    rows = kernel.advance(400)
    reached = [r[METRIC_FIELDS.index("greedy_reached")] for r in rows if r[METRIC_FIELDS.index("greedy_reached")] >= 0]
    assert reached[-1] == 1
    path = kernel.greedy_path()
    plane = kernel.plane
    assert np.hypot(path[-1][0] - plane.goal[0], path[-1][1] - plane.goal[1]) <= plane.goal_radius + 1e-9
    assert rows[-1][METRIC_FIELDS.index("sample_complexity")] >= 5 * n  # each agent's five pushes at least


@pytest.mark.parametrize(("overrides", "named"), [
    ({"num_agents": 1}, "takes 2..4 agents, got num_agents=1"),
    ({"num_agents": 5}, "takes 2..4 agents, got num_agents=5"),
    ({"world": __import__("adrl.experiments.config", fromlist=["WorldSection"]).WorldSection(slip=0.1)},
     "the continuous tasks have no slip model"),
])
def test_a_team_the_continuous_task_cannot_take_is_refused_in_one_line(overrides: dict, named: str):
    with pytest.raises(ConfigError) as caught:
        ExperimentConfig(**{"task": "continuous-box-pushing", "maps": ("box9",), "variants": ("jal",), "num_agents": 2,
                            **overrides})
    assert named in str(caught.value) and "\n" not in str(caught.value)


@pytest.mark.parametrize(("n", "variant", "approximator", "episodes"), [
    (2, "jal-ad@0.1", "per-action", 150), (2, "jal-ad@0", "displacement", 150), (3, "jal-ad@0.1", "per-action", 40),
    (2, "jal", "per-action", 80)])
def test_the_compiled_team_learns_as_its_readable_twin_does(n: int, variant: str, approximator: str, episodes: int):
    """Every episode's metrics and the greedy path, to the bit: the expected values over the counted pushes, each
    agent's stream, Sarsa's updates, the split of a discovery and each agent's start of it (team_kernel.py against
    team_learner.py)."""
    from adrl.continuous.team_learner import ReadableTeam

    learner = variant_config(variant, LearnerConfig(**{**BOX.__dict__, "approximator": approximator,
                                                       "epsilon": 0.2}))
    plane, seeds = plane_of(shipped_map("box9")), np.random.SeedSequence(8).spawn(n)
    compiled = ContinuousTeam(plane, learner, 300, seeds, episodes, episodes // 4)
    readable = ReadableTeam(plane, learner, 300, seeds, episodes, episodes // 4)
    rows = compiled.advance(episodes)
    assert rows == readable.advance(episodes)
    assert compiled.greedy_path() == readable.greedy_path()
    if variant != "jal":
        assert rows[-1][METRIC_FIELDS.index("new_actions")] > 0
