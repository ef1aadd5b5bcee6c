"""What viewers see: frames, one clock, and their bytes (adrl/views.py, messages.py)."""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest

from adrl.maps import resolve_map
from adrl.messages import Wire
from adrl.views import BodyFrames, RunViews, Transform, static_frames, tile_frame
from adrl.worlds.environment import StateObservation
from adrl.worlds.tasks import Task


def generic_tf(wire: Wire, transforms: list[Transform]) -> bytes:
    """The TFMessage through rosbags' generic encoder: what the packed layout must equal."""
    t = wire._t
    return wire._encode("tf2_msgs/msg/TFMessage", transforms=[t["geometry_msgs/msg/TransformStamped"](
        header=t["std_msgs/msg/Header"](stamp=wire._time(wire.stamp_ns), frame_id=tr.parent), child_frame_id=tr.child,
        transform=t["geometry_msgs/msg/Transform"](
            translation=t["geometry_msgs/msg/Vector3"](x=tr.x, y=tr.y, z=0.0),
            rotation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))) for tr in transforms])


@pytest.mark.parametrize("transforms", [
    [],
    [Transform("map", "a", 1.5, -2.0)],
    [Transform("map", "box", 3.0, 4.0), Transform("box", "agent_x", -0.35, 0.0), Transform("box", "agent_yy", 0.0, 0.35)],
    [Transform("map", "abcdefg", 0.1, 0.2), Transform("abcdefg", "h" * 13, 1e9, -1e-9)],
])
def test_packed_tf_and_clock_bytes_equal_the_generic_encoders(transforms):
    wire = Wire()
    wire.begin_step()
    assert wire.tf(transforms) == generic_tf(wire, transforms)
    assert wire.clock() == wire._encode("rosgraph_msgs/msg/Clock", clock=wire._time(wire.stamp_ns))


def test_the_clock_only_goes_forward():
    wire = Wire()
    stamps = [wire.begin_step() for _ in range(1000)]
    assert all(a < b for a, b in itertools.pairwise(stamps))


def test_navigation_puts_the_agent_frame_on_the_state():
    frames = BodyFrames(Task("navigation", (5, 5), 1), ["walker"])
    assert frames.at((2, 3), None) == [Transform("map", "agent_walker", 2.0, 3.0)]
    assert frames.at((4, 3), ((2, 0),)) == [Transform("map", "agent_walker", 4.0, 3.0)]


def test_box_pushers_stand_on_the_side_they_pushed_from():
    frames = BodyFrames(Task("box-pushing", (5, 5), 2), ["x", "y"])
    start = frames.at((1, 1), None)
    assert start[0] == Transform("map", "box", 1.0, 1.0)
    assert {t.parent for t in start[1:]} == {"box"} and len({(t.x, t.y) for t in start[1:]}) == 2
    pushed = frames.at((2, 0), ((1,), (-1,)))
    assert pushed[1:] == [Transform("box", "agent_x", -0.35, 0.0), Transform("box", "agent_y", 0.0, 0.35)]
    idle_x = frames.at((2, 1), ((0,), (1,)))
    assert idle_x[1] == pushed[1], "an agent that did not push stays where it stood"
    assert idle_x[2] == Transform("box", "agent_y", 0.0, -0.35)


def test_box_pushing_n_pushers_follow_their_own_push():
    frames = BodyFrames(Task("box-pushing-n", (5, 5), 3), ["a", "b", "c"])
    frames.at((1, 1), None)
    moved = frames.at((2, 2), ((1, 0), (0, 1), (0, 0)))
    assert moved[1] == Transform("box", "agent_a", -0.35, 0.0)
    assert moved[2] == Transform("box", "agent_b", 0.0, -0.35)


def test_static_frames_hold_the_goal_and_the_start():
    tile_map = resolve_map("box9")
    assert static_frames(tile_frame(tile_map)) == [Transform("map", "goal", *map(float, tile_map.goal)),
                                       Transform("map", "start", *map(float, tile_map.start))]


