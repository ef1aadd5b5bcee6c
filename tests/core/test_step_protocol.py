"""The step protocol driven by hand: what each answer returns, what is refused and why, episodes and rollouts."""

from __future__ import annotations

import pytest

from adrl.errors import ProtocolError
from adrl.maps import TileMap
from adrl.protocol.env_side import EnvProtocol, Phase, RejectedInput, StepResult
from adrl.worlds.environment import Discovery, Environment
from adrl.worlds.greedy import FAILED, NOT_EVALUATED, REACHED
from adrl.worlds.tasks import Task

# 3 x 2 corners, the tile (1,0)-(2,1) an obstacle; start (0, 0), goal (2, 0)
LINE = TileMap("line", ("...",), (0, 0), (3, 0))
WALLED = TileMap("walled", (".#.", "..."), (0, 0), (3, 0))


def walker(tile_map=LINE, episodes=2, max_decisions=10, evaluate=lambda episode: False) -> EnvProtocol:
    env = Environment(tile_map, Task("navigation", tile_map.goal, 1), max_decisions=max_decisions)
    protocol = EnvProtocol(env, ("w",), episodes=episodes, evaluate=evaluate)
    protocol.start()
    return protocol


def pushers(episodes=1) -> EnvProtocol:
    tile_map = TileMap("open", ("....",) * 4, (0, 0), (4, 4))
    env = Environment(tile_map, Task("box-pushing-n", tile_map.goal, 2), max_decisions=10)
    protocol = EnvProtocol(env, ("a", "b"), episodes=episodes)
    protocol.start()
    return protocol


def refused(protocol, *args, **kw) -> RejectedInput:
    with pytest.raises(RejectedInput) as err:
        protocol.offer(*args, **kw)
    return err.value


def test_the_team_size_must_match_the_agent_ids():
    env = Environment(LINE, Task("navigation", LINE.goal, 1), max_decisions=5)
    with pytest.raises(ProtocolError, match=r"^2 agent ids for a task of 1 agents$"):
        EnvProtocol(env, ("a", "b"), episodes=1)


def test_one_step_returns_the_next_state_the_joint_action_the_state_before_and_the_distance():
    protocol = walker()
    start = protocol.observation
    assert start is not None and (start.episode, start.step, start.state) == (0, 0, (0, 0))
    assert protocol.phase == Phase.ACTIONS and protocol.joint is None
    result = protocol.offer("w", 0, 0, [1, 0])
    assert isinstance(result, StepResult)
    assert result.joint == ((1, 0),) and result.before == start and result.distance == 1.0 and result.finished is None
    assert result.observation.state == (1, 0) and result.observation.step == 1
    assert protocol.joint == ((1, 0),) and protocol.observation == result.observation


def test_a_team_steps_only_once_every_agent_has_answered_in_agent_order():
    protocol = pushers()
    assert protocol.missing() == ["a", "b"]
    assert protocol.offer("b", 0, 0, [0, 1]) is None
    assert protocol.missing() == ["a"]
    assert protocol.expected() == "waiting for the agents' answers from ['a'] at episode 0 step 0"
    result = protocol.offer("a", 0, 0, [1, 0])
    assert result.joint == ((1, 0), (0, 1)) and result.observation.state == (1, 1)
    assert protocol.missing() == ["a", "b"]


def test_a_repeated_answer_is_ignored_and_a_different_one_refused():
    protocol = pushers()
    assert protocol.offer("a", 0, 0, [1, 0]) is None
    assert protocol.offer("a", 0, 0, [1, 0]) is None
    err = refused(protocol, "a", 0, 0, [0, 1])
    assert err.reason == "duplicate" and str(err) == "agent 'a' sent a second, different action for step 0"
    assert protocol.offer("b", 0, 0, [0, 1]).joint == ((1, 0), (0, 1))


def test_an_unknown_agent_a_wrong_step_and_a_malformed_action_are_refused_with_their_reasons():
    protocol = walker()
    err = refused(protocol, "x", 0, 0, [1, 0])
    assert err.reason == "unknown_agent" and str(err) == "agent id 'x' is not one of ['w']"
    err = refused(protocol, "w", 0, 1, [1, 0])
    assert err.reason == "wrong_step" and str(err) == "agent 'w' sent episode 0 step 1; expected episode 0 step 0"
    err = refused(protocol, "w", 1, 0, [1, 0])
    assert err.reason == "wrong_step"
    err = refused(protocol, "w", 0, 0, [1, 0, 0])
    assert err.reason == "malformed" and str(err) == "agent 'w': an action has 2 entries, got 3: [1, 0, 0]"
    err = refused(protocol, "w", 0, 0, [2, 0])
    assert err.reason == "invalid_action" and str(err).startswith("agent 'w': action [2, 0] of agent 0 is not in")
    assert protocol.offer("w", 0, 0, [1, 0]) is not None, "the run goes on after refusals"


