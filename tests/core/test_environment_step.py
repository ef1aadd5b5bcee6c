"""The environment's step: where a joint action leads, its reward, the episode's figures, relays and refusals."""

from __future__ import annotations

import math
import pickle

import pytest

from adrl.errors import ProtocolError
from adrl.learners.registry import build_environment
from adrl.maps import TileMap
from adrl.worlds.environment import Discovery, Environment, EpisodeMetrics
from adrl.worlds.tasks import Task

# 4 x 3 corners wide open but for the tile at (1, 1)-(2, 2); start (0, 0), goal (3, 0)
WALLED = TileMap("walled", ("...", ".#."), (0, 0), (3, 0))
OPEN = TileMap("open", ("....",) * 3, (0, 0), (4, 0))


def navigation(tile_map=OPEN, max_decisions=10, engine="reference"):
    return build_environment(tile_map, Task("navigation", tile_map.goal, 1), max_decisions, engine)


def test_a_move_changes_the_state_and_every_figure_of_the_episode():
    env = navigation()
    first = env.reset()
    assert (first.episode, first.step, first.state, first.reward, first.terminal, first.truncated) == \
        (0, 0, (0, 0), 0.0, False, False)
    obs = env.step(((1, 1),))
    assert (obs.episode, obs.step, obs.state, obs.reward, obs.terminal, obs.truncated) == \
        (0, 1, (1, 1), 0.0, False, False)
    assert env.last_distance == pytest.approx(math.sqrt(2))
    obs = env.step(((1, -1),))
    m = env.metrics
    assert obs.state == (2, 0) and m.decisions == 2 and m.path_length == pytest.approx(2 * math.sqrt(2))
    assert m.sample_complexity == 16, "8 atomic moves seen at each of the two decisions"
    assert env.total_steps == 2 and m.episode_return == 0.0


def test_the_goal_pays_one_and_is_terminal_not_truncated():
    env = navigation(max_decisions=4)
    env.reset()
    for _ in range(3):
        assert env.step(((1, 0),)).reward == 0.0
    obs = env.step(((1, 0),))
    assert obs.state == (4, 0) and obs.reward == 1.0 and obs.terminal and not obs.truncated
    m = env.end_episode()
    assert m.episode_return == 1.0 and m.path_length == 4.0 and not m.truncated and m.steps == 4


def test_the_cap_on_decisions_truncates_an_episode():
    env = navigation(max_decisions=2)
    env.reset()
    assert not env.step(((0, 1),)).truncated
    obs = env.step(((0, -1),))
    assert obs.truncated and not obs.terminal and obs.state == (0, 0)
    m = env.end_episode()
    assert m.truncated and m.decisions == 2 and m.steps == 2
    # the next episode starts over at the start, numbered on; total steps keep counting
    again = env.reset()
    assert again.episode == 1 and again.state == (0, 0) and env.metrics.decisions == 0
    env.step(((1, 0),))
    assert env.end_episode().steps == 3


def test_a_blocked_move_stays_pays_the_tasks_blocked_reward_and_moves_nothing():
    env = navigation(WALLED)
    env.reset()
    env.step(((1, 1),))
    obs = env.step(((1, 1),))  # across the obstacle tile
    assert obs.state == (1, 1) and obs.reward == 0.0 and env.last_distance == 0.0
    box = Environment(WALLED, Task("box-pushing", WALLED.goal, 2), max_decisions=10)
    box.reset()
    state, reward, distance = box.transition((0, 0), ((-1,), (-1,)))  # off the map
    assert (state, reward, distance) == ((0, 0), -1.0, 0.0)


def test_a_joint_action_that_moves_nothing_is_a_zero_step():
    box = Environment(OPEN, Task("box-pushing", OPEN.goal, 2), max_decisions=10)
    box.reset()
    assert box.transition((2, 1), ((0,), (0,))) == ((2, 1), 0.0, 0.0)
    assert box.transition((2, 1), ((1,), (1,))) == ((3, 2), 0.0, pytest.approx(math.sqrt(2)))


def test_transition_changes_nothing():
    env = navigation()
    env.reset()
    assert env.transition((3, 0), ((1, 0),)) == ((4, 0), 1.0, 1.0)
    assert env.state == (0, 0) and env.metrics.decisions == 0 and env.total_steps == 0