def test_the_path_of_a_finished_episode_survives_the_next_episodes_first_state():
    tile_map = resolve_map("g1")
    views = RunViews(Wire(), tile_map, Task("navigation", tile_map.goal, 1), ["agent"])
    for step, state in enumerate([(0, 0), (1, 1), (2, 1)]):
        views.step(StateObservation(0, step, state, 0.0, False, False, ()), None)
    views.step(StateObservation(1, 0, (0, 0), 0.0, False, False, ()), None)
    assert views.path_of(0) == [(0, 0), (1, 1), (2, 1)]
    assert views.path_of(1) == [(0, 0)]


def test_under_noise_each_step_shows_where_the_last_joint_action_aimed_beside_where_it_ended():
    tile_map = resolve_map("g1")
    wire = Wire()
    views = RunViews(wire, tile_map, Task("navigation", tile_map.goal, 1), ["agent"], noisy=True)

    def frames(obs, previous):
        (_, tf), = [(topic, raw) for topic, raw in views.step(obs, previous) if topic == "/tf"]
        return {t.child_frame_id: (t.transform.translation.x, t.transform.translation.y)
                for t in wire.decode(tf, "tf2_msgs/msg/TFMessage").transforms}

    assert frames(StateObservation(0, 0, (1, 1), 0.0, False, False, ()), None)["intended"] == (1.0, 1.0)
    views.aimed((3, 3))  # aimed two tiles on, stalled after one
    shown = frames(StateObservation(0, 1, (2, 2), 0.0, False, False, ()), (((2, 2),)))
    assert shown["intended"] == (3.0, 3.0) and shown["agent_agent"] == (2.0, 2.0)
    calm = RunViews(wire, tile_map, Task("navigation", tile_map.goal, 1), ["agent"])
    (_, tf), = [(t, raw) for t, raw in calm.step(StateObservation(0, 0, (1, 1), 0.0, False, False, ()), None)
                if t == "/tf"]
    assert [t.child_frame_id for t in wire.decode(tf, "tf2_msgs/msg/TFMessage").transforms] == ["agent_agent"]


def read_stamps(path: Path) -> list[tuple[str, list[int]]]:
    """(topic, every header stamp in ns) per message in log order."""
    from mcap.reader import make_reader

    wire = Wire()
    types = {}
    with open(path, "rb") as handle:
        reader = make_reader(handle)
        for channel in reader.get_summary().channels.values():
            types[channel.topic] = reader.get_summary().schemas[channel.schema_id].name
        out = []
        for _, channel, message in reader.iter_messages(log_time_order=False):
            msg = wire.decode(message.data, types[channel.topic])
            if channel.topic in ("/tf", "/tf_static"):
                stamps = [t.header.stamp for t in msg.transforms]
            elif channel.topic == "/clock":
                stamps = [msg.clock]
            elif channel.topic == "/adrl/path":
                stamps = [m.header.stamp for m in msg.markers]
            elif channel.topic == "/diagnostics" or hasattr(msg, "header"):
                stamps = [msg.header.stamp]
            else:
                stamps = []
            out.append((channel.topic, [s.sec * 1_000_000_000 + s.nanosec for s in stamps]))
    return out


def assert_one_clock(path: Path) -> None:
    """Every header of the run is a step's time (a /clock value), or, for what was sent before the
    first step (the map, the static frames, an agent's first diagnostics), earlier; /clock only goes
    forward, once per state, and each state and its frames carry their step's /clock value."""
    messages = read_stamps(path)
    clock = [s[0] for topic, s in messages if topic == "/clock"]
    assert clock and all(a < b for a, b in itertools.pairwise(clock))
    ticks = set(clock)
    for topic, stamps in messages:
        if topic != "/rosout":  # rcl's logger stamps its own lines
            assert all(s in ticks or s <= clock[0] for s in stamps), f"{topic} header {stamps} is not a step's time"
    assert sorted(s[0] for topic, s in messages if topic == "/adrl/state") == clock
    assert sorted(s[0] for topic, s in messages if topic == "/tf") == clock


def test_an_in_process_recording_has_one_clock_and_every_frame(tmp_path: Path):
    from adrl.logs.in_process import record_in_process
    from adrl.logs.reader import read_info
    from adrl.runtime.launch_config import LaunchConfig

    config = LaunchConfig.load(Path(__file__).resolve().parents[2] / "launch" / "box_pushing.yaml")
    config = config.__class__.from_dict({**config.to_dict(), "episodes": 5})
    record_in_process(config, tmp_path / "run.mcap")
    info = read_info(tmp_path / "run.mcap")
    states = info.topics["/adrl/state"][1]
    assert info.topics["/tf"] == ("tf2_msgs/msg/TFMessage", states)
    assert info.topics["/clock"] == ("rosgraph_msgs/msg/Clock", states)
    assert info.topics["/tf_static"] == ("tf2_msgs/msg/TFMessage", 1)
    assert_one_clock(tmp_path / "run.mcap")