def test_an_episode_ends_with_empty_answers_and_the_last_one_ends_the_run():
    protocol = walker(episodes=2)
    for step in range(3):
        result = protocol.offer("w", 0, step, [1, 0])
    assert result.observation.terminal and result.observation.reward == 1.0
    err = refused(protocol, "w", 0, 3, [1, 0])
    assert err.reason == "malformed" and str(err) == "agent 'w': an action has 0 entries, got 2: [1, 0]"
    result = protocol.offer("w", 0, 3, [])
    assert result.finished is not None and result.finished.episode == 0 and result.finished.decisions == 3
    assert result.joint is None and protocol.joint is None
    assert (result.observation.episode, result.observation.step, result.observation.state) == (1, 0, (0, 0))
    for step in range(3):
        protocol.offer("w", 1, step, [1, 0])
    last = protocol.offer("w", 1, 3, [])
    assert last.observation is None and last.finished.episode == 1
    assert protocol.phase == Phase.DONE and protocol.observation is None
    err = refused(protocol, "w", 2, 0, [1, 0])
    assert err.reason == "unexpected" and str(err) == "message from 'w' while done"
    assert protocol.expected() == "done from ['w'] at start"


def test_a_truncated_episode_ends_like_a_terminal_one():
    protocol = walker(episodes=1, max_decisions=1)
    result = protocol.offer("w", 0, 0, [-1, 0])  # blocked at the map's edge
    assert result.observation.truncated and not result.observation.terminal and result.distance == 0.0
    assert protocol.offer("w", 0, 1, []).finished.truncated


def test_discoveries_are_checked_and_the_bad_ones_dropped_with_their_reasons():
    protocol = walker(WALLED)
    offers = [
        ([5, 0], [2, 0], 2),     # not a corner: x beyond the width 3
        ([0, 3], [2, 0], 2),     # y beyond the height 2
        ([-1, 0], [2, 0], 2),    # negative
        ([0, 0, 0], [2, 0], 2),  # three numbers
        ([0, 0], [2, 0], 1),     # component length 1 in a task of length 2
        ([0, 0], [2, 0, 1], 2),  # not one component of length 2
        ([0, 0], [0, 0], 2),     # moves nothing
        ([0, 0], [2, 0], 2),     # through the obstacle tile
        ([0, 1], [3, 0], 2),     # feasible: along the top row
    ]
    result = protocol.offer("w", 0, 0, [0, 1], offers)
    dropped = protocol.take_dropped()
    assert [d.reason for d in dropped] == ["malformed"] * 6 + ["infeasible"] * 2
    assert str(dropped[0]) == "discovery from 'w': state [5, 0] is not a map corner"
    assert str(dropped[4]) == ("discovery from 'w': joint action [2, 0] (component length 1) does not have "
                               "1 components of length 2")
    assert str(dropped[6]) == "discovery from 'w': [0, 0] at (0, 0) is not a feasible move"
    assert protocol.take_dropped() == [], "drained"
    assert result.observation.discoveries == (Discovery(0, 0, 0, (0, 1), ((3, 0),)),)
    assert protocol.env.sets.get((0, 1))[0][-1] == (3, 0)
    # the map's far corners are corners: (3,2) -> (0,2) along the top edge, (0,2) -> (0,0) along x = 0
    after = protocol.offer("w", 0, 1, [1, 0], [([3, 2], [-3, 0], 2), ([0, 2], [0, -2], 2)])
    assert protocol.take_dropped() == []
    assert [(d.state, d.joint) for d in after.observation.discoveries] == [((3, 2), ((-3, 0),)), ((0, 2), ((0, -2),))]


def test_a_team_discovery_names_its_finder_and_is_split_per_agent():
    protocol = pushers()
    protocol.offer("b", 0, 0, [0, 1], [([0, 0], [2, 0, 0, 1], 2)])
    result = protocol.offer("a", 0, 0, [1, 0])
    assert result.observation.discoveries == (Discovery(1, 0, 0, (0, 0), ((2, 0), (0, 1))),)


