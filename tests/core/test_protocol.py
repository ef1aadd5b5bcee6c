"""The environment's step protocol: what it grants, refuses and relays (both runtimes drive it)."""

from __future__ import annotations

import math

import pytest

from adrl.maps import shipped_map
from adrl.protocol.env_side import EnvProtocol, RejectedInput
from adrl.worlds.environment import Environment
from adrl.worlds.tasks import Task


def two_pushers() -> EnvProtocol:
    tile_map = shipped_map("box9")
    env = Environment(tile_map, Task("box-pushing-n", tile_map.goal, 2), max_decisions=100)
    protocol = EnvProtocol(env, ("a", "b"), episodes=3)
    protocol.start()
    return protocol


def test_an_agent_may_use_its_own_discovery_in_the_same_answer():
    protocol = two_pushers()
    env = protocol.env
    start = env.state
    assert math.isfinite(env.oracle(start, (start[0] + 2, start[1] + 1)))
    discovery = (list(start), [2, 0, 0, 1], 2)  # a: (2, 0), b: (0, 1) at the start corner
    assert protocol.offer("a", 0, 0, [2, 0], [discovery]) is None
    result = protocol.offer("b", 0, 0, [0, 1])
    assert result is not None and result.joint == ((2, 0), (0, 1))
    assert result.observation.state == (start[0] + 2, start[1] + 1)
    assert (2, 0) in env.sets.get(start)[0] and (0, 1) in env.sets.get(start)[1], "granted to the ledger"
    assert [d.joint for d in result.observation.discoveries] == [((2, 0), (0, 1))], "relayed to everyone"


def test_an_action_outside_the_granted_set_is_refused_naming_it():
    protocol = two_pushers()
    with pytest.raises(RejectedInput, match=r"action \[2, 0\] of agent 0 is not in its set at state \(1, 1\); "
                                            r"accepted are \[\[0, 0\], \[1, 0\], \[-1, 0\], \[0, 1\], \[0, -1\]\]"):
        protocol.offer("a", 0, 0, [2, 0])
    # another agent's discovery in the same step is not the first agent's grant: its relay comes next step
    protocol.offer("b", 0, 0, [0, 1], [([1, 1], [2, 0, 0, 1], 2)])
    with pytest.raises(RejectedInput) as refused:
        protocol.offer("a", 0, 0, [2, 0])
    assert refused.value.reason == "invalid_action"