def test_reported_discoveries_grow_the_ledger_and_are_relayed_once():
    env = navigation()
    env.reset()
    found = Discovery(0, 0, 1, (0, 0), ((2, 0),))
    env.report([found])
    assert env.sets.get((0, 0))[0][-1] == (2, 0)
    assert env.step(((1, 0),)).discoveries == (found,)
    assert env.step(((1, 0),)).discoveries == ()
    assert env.end_episode().new_actions == 1
    env.report([found])
    assert env.reset().discoveries == (found,), "a report after the last step is relayed with the next episode"


def test_a_component_outside_the_set_is_refused_naming_it_and_the_accepted_ones():
    env = navigation()
    env.reset()
    env.check_component(0, (1, 0))
    with pytest.raises(ProtocolError, match=r"action \[2, 0\] of agent 0 is not in its set at state \(0, 0\); "
                                            r"accepted are \[\[") as err:
        env.check_component(0, (2, 0))
    assert "[1, 0]" in str(err.value)
    with pytest.raises(ProtocolError, match=r"agent index 1 is unknown; this run has agents 0\.\.0"):
        env.check_component(1, (1, 0))
    with pytest.raises(ProtocolError, match=r"agent index -1 is unknown"):
        env.check_component(-1, (1, 0))


def test_a_component_granted_with_the_same_answer_is_accepted_at_its_state_only():
    env = navigation()
    env.reset()
    granted = [Discovery(0, 0, 0, (0, 0), ((2, 0),))]
    env.check_component(0, (2, 0), granted=granted)
    with pytest.raises(ProtocolError):
        env.check_component(0, (2, 0), granted=[Discovery(0, 0, 0, (1, 0), ((2, 0),))])
    with pytest.raises(ProtocolError):
        env.check_component(0, (2, 0), granted=[Discovery(0, 0, 0, (0, 0), ((3, 0),))])
    # the rollouts check at their own state
    env.sets.add((1, 0), ((2, 0),))
    env.check_component(0, (2, 0), state=(1, 0))
    with pytest.raises(ProtocolError, match=r"at state \(0, 0\)"):
        env.check_component(0, (2, 0))


def test_box_pushing_team_components_are_checked_per_agent():
    box = Environment(OPEN, Task("box-pushing", OPEN.goal, 2), max_decisions=10)
    box.reset()
    box.check_component(1, (1,))
    with pytest.raises(ProtocolError, match="of agent 1 is not in its set"):
        box.check_component(1, (5,))


def test_a_pickled_environment_rebuilds_its_compiled_move():
    compiled = build_environment(OPEN, Task("box-pushing", OPEN.goal, 2), 10, "compiled")
    assert compiled.move is not None
    assert compiled.__getstate__()["move"] is None
    again = pickle.loads(pickle.dumps(compiled))
    assert again.move is not None and again.compiled_move is compiled.compiled_move
    compiled.reset()
    again.reset()
    assert again.transition((0, 0), ((1,), (1,))) == compiled.transition((0, 0), ((1,), (1,)))
    reference = pickle.loads(pickle.dumps(navigation()))
    assert reference.move is None and reference.tile_map == OPEN


def test_metrics_rows_name_every_figure():
    row = EpisodeMetrics(3, path_length=2.5, decisions=4).as_row()
    assert row["episode"] == 3 and row["path_length"] == 2.5 and row["decisions"] == 4
    assert row["greedy_reached"] == -1 and row["truncated"] is False and row["greedy_success"] == -1.0 and len(row) == 11


def test_a_new_environment_stands_at_the_maps_start():
    assert navigation(WALLED).state == (0, 0)
    shifted = TileMap("shifted", ("...", "..."), (1, 2), (3, 0))
    assert navigation(shifted).state == (1, 2)


def test_a_compiled_runs_array_reads_back_as_the_rows_of_its_episodes_metrics():
    """array_metric_rows, which every compiled kernel's rows go through, gives each metric its own type and value,
    as EpisodeMetrics' rows do: integer counts, the truncated flag a bool, a not-evaluated greedy rollout -1."""
    import dataclasses

    import numpy as np

    from adrl.worlds.environment import METRIC_FIELDS, array_metric_rows

    metrics = [EpisodeMetrics(0, 12.5, 7, 56, 3, 1.0, 7, False, 0.0, -1, -1.0),
               EpisodeMetrics(1, 4.0, 3, 24, 5, 0.0, 10, True, 4.0, 1, 0.7)]
    rows = [tuple(dataclasses.astuple(m)) for m in metrics]
    table = np.array([[float(v) for v in row] for row in rows])
    read = array_metric_rows(table)
    assert read == rows
    assert [[type(v) for v in row] for row in read] == [[type(v) for v in row] for row in rows]
    assert len(METRIC_FIELDS) == table.shape[1] and array_metric_rows(table[:0]) == []
