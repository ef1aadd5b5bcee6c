"""Checkpoints: the file format, an experiment's store of its jobs, and a distributed run's node checkpoints."""

from __future__ import annotations

import hashlib
import hmac
import json
import pickle
from pathlib import Path
from types import SimpleNamespace

import pytest

from adrl import checkpoint_files
from adrl.checkpoint_files import (
    FORMAT,
    VERSION,
    CheckpointRefused,
    OtherCodeVersion,
    code_version,
    config_hash,
    read_checkpoint,
    write_checkpoint,
)
from adrl.errors import AdrlError
from adrl.experiments.checkpoints import Checkpoint, CheckpointStore
from adrl.names import RUN_KEY_FILE
from adrl.runtime.run_checkpoints import KEEP, NodeCheckpoints, agent_node, checkpoint_due, common_boundary
from tests.core.spoiled_checkpoints import BAD_MAC, OTHER_KEY, parts, signed

KEY = bytes(range(100, 132))
"""The run's key in these tests (another run's: OTHER_KEY)."""


class Oracle:
    """Stands for a node's oracle client: it must not travel in a checkpoint."""


def test_the_configuration_hash_is_the_first_16_hex_digits_of_its_sha256():
    assert config_hash("{}") == "44136fa355b3678a"
    assert FORMAT == "adrl-checkpoint" and VERSION == 2


def test_a_checkpoint_is_a_sorted_json_header_line_its_mac_then_the_pickled_payload(tmp_path: Path):
    path = tmp_path / "deep" / "er" / "x.ckpt"
    payload = {"q": [1.5, 2.5], "n": 3}
    size = write_checkpoint(path, {"config": "abc", "episodes": 7}, payload, KEY)
    line, _, rest = path.read_bytes().partition(b"\n")
    mac, _, data = rest.partition(b"\n")
    assert size == len(data) and pickle.loads(data) == payload
    assert mac == hmac.new(KEY, line + b"\n" + data, hashlib.sha256).hexdigest().encode(), \
        "HMAC-SHA256 over the header line's exact bytes, its newline and the payload"
    header = json.loads(line)
    assert list(header) == sorted(header)
    assert header["config"] == "abc" and header["episodes"] == 7 and header["format"] == "adrl-checkpoint"
    assert header["version"] == 2 and header["bytes"] == len(data) and header["code"] == code_version()
    assert header["sha256"] == hashlib.sha256(data).hexdigest()
    assert line == json.dumps(header, sort_keys=True).encode()
    assert [p.name for p in path.parent.iterdir()] == ["x.ckpt"], "no temporary file is left"
    got_header, got = read_checkpoint(path, {"config": "abc", "episodes": 7}, KEY)
    assert got == payload and got_header == header
    assert read_checkpoint(path, {}, KEY, unpickle=False) == (header, None)


def test_the_code_version_is_adrls_and_its_checkouts_commit():
    import adrl

    code = code_version()
    assert code["adrl"] == adrl.__version__
    top = Path(checkpoint_files.__file__).resolve().parents[2]
    if (top / ".git").exists():  # a checkout (a worktree's .git is a file): its HEAD
        import subprocess

        head = subprocess.run(["git", "-C", str(top), "rev-parse", "HEAD"], capture_output=True, text=True).stdout
        assert code["commit"] == head.strip()
    else:
        assert code["commit"] is None


def test_externals_travel_as_references_and_the_loaders_objects_take_their_place(tmp_path: Path):
    path = tmp_path / "n.ckpt"
    mine, theirs = Oracle(), Oracle()
    write_checkpoint(path, {}, {"oracle": mine, "k": 1}, KEY, externals={"oracle": mine})
    assert b"Oracle" not in path.read_bytes(), "the object itself is not written"
    _, payload = read_checkpoint(path, {}, KEY, externals={"oracle": theirs})
    assert payload["oracle"] is theirs and payload["k"] == 1
    with pytest.raises(CheckpointRefused, match=rf"^checkpoint {path} refused: unreadable payload \(UnpicklingError\)$"):
        read_checkpoint(path, {}, KEY)


