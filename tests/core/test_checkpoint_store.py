"""Checkpoints: the file format, an experiment's store of its jobs, and a distributed run's node checkpoints."""

from __future__ import annotations

import json
import pickle
from pathlib import Path
from types import SimpleNamespace

import pytest

from adrl.checkpoint_files import FORMAT, VERSION, CheckpointRefused, config_hash, read_checkpoint, write_checkpoint
from adrl.experiments.checkpoints import Checkpoint, CheckpointStore
from adrl.runtime.run_checkpoints import KEEP, NodeCheckpoints, agent_node, checkpoint_due, common_boundary


class Oracle:
    """Stands for a node's oracle client: it must not travel in a checkpoint."""


def test_the_configuration_hash_is_the_first_16_hex_digits_of_its_sha256():
    assert config_hash("{}") == "44136fa355b3678a"
    assert FORMAT == "adrl-checkpoint" and VERSION == 1


def test_a_checkpoint_is_a_sorted_json_header_line_then_the_pickled_payload(tmp_path: Path):
    path = tmp_path / "deep" / "er" / "x.ckpt"
    payload = {"q": [1.5, 2.5], "n": 3}
    size = write_checkpoint(path, {"config": "abc", "episodes": 7}, payload)
    line, _, data = path.read_bytes().partition(b"\n")
    assert size == len(data) and pickle.loads(data) == payload
    header = json.loads(line)
    assert list(header) == sorted(header)
    assert header["config"] == "abc" and header["episodes"] == 7 and header["format"] == "adrl-checkpoint"
    assert header["version"] == 1 and header["bytes"] == len(data)
    assert line == json.dumps(header, sort_keys=True).encode()
    assert [p.name for p in path.parent.iterdir()] == ["x.ckpt"], "no temporary file is left"
    got_header, got = read_checkpoint(path, {"config": "abc", "episodes": 7})
    assert got == payload and got_header == header
    assert read_checkpoint(path, {}, unpickle=False) == (header, None)


def test_externals_travel_as_references_and_the_loaders_objects_take_their_place(tmp_path: Path):
    path = tmp_path / "n.ckpt"
    mine, theirs = Oracle(), Oracle()
    write_checkpoint(path, {}, {"oracle": mine, "k": 1}, externals={"oracle": mine})
    assert b"Oracle" not in path.read_bytes(), "the object itself is not written"
    _, payload = read_checkpoint(path, {}, externals={"oracle": theirs})
    assert payload["oracle"] is theirs and payload["k"] == 1
    with pytest.raises(CheckpointRefused, match=rf"^checkpoint {path} refused: unreadable payload \(UnpicklingError\)$"):
        read_checkpoint(path, {})


def refusal(path: Path, expect=None) -> str:
    with pytest.raises(CheckpointRefused) as err:
        read_checkpoint(path, expect or {})
    return str(err.value)


def test_each_bad_file_is_refused_in_one_line_naming_it_and_why(tmp_path: Path):
    path = tmp_path / "c.ckpt"
    assert refusal(path) == f"checkpoint {path} refused: unreadable (No such file or directory)"
    write_checkpoint(path, {"config": "abc", "node": "env"}, [1, 2, 3])
    line, _, data = path.read_bytes().partition(b"\n")
    header = json.loads(line)
    assert refusal(path, {"config": "xyz"}) == (f"checkpoint {path} refused: written for another configuration, "
                                                f"expected 'xyz'")
    assert refusal(path, {"node": "agent_a"}) == f"checkpoint {path} refused: its node is 'env', expected 'agent_a'"
    assert refusal(path, {"episodes": 5}) == f"checkpoint {path} refused: its episodes is None, expected 5"
    not_ours = f"checkpoint {path} refused: not an adrl checkpoint (its first line is not the adrl-checkpoint header)"
    for first in [b"hello", b"[1, 2]", json.dumps({**header, "format": "other"}).encode()]:
        path.write_bytes(first + b"\n" + data)
        assert refusal(path) == not_ours
    path.write_bytes(json.dumps({**header, "version": 2}).encode() + b"\n" + data)
    assert refusal(path) == f"checkpoint {path} refused: version 2, this adrl reads version 1"
    path.write_bytes(line + b"\n" + data[:-3])
    assert refusal(path) == f"checkpoint {path} refused: truncated ({len(data) - 3} of {len(data)} payload bytes)"
    path.write_bytes(line + b"\n" + data[:-1] + bytes([data[-1] ^ 1]))
    assert refusal(path) == f"checkpoint {path} refused: corrupt (its payload does not match its SHA-256)"
    path.write_bytes(line + b"\n" + data)
    assert read_checkpoint(path, {"config": "abc", "node": "env"})[1] == [1, 2, 3]


