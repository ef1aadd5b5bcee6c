"""The step timeline splits a lockstep step into its parts from the nodes' stamps."""

from __future__ import annotations

import json

from adrl.runtime.step_timeline import PARTS, StepTimeline, segments


def test_segments_of_a_known_timeline(tmp_path, monkeypatch):
    # every step: built at 0, published at 100, agents read at 150 / 170, decided at 200 / 260, published at
    # 230 / 300, answers arrive at 330 / 400; the next state is built at 430 (microseconds, as nanoseconds)
    env, agents = [], {"x": [], "y": []}
    for step in range(50):
        t = step * 430_000
        env.append(("sent", 0, step, t, t + 100_000))
        for agent_id, (read, decided, published, arrived) in (("x", (150, 200, 230, 330)),
                                                              ("y", (170, 260, 300, 400))):
            agents[agent_id].append(("agent", 0, step, t + read * 1000, t + decided * 1000, t + published * 1000))
            env.append(("answer", agent_id, 0, step, t + arrived * 1000))
    (tmp_path / "env-1.json").write_text(json.dumps(env))
    for agent_id, rows in agents.items():
        (tmp_path / f"agent-{agent_id}-2.json").write_text(json.dumps(rows))
    parts = segments(tmp_path)
    assert list(parts) == list(PARTS)
    assert parts == {
        "environment: build and publish the state": 100.0,
        "delivery to the first agent's callback": 50.0,
        "agent: read, learn, act, encode (the slower agent)": 90.0,
        "agent: publish the answer (the slower agent)": 40.0,
        "delivery of the last answer to the environment's callback": 140.0,
        "environment: first answer to last answer": 70.0,
        "environment: last answer to the next state's build": 30.0,
        "the whole step": 430.0,
    }


def test_a_node_writes_its_stamps_only_when_asked(tmp_path, monkeypatch):
    monkeypatch.delenv("ADRL_STEP_TIMELINE", raising=False)
    assert StepTimeline.from_environment("env") is None
    monkeypatch.setenv("ADRL_STEP_TIMELINE", str(tmp_path / "stamps"))
    timeline = StepTimeline.from_environment("env")
    assert timeline is not None
    timeline.sent(3, 4, 10)
    timeline.save()
    (row,) = json.loads(next((tmp_path / "stamps").glob("env-*.json")).read_text())
    assert row[:4] == ["sent", 3, 4, 10] and row[4] >= 10