def generic(wire: Wire, type_name: str, **fields) -> bytes:
    return wire._encode(type_name, header=wire._header(), **fields)


@pytest.mark.parametrize("previous", [None, ((1,), (-1,)), ((1, 0), (0, -1), (0, 0)), ((3, -2),)])
@pytest.mark.parametrize("terminal", [False, True])
@pytest.mark.parametrize("greedy", [False, True])
def test_packed_states_and_transitions_equal_the_generic_encoder(previous, terminal, greedy):
    import numpy as np

    from adrl.auth import sign_state
    from adrl.messages import flatten

    wire = Wire()
    wire.begin_step()
    obs = StateObservation(7, 0 if previous is None else 12, (3, -4), 1.0 if terminal else -0.5, terminal,
                           not terminal, (), greedy)
    flat, length = flatten(previous)
    as_int32 = lambda values: np.array(values, dtype=np.int32)  # noqa: E731
    assert wire.state(obs, previous, ["x", "y"]) == generic(
        wire, "adrl_interfaces/msg/StepState", episode=7, step=obs.step, state=as_int32(obs.state), reward=obs.reward,
        terminal=terminal, truncated=not terminal, joint_action=as_int32(flat), component_length=length, discoveries=[],
        greedy=greedy, tags=np.zeros(0, np.uint8))
    keys = [b"kx", b"ky"]  # each agent's session key: the packed state, tagged, is the generic one tagged alike
    assert wire.state(obs, previous, ["x", "y"], keys) == sign_state(keys, generic(
        wire, "adrl_interfaces/msg/StepState", episode=7, step=obs.step, state=as_int32(obs.state), reward=obs.reward,
        terminal=terminal, truncated=not terminal, joint_action=as_int32(flat), component_length=length, discoveries=[],
        greedy=greedy, tags=np.zeros(64, np.uint8)))
    if previous is not None:
        after = StateObservation(7, 13, (5, 6), 2.5, terminal, False, ())
        assert wire.transition(obs, previous, after, 1.4142, (6, 7)) == generic(
            wire, "adrl_interfaces/msg/Transition", episode=7, step=12, state=as_int32(obs.state),
            joint_action=as_int32(flat), component_length=length, reward=2.5, next_state=as_int32((5, 6)),
            terminal=terminal, distance=1.4142, intended_state=as_int32((6, 7)))


@pytest.mark.parametrize("component", [None, (1,), (2, -1), (0, 0, 1)])
@pytest.mark.parametrize("agent_id", ["x", "agent_long_name"])
@pytest.mark.parametrize("keyed", [False, True])
def test_packed_answers_equal_the_generic_encoder(component, agent_id, keyed):
    import numpy as np

    from adrl.auth import TAG_LENGTH, sign_answer

    wire = Wire()
    wire.begin_step()
    key = bytes(range(32)) if keyed else None
    obs = StateObservation(4, 9, (1, 1), 0.0, False, False, ())
    generic = wire._encode("adrl_interfaces/msg/ActionComponent", header=wire._header(), agent_id=agent_id,
                           episode=4, step=9, action=np.array(component or [], dtype=np.int32), discoveries=[],
                           tag=np.zeros(TAG_LENGTH if keyed else 0, dtype=np.uint8))
    expected = sign_answer(key, generic) if key is not None else generic
    assert wire.answer(agent_id, obs, component, [], ["x"], key) == expected


@pytest.mark.parametrize("truncated, reached", [(False, 1), (True, 0), (True, -1)])
def test_a_packed_episode_summary_equals_the_generic_encoder(truncated, reached):
    from adrl.worlds.environment import EpisodeMetrics

    wire = Wire()
    wire.begin_step()
    m = EpisodeMetrics(41, 17.5, 23, 2**40 + 3, 9, -2.0, 2**31 + 5, truncated, 12.25, reached, 0.7)
    fields = {name: getattr(m, name) for name in ("episode", "path_length", "decisions", "sample_complexity",
                                                  "new_actions", "episode_return", "steps", "truncated",
                                                  "greedy_path_length", "greedy_reached", "greedy_success")}
    assert wire.episode_summary(m) == generic(wire, "adrl_interfaces/msg/EpisodeSummary", **fields)