def refusal(path: Path, expect=None, key: bytes = KEY, **options) -> str:
    with pytest.raises(CheckpointRefused) as err:
        read_checkpoint(path, expect or {}, key, **options)
    return str(err.value)


def test_each_bad_file_is_refused_in_one_line_naming_it_and_why(tmp_path: Path):
    path = tmp_path / "c.ckpt"
    assert refusal(path) == f"checkpoint {path} refused: unreadable (No such file or directory)"
    write_checkpoint(path, {"config": "abc", "node": "env"}, [1, 2, 3], KEY)
    line, _, rest = path.read_bytes().partition(b"\n")
    mac, _, data = rest.partition(b"\n")
    header = json.loads(line)
    assert refusal(path, {"config": "xyz"}) == (f"checkpoint {path} refused: written for another configuration, "
                                                f"expected 'xyz'")
    assert refusal(path, {"node": "agent_a"}) == f"checkpoint {path} refused: its node is 'env', expected 'agent_a'"
    assert refusal(path, {"episodes": 5}) == f"checkpoint {path} refused: its episodes is None, expected 5"
    not_ours = f"checkpoint {path} refused: not an adrl checkpoint (its first line is not the adrl-checkpoint header)"
    for first in [b"hello", b"[1, 2]", json.dumps({**header, "format": "other"}).encode()]:
        path.write_bytes(first + b"\n" + rest)
        assert refusal(path) == not_ours
    path.write_bytes(json.dumps({**header, "version": 3}).encode() + b"\n" + rest)
    assert refusal(path) == f"checkpoint {path} refused: version 3, this adrl reads version 2"
    path.write_bytes(line + b"\n" + rest[:-3])
    assert refusal(path) == f"checkpoint {path} refused: truncated ({len(data) - 3} of {len(data)} payload bytes)"
    path.write_bytes(line + b"\n" + mac + b"\n" + data[:-1] + bytes([data[-1] ^ 1]))
    assert refusal(path) == (f"checkpoint {path} refused: {BAD_MAC}; corrupt too (its payload does not match its "
                             f"SHA-256)")
    path.write_bytes(line + b"\n" + rest)
    assert read_checkpoint(path, {"config": "abc", "node": "env"}, KEY)[1] == [1, 2, 3]


# --- what the MAC guards ----------------------------------------------------------------------------------------


def written(tmp_path: Path, payload: object = (1, 2, 3)) -> Path:
    path = tmp_path / "m.ckpt"
    write_checkpoint(path, {"config": "abc", "node": "env", "episodes": 40}, payload, KEY)
    return path