# --- an experiment's checkpoints --------------------------------------------------------------------------------


def job(map_spec="maps/box9.map", variant="jal-ad@0.1", run=2):
    return SimpleNamespace(map_spec=map_spec, variant=variant, run=run)


def test_a_jobs_checkpoint_is_named_after_its_map_variant_and_run(tmp_path: Path):
    store = CheckpointStore(tmp_path, '{"a": 1}')
    assert store.folder == tmp_path / "checkpoints" and store.hash == config_hash('{"a": 1}')
    assert store.path(job()) == tmp_path / "checkpoints" / "maps_box9.map__jal-ad@0.1__run2.ckpt"


def test_a_store_keeps_the_previous_checkpoint_and_reads_back_what_it_saved(tmp_path: Path):
    store = CheckpointStore(tmp_path, "{}")
    assert store.load(job()) is None
    store.save(job(), 20, False, {"rows": [1]})
    assert store.load(job()) == Checkpoint(20, False, {"rows": [1]})
    store.save(job(), 40, True, {"rows": [1, 2]})
    assert store.load(job()) == Checkpoint(40, True, {"rows": [1, 2]})
    newest = store.path(job())
    prev = newest.with_suffix(".ckpt.prev")
    assert sorted(p.name for p in store.folder.iterdir()) == sorted([newest.name, prev.name])
    assert store.read(prev, job()) == Checkpoint(20, False, {"rows": [1]})
    header = json.loads(newest.read_bytes().partition(b"\n")[0])
    assert header["job"] == ["maps/box9.map", "jal-ad@0.1", 2] and header["episodes"] == 40 and header["finished"]
    assert header["config"] == config_hash("{}")


def test_a_refused_newest_checkpoint_falls_back_to_the_previous_one_in_one_line(tmp_path: Path, capsys):
    store = CheckpointStore(tmp_path, "{}")
    store.save(job(), 20, False, "twenty")
    store.save(job(), 40, False, "forty")
    newest = store.path(job())
    newest.write_bytes(b"garbage")
    assert store.load(job()) == Checkpoint(20, False, "twenty")
    said = capsys.readouterr().err.splitlines()
    assert said == [f"adrl: checkpoint {newest} refused: not an adrl checkpoint (its first line is not the "
                    f"adrl-checkpoint header); using the previous one"]
    newest.with_suffix(".ckpt.prev").write_bytes(b"garbage")
    assert store.load(job()) is None
    assert len(capsys.readouterr().err.splitlines()) == 2
    newest.unlink()
    assert store.load(job()) is None, "a missing newest and a bad previous: start over"


def test_a_kill_between_the_two_renames_leaves_the_previous_checkpoint_which_is_used(tmp_path: Path):
    store = CheckpointStore(tmp_path, "{}")
    store.save(job(), 20, False, "twenty")
    store.save(job(), 40, False, "forty")
    store.path(job()).unlink()  # the newest moved to .prev, the new one not yet in place
    assert store.load(job()) == Checkpoint(20, False, "twenty")


def test_another_jobs_or_configurations_checkpoint_is_refused(tmp_path: Path):
    store = CheckpointStore(tmp_path, "{}")
    store.save(job(run=1), 20, False, "one")
    store.path(job(run=1)).rename(store.path(job(run=2)))
    with pytest.raises(CheckpointRefused, match=r"its job is \['maps/box9.map', 'jal-ad@0.1', 1\], expected"):
        store.read(store.path(job(run=2)), job(run=2))
    other = CheckpointStore(tmp_path, '{"b": 2}')
    with pytest.raises(CheckpointRefused, match="written for another configuration"):
        other.read(store.path(job(run=2)), job(run=1))


# --- a distributed run's checkpoints -------------------------------------------------------------------------------