def test_the_fast_readers_agree_with_the_generic_decoder_on_valid_truncated_and_flipped_bytes():
    """The fast readers take only plain, well-formed messages; whatever they take reads exactly as rosbags
    reads it, and everything else goes to rosbags (which accepts it or says what is wrong)."""
    import random

    from adrl.cdr_layouts import NotPlain as _NotPlain, read_plain_answer, read_plain_state
    from adrl.worlds.environment import Discovery

    wire, chaos = Wire(), random.Random(5)
    samples = []
    for i in range(60):
        wire.begin_step()
        n = chaos.choice([1, 2, 3])
        joint = tuple((chaos.randint(-2, 2),) for _ in range(n)) if i % 3 else None
        found = (Discovery(0, 1, 2, (1, 1), ((1,), (0,))),) if i % 7 == 0 else ()
        obs = StateObservation(i, 0 if joint is None else i + 1, (chaos.randint(0, 9), chaos.randint(0, 9)),
                               chaos.choice([0.0, -1.0, 1.0]), i % 5 == 0, i % 11 == 0, found, i % 4 == 1)
        samples.append(("state", wire.state(obs, joint, ["x", "y"])))
        samples.append(("answer", wire.answer(chaos.choice(["x", "yy"]), obs, (1,) if i % 2 else None,
                                              list(found), ["x", "y"], bytes(32) if i % 4 else None)))
    samples += [(kind, raw + bytes(-len(raw) % 4)) for kind, raw in samples]  # padded as DDS delivers them
    spoiled = [(kind, raw + b"\x01" * (-len(raw) % 4)) for kind, raw in samples if len(raw) % 4]
    spoiled += [(kind, raw + bytes(4)) for kind, raw in samples]
    for kind, raw in samples:
        spoiled += [(kind, raw[:cut]) for cut in (4, 9, len(raw) // 2, len(raw) - 1)]
        for _ in range(5):
            at = chaos.randrange(len(raw))
            spoiled.append((kind, raw[:at] + bytes([raw[at] ^ (1 << chaos.randrange(8))]) + raw[at + 1:]))
    taken = 0
    for kind, raw in samples + spoiled:
        try:
            fast = read_plain_state(raw) if kind == "state" else read_plain_answer(raw)
        except _NotPlain:
            continue
        taken += 1
        msg = wire.decode(raw, f"adrl_interfaces/msg/{'StepState' if kind == 'state' else 'ActionComponent'}")
        if kind == "state":
            assert fast == (msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec, msg.episode, msg.step,
                            tuple(msg.state.tolist()), msg.reward, msg.terminal, msg.truncated,
                            tuple(msg.joint_action.tolist()), msg.component_length, msg.greedy) and not len(msg.discoveries)
        else:
            assert fast == (msg.agent_id, msg.episode, msg.step, msg.action.tolist()) and not len(msg.discoveries)
    assert taken > len(samples) // 2, "the common messages do take the fast way"


def test_a_state_ends_at_a_multiple_of_four_bytes_and_the_fast_reader_takes_nothing_more():
    """The tags' length (and the tags, each 32 bytes) end every StepState, so DDS adds no padding: the agents'
    tag check finds the tags at the end (adrl/auth/tags.py), and any byte after them is not plain."""
    from adrl.cdr_layouts import NotPlain as _NotPlain, read_plain_state

    wire = Wire()
    for keys in (None, [b"kx", b"ky"]):
        raw = wire.state(StateObservation(1, 2, (3, 4), 0.0, False, False, ()), ((1,), (0,)), ["x", "y"], keys)
        assert len(raw) % 4 == 0 and read_plain_state(raw)[1:3] == (1, 2)
        for spoiled in (raw + b"\x01", raw + bytes(1), raw + bytes(3), raw + bytes(4), raw[:-1]):
            with pytest.raises(_NotPlain):
                read_plain_state(spoiled)