def test_a_greedy_rollout_follows_an_evaluated_episode_and_goes_into_its_summary():
    protocol = walker(episodes=1, evaluate=lambda episode: episode == 0)
    for step in range(3):
        protocol.offer("w", 0, step, [1, 0])
    result = protocol.offer("w", 0, 3, [])
    assert result.finished is None and protocol.phase == Phase.GREEDY
    first = result.observation
    assert first.greedy and (first.episode, first.step, first.state) == (0, 4, (0, 0))
    assert not first.terminal and not first.truncated and first.discoveries == () and first.reward == 0.0
    assert protocol.expected() == "waiting for the agents' greedy answers from ['w'] at episode 0 step 4"
    err = refused(protocol, "w", 0, 4, [2, 0])
    assert err.reason == "invalid_action" and "at state (0, 0)" in str(err)
    second = protocol.offer("w", 0, 4, [1, 0], [([0, 0], [2, 0], 2)]).observation
    (dropped,) = protocol.take_dropped()
    assert dropped.reason == "unexpected" and "during a greedy rollout" in str(dropped)
    assert (second.step, second.state) == (5, (1, 0)) and second.greedy
    assert protocol.env.metrics.decisions == 3, "the rollout changes none of the episode's figures"
    protocol.offer("w", 0, 5, [1, 0])
    last = protocol.offer("w", 0, 6, [1, 0]).observation
    assert last.terminal and not last.truncated and last.state == (3, 0) and last.step == 7
    done = protocol.offer("w", 0, 7, [])
    assert done.observation is None and done.finished.greedy_reached == REACHED
    assert done.finished.greedy_path_length == 3.0 and protocol.rollout is None


def test_a_rollout_that_comes_back_has_failed_and_the_next_episode_starts():
    protocol = walker(episodes=2, evaluate=lambda episode: True)
    for step in range(3):
        protocol.offer("w", 0, step, [1, 0])
    protocol.offer("w", 0, 3, [])
    protocol.offer("w", 0, 4, [1, 0])
    back = protocol.offer("w", 0, 5, [-1, 0]).observation
    assert back.truncated and not back.terminal and back.state == (0, 0)
    result = protocol.offer("w", 0, 6, [])
    assert result.finished.greedy_reached == FAILED and result.finished.greedy_path_length == 2.0
    assert protocol.phase == Phase.ACTIONS and result.observation.episode == 1 and not result.observation.greedy
    assert protocol.env.metrics.greedy_reached == NOT_EVALUATED


def test_a_team_rollout_steps_once_both_have_answered():
    protocol = pushers()
    protocol.evaluate = lambda episode: True
    protocol.observation = protocol.observation._replace(truncated=True)  # end the episode at its start
    protocol.offer("a", 0, 0, [])
    first = protocol.offer("b", 0, 0, []).observation
    assert first.greedy and first.step == 1
    assert protocol.offer("a", 0, 1, [1, 0]) is None and protocol.missing() == ["b"]
    assert protocol.offer("a", 0, 1, [1, 0]) is None
    assert refused(protocol, "a", 0, 1, [0, 1]).reason == "duplicate"
    second = protocol.offer("b", 0, 1, [0, 1]).observation
    assert second.state == (1, 1) and second.step == 2


def test_resume_goes_on_from_a_first_state_not_yet_sent():
    protocol = walker(episodes=3)
    protocol.offer("w", 0, 0, [1, 0])
    first = protocol.env.reset()
    protocol.resume(first)
    assert protocol.observation == first and protocol.joint is None and protocol.phase == Phase.ACTIONS
    assert protocol.offer("w", 1, 0, [1, 0]).observation.state == (1, 0)


def test_before_the_start_nothing_is_taken():
    env = Environment(LINE, Task("navigation", LINE.goal, 1), max_decisions=5)
    protocol = EnvProtocol(env, ("w",), episodes=1)
    assert protocol.phase == Phase.ACTIONS and protocol.observation is None and protocol.rollout is None
    assert protocol.expected() == "waiting for the agents' answers from ['w'] at start"
    err = refused(protocol, "w", 0, 0, [1, 0])
    assert err.reason == "unexpected" and str(err) == "message from 'w' while waiting for the agents' answers"