def test_checkpoints_are_due_every_kth_episode_but_not_after_the_last_nor_when_off():
    assert [e for e in range(10) if checkpoint_due(e, 10, 3)] == [2, 5, 8]
    assert [e for e in range(9) if checkpoint_due(e, 9, 3)] == [2, 5]
    assert [e for e in range(4) if checkpoint_due(e, 4, 1)] == [0, 1, 2]
    assert not any(checkpoint_due(e, 10, 0) for e in range(10))
    assert not any(checkpoint_due(e, 10, -2) for e in range(10))
    assert agent_node("a7") == "agent_a7"


def test_a_node_keeps_its_newest_files_named_by_episodes(tmp_path: Path):
    node = NodeCheckpoints(tmp_path, "env", "h1")
    assert node.boundaries() == []
    assert node.path(42) == tmp_path / "checkpoints" / "env" / "000000042.ckpt"
    sizes = [node.save(e, {"e": e}) for e in (10, 20, 30, 40, 50)]
    assert sizes[0] == len(pickle.dumps({"e": 10}, protocol=pickle.HIGHEST_PROTOCOL))
    assert KEEP == 3 and node.boundaries() == [50, 40, 30]
    (node.folder / "notes.ckpt").write_text("x")
    (node.folder / "000000060.ckpt.tmp").write_text("x")
    assert node.boundaries() == [50, 40, 30], "only <digits>.ckpt files are boundaries"
    assert node.load(40) == {"e": 40}
    header = json.loads(node.path(40).read_bytes().partition(b"\n")[0])
    assert (header["config"], header["node"], header["episodes"]) == ("h1", "env", 40)


def test_a_nodes_checkpoint_is_its_own_and_its_boundarys(tmp_path: Path):
    env = NodeCheckpoints(tmp_path, "env", "h1")
    env.save(10, "x", externals={})
    assert env.verified(10) is None
    env.path(10).rename(env.path(20))
    assert env.verified(20) == f"checkpoint {env.path(20)} refused: its episodes is 10, expected 20"
    with pytest.raises(CheckpointRefused, match="its episodes is 10, expected 20"):
        env.load(20)
    env.path(20).rename(tmp_path / "checkpoints" / "env" / "000000010.ckpt")
    agent = NodeCheckpoints(tmp_path, "agent_a", "h1")
    agent.folder.mkdir(parents=True)
    env.path(10).rename(agent.path(10))
    assert agent.verified(10) == f"checkpoint {agent.path(10)} refused: its node is 'env', expected 'agent_a'"
    other = NodeCheckpoints(tmp_path, "agent_a", "h2")
    assert "written for another configuration" in other.verified(10)


def test_a_nodes_externals_are_the_loaders_and_a_file_is_verified_without_them(tmp_path: Path):
    agent = NodeCheckpoints(tmp_path, "agent_a", "h")
    mine, theirs = Oracle(), Oracle()
    agent.save(10, {"oracle": mine, "q": 1.5}, externals={"oracle": mine})
    assert agent.verified(10) is None, "checked whole (length, checksum) without unpickling"
    loaded = agent.load(10, externals={"oracle": theirs})
    assert loaded["oracle"] is theirs and loaded["q"] == 1.5
    with pytest.raises(CheckpointRefused, match="unreadable payload"):
        agent.load(10)
    assert common_boundary(tmp_path, ["agent_a"], "h") == (10, [])


def test_the_boundary_to_go_on_from_is_the_newest_one_every_node_has_whole(tmp_path: Path):
    nodes = ["env", "agent_a"]
    assert common_boundary(tmp_path, nodes, "h") == (0, [])
    assert common_boundary(tmp_path, [], "h") == (0, [])
    env, agent = (NodeCheckpoints(tmp_path, n, "h") for n in nodes)
    for e in (10, 20, 30):
        env.save(e, e)
    for e in (10, 20):
        agent.save(e, e)
    assert common_boundary(tmp_path, nodes, "h") == (20, [])
    agent.path(20).write_bytes(b"x")
    episodes, refused = common_boundary(tmp_path, nodes, "h")
    assert episodes == 10
    assert refused == [f"checkpoint {agent.path(20)} refused: not an adrl checkpoint (its first line is not the "
                       f"adrl-checkpoint header); using an older boundary"]
    env.path(10).write_bytes(b"x")
    episodes, refused = common_boundary(tmp_path, nodes, "h")
    assert episodes == 0 and len(refused) == 2
