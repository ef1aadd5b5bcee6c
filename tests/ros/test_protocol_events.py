"""Both runtimes follow the step protocol's order: the same episodes through the in-process loop and
through the nodes make the same ordered events on every side (adrl/protocol/events.py), not only the
same results.

Each side records ``(episode, step, what)`` as it takes a step: the environment's side the states it
builds, the joint actions it executes, the episodes it closes; each agent's side its learns, acts, final
updates and greedy answers, on its general path and its compiled fast path alike. The nodes write theirs
at exit (``ADRL_PROTOCOL_EVENTS``). Repeats and refusals of late states depend on delivery times, not
on the protocol, and are left out of the comparison. The compiled in-process team kernel
(kernels/team_run.py) runs the protocol's order inside one numba loop and records no events (it
is held to the in-process loop's results by tests/core/test_team_kernel.py).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from adrl.protocol.events import EVENTS_VARIABLE, read_events, without_timing
from adrl.runtime.in_process import run_in_process
from adrl.runtime.launcher import launch
from adrl.runtime.report import metric_rows
from tests.ros.runs import distributed_rows

pytestmark = pytest.mark.ros


def test_the_nodes_make_the_in_process_loops_protocol_events_in_order(launch_config, tmp_path: Path, monkeypatch):
    config = launch_config(episodes=12, seed=4, greedy_every=5)  # rollouts after episodes 4, 9 and 11
    folder = tmp_path / "events"
    monkeypatch.setenv(EVENTS_VARIABLE, str(folder))
    launch(config, tmp_path / "run")
    monkeypatch.delenv(EVENTS_VARIABLE)
    events: dict[str, list[tuple[int, int, str]]] = {}
    assert distributed_rows(tmp_path / "run") == metric_rows(run_in_process(config, events=events))
    assert {path.stem for path in folder.glob("*.json")} == set(events) == {"env"} | {
        f"agent-{agent}" for agent in config.agent_ids}
    for role, expected in events.items():
        got = without_timing(read_events(folder / f"{role}.json"))
        assert got == without_timing(expected), role
    env, agent = events["env"], events[f"agent-{config.agent_ids[0]}"]
    assert sum(what == "closed" for _, _, what in env) == 12
    assert {what for _, _, what in env} == {"state", "executed", "greedy state", "closed"}
    assert {what for _, _, what in agent} >= {"act", "learn", "finish", "greedy", "greedy end"}