def test_a_payload_byte_changed_with_its_sha256_to_match_is_refused_by_the_mac(tmp_path: Path):
    path = written(tmp_path, list(range(100)))
    header, mac, data = parts(path)
    for at in (0, len(data) // 2, len(data) - 1):  # the pickle's protocol byte, a value, its STOP
        edited = data[:at] + bytes([data[at] ^ 0x10]) + data[at + 1:]
        forged = json.dumps({**header, "sha256": hashlib.sha256(edited).hexdigest()}, sort_keys=True).encode()
        path.write_bytes(forged + b"\n" + mac + b"\n" + edited)
        assert refusal(path) == f"checkpoint {path} refused: {BAD_MAC}"
        assert refusal(path, unpickle=False) == f"checkpoint {path} refused: {BAD_MAC}", "verified without loading too"


@pytest.mark.parametrize("field, value", [("episodes", 41), ("config", "abd"), ("node", "agent_a"),
                                          ("code", {"adrl": "9.9", "commit": None}), ("extra", 1)])
def test_an_edited_header_field_is_refused_by_the_mac(tmp_path: Path, field: str, value: object):
    path = written(tmp_path)
    header, mac, data = parts(path)
    path.write_bytes(json.dumps({**header, field: value}, sort_keys=True).encode() + b"\n" + mac + b"\n" + data)
    assert refusal(path) == f"checkpoint {path} refused: {BAD_MAC}"
    path.write_bytes(json.dumps(header, sort_keys=True, indent=None, separators=(",", ":")).encode() + b"\n" + mac +
                     b"\n" + data)
    assert refusal(path) == f"checkpoint {path} refused: {BAD_MAC}", "the MAC is over the header's exact bytes"


def test_another_runs_checkpoint_is_refused_by_the_mac(tmp_path: Path):
    path = tmp_path / "theirs.ckpt"
    write_checkpoint(path, {"config": "abc"}, [1, 2, 3], OTHER_KEY)
    assert refusal(path, {"config": "abc"}) == f"checkpoint {path} refused: {BAD_MAC}"
    assert read_checkpoint(path, {"config": "abc"}, OTHER_KEY)[1] == [1, 2, 3], "its own run reads it"


def test_a_file_without_a_mac_is_refused(tmp_path: Path):
    path = written(tmp_path)
    header, mac, data = parts(path)
    line = path.read_bytes().partition(b"\n")[0]
    no_mac = f"checkpoint {path} refused: it has no MAC (its second line is not 64 hex digits)"
    for second in [b"", mac[:-1], mac + b"0", mac.upper(), b" " + mac[1:]]:
        path.write_bytes(line + b"\n" + second + b"\n" + data)
        assert refusal(path) == no_mac, second
    path.write_bytes(line + b"\n" + data)  # the MAC line left out
    assert refusal(path) == no_mac
    old = {k: v for k, v in header.items() if k != "code"}
    path.write_bytes(json.dumps({**old, "version": 1}, sort_keys=True).encode() + b"\n" + data)
    assert refusal(path) == f"checkpoint {path} refused: version 1, this adrl reads version 2", \
        "a checkpoint of the format before the MAC"


UNPICKLED: list[str] = []


def _record(what: str) -> str:
    UNPICKLED.append(what)
    return what


class Tripwire:
    """Unpickling it calls _record: a stand-in for a pickle that runs code when loaded."""

    def __reduce__(self):  # type: ignore[no-untyped-def]
        return _record, ("unpickled",)


def test_nothing_is_unpickled_before_the_mac_passes(tmp_path: Path):
    UNPICKLED.clear()
    path = written(tmp_path, Tripwire())
    header, mac, data = parts(path)
    assert refusal(path, key=OTHER_KEY) == f"checkpoint {path} refused: {BAD_MAC}"
    path.write_bytes(json.dumps({**header, "episodes": 1}, sort_keys=True).encode() + b"\n" + mac + b"\n" + data)
    assert refusal(path, {"episodes": 1}) == f"checkpoint {path} refused: {BAD_MAC}"
    path.write_bytes(signed(header, data, KEY))
    assert refusal(path, {"node": "agent_a"}).endswith("its node is 'env', expected 'agent_a'")
    assert read_checkpoint(path, {}, KEY, unpickle=False)[1] is None
    assert UNPICKLED == [], "no refused file, and no file only verified, was unpickled"
    assert read_checkpoint(path, {}, KEY)[1] == "unpickled" and UNPICKLED == ["unpickled"], "the tripwire works"


OLD_CODE = {"adrl": "0.0.9", "commit": "abc1234" + "0" * 33}


def test_another_code_versions_checkpoint_is_refused_naming_both_unless_allowed(tmp_path: Path, monkeypatch):
    path = tmp_path / "old.ckpt"
    with monkeypatch.context() as old_adrl:
        old_adrl.setattr(checkpoint_files, "code_version", lambda: dict(OLD_CODE))
        write_checkpoint(path, {"config": "abc"}, [1, 2, 3], KEY)
    this = code_version()
    this_one = f"adrl {this['adrl']} " + (f"(commit {this['commit'][:7]})" if this["commit"] else "(no git commit)")
    with pytest.raises(OtherCodeVersion) as err:
        read_checkpoint(path, {"config": "abc"}, KEY)
    assert str(err.value) == (f"checkpoint {path} refused: written by adrl 0.0.9 (commit abc1234), this is {this_one}; "
                              f"--allow-other-version goes on from it")
    assert read_checkpoint(path, {"config": "abc"}, KEY, allow_other_version=True)[1] == [1, 2, 3]
    assert "written for another configuration" in refusal(path, {"config": "xyz"}, allow_other_version=True), \
        "allowing another code version allows nothing else"
    with monkeypatch.context() as installed:  # the same release, but not run from a checkout
        installed.setattr(checkpoint_files, "code_version", lambda: {"adrl": this["adrl"], "commit": None})
        write_checkpoint(path, {}, [1], KEY)
    if this["commit"] is not None:
        assert refusal(path) == (f"checkpoint {path} refused: written by adrl {this['adrl']} (no git commit), this is "
                                 f"{this_one}; --allow-other-version goes on from it")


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


def test_a_store_signs_with_its_folders_key_made_once_for_its_owner_only(tmp_path: Path):
    store = CheckpointStore(tmp_path, "{}")
    key_file = tmp_path / RUN_KEY_FILE
    assert key_file.stat().st_mode & 0o777 == 0o600 and bytes.fromhex(key_file.read_text()) == store.key
    store.save(job(), 20, False, "twenty")
    again = CheckpointStore(tmp_path, "{}")
    assert again.key == store.key and again.load(job()) == Checkpoint(20, False, "twenty")
    _, mac, data = parts(store.path(job()))
    line = store.path(job()).read_bytes().partition(b"\n")[0]
    assert mac == hmac.new(store.key, line + b"\n" + data, hashlib.sha256).hexdigest().encode()


def test_a_checkpoint_copied_from_another_runs_folder_is_refused_and_the_job_starts_over(tmp_path: Path, capsys):
    (tmp_path / "theirs").mkdir()
    theirs = CheckpointStore(tmp_path / "theirs", "{}")
    theirs.save(job(), 20, False, "their twenty")
    ours = CheckpointStore(tmp_path, "{}")
    ours.folder.mkdir()
    theirs.path(job()).rename(ours.path(job()))
    assert ours.load(job()) is None
    assert capsys.readouterr().err.splitlines() == [f"adrl: checkpoint {ours.path(job())} refused: {BAD_MAC}; using "
                                                    f"the previous one"]


def test_a_store_stops_at_a_checkpoint_of_another_code_version_unless_allowed(tmp_path: Path, monkeypatch, capsys):
    store = CheckpointStore(tmp_path, "{}")
    with monkeypatch.context() as old_adrl:
        old_adrl.setattr(checkpoint_files, "code_version", lambda: dict(OLD_CODE))
        store.save(job(), 20, False, "twenty")
    with pytest.raises(AdrlError, match=rf"^checkpoint {store.path(job())} refused: written by adrl 0.0.9 \(commit "
                                        r"abc1234\), this is adrl .*; --allow-other-version goes on from it$"):
        store.load(job())
    assert capsys.readouterr().err == "", "not passed over for the previous one, nor for a fresh start"
    assert CheckpointStore(tmp_path, "{}", allow_other_version=True).load(job()) == Checkpoint(20, False, "twenty")


# --- a distributed run's checkpoints -------------------------------------------------------------------------------


def test_checkpoints_are_due_every_kth_episode_but_not_after_the_last_nor_when_off():
    assert [e for e in range(10) if checkpoint_due(e, 10, 3)] == [2, 5, 8]
    assert [e for e in range(9) if checkpoint_due(e, 9, 3)] == [2, 5]
    assert [e for e in range(4) if checkpoint_due(e, 4, 1)] == [0, 1, 2]
    assert not any(checkpoint_due(e, 10, 0) for e in range(10))
    assert not any(checkpoint_due(e, 10, -2) for e in range(10))
    assert agent_node("a7") == "agent_a7"


def test_a_node_keeps_its_newest_files_named_by_episodes(tmp_path: Path):
    node = NodeCheckpoints(tmp_path, "env", "h1", KEY)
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
    env = NodeCheckpoints(tmp_path, "env", "h1", KEY)
    env.save(10, "x", externals={})
    assert env.verified(10) is None
    env.path(10).rename(env.path(20))
    assert env.verified(20) == f"checkpoint {env.path(20)} refused: its episodes is 10, expected 20"
    with pytest.raises(CheckpointRefused, match="its episodes is 10, expected 20"):
        env.load(20)
    env.path(20).rename(tmp_path / "checkpoints" / "env" / "000000010.ckpt")
    agent = NodeCheckpoints(tmp_path, "agent_a", "h1", KEY)
    agent.folder.mkdir(parents=True)
    env.path(10).rename(agent.path(10))
    assert agent.verified(10) == f"checkpoint {agent.path(10)} refused: its node is 'env', expected 'agent_a'"
    other = NodeCheckpoints(tmp_path, "agent_a", "h2", KEY)
    assert "written for another configuration" in other.verified(10)


def test_a_nodes_externals_are_the_loaders_and_a_file_is_verified_without_them(tmp_path: Path):
    agent = NodeCheckpoints(tmp_path, "agent_a", "h", KEY)
    mine, theirs = Oracle(), Oracle()
    agent.save(10, {"oracle": mine, "q": 1.5}, externals={"oracle": mine})
    assert agent.verified(10) is None, "checked whole (length, checksum) without unpickling"
    loaded = agent.load(10, externals={"oracle": theirs})
    assert loaded["oracle"] is theirs and loaded["q"] == 1.5
    with pytest.raises(CheckpointRefused, match="unreadable payload"):
        agent.load(10)
    assert common_boundary(tmp_path, {"agent_a": KEY}, "h") == (10, [])


def test_the_boundary_to_go_on_from_is_the_newest_one_every_node_has_whole(tmp_path: Path):
    nodes = {"env": KEY, "agent_a": KEY}
    assert common_boundary(tmp_path, nodes, "h") == (0, [])
    assert common_boundary(tmp_path, {}, "h") == (0, [])
    env, agent = (NodeCheckpoints(tmp_path, n, "h", KEY) for n in nodes)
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


def test_a_nodes_checkpoint_with_another_key_or_of_another_code_version_is_refused_for_an_older_boundary(
        tmp_path: Path, monkeypatch):
    nodes = {"env": KEY, "agent_a": OTHER_KEY}
    env, agent = (NodeCheckpoints(tmp_path, n, "h", key) for n, key in nodes.items())
    for e in (10, 20):
        env.save(e, e)
        agent.save(e, e)
    with monkeypatch.context() as old_adrl:
        old_adrl.setattr(checkpoint_files, "code_version", lambda: dict(OLD_CODE))
        env.save(30, 30)
        agent.save(30, 30)
    NodeCheckpoints(tmp_path, "agent_a", "h", KEY).save(20, "the env's key is not the agent's")
    episodes, refused = common_boundary(tmp_path, nodes, "h")
    assert episodes == 10
    assert [line.partition(" refused: ")[2] for line in refused] == [
        *(f"written by adrl 0.0.9 (commit abc1234), this is {checkpoint_files.describe_code(code_version())}; "
          f"--allow-other-version goes on from it; using an older boundary" for _ in nodes),
        f"{BAD_MAC}; using an older boundary"]
    assert refused[2].startswith(f"checkpoint {agent.path(20)} refused")
    assert common_boundary(tmp_path, nodes, "h", allow_other_version=True) == (30, [])
    assert NodeCheckpoints(tmp_path, "env", "h", KEY, allow_other_version=True).load(30) == 30
    with pytest.raises(OtherCodeVersion):
        env.load(30)

