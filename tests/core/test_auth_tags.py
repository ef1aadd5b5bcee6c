"""The party key files and the tags on a run's messages (docs/agent-contract.md, "Who may answer").

The tags are pinned to values of HMAC-SHA256 over the bytes the contract names, so another
implementation of an agent (or the compiled tag, adrl/kernels/tag.py) can check itself against them.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import os
import stat
import struct
from pathlib import Path
from types import SimpleNamespace

import pytest

from adrl.auth import (
    TAG_LENGTH,
    AuthError,
    answer_tag_problem,
    cost_tag,
    cost_tag_problem,
    existing_keys,
    folder_key,
    make_keys,
    read_keys,
    registered_tag,
    registered_tag_problem,
    registration_tag,
    registration_tag_problem,
    session_key,
    sign_answer,
    sign_state,
    state_tag_problem,
)


def test_each_party_gets_one_owner_only_file_with_the_keys_it_shares_and_no_other(tmp_path: Path):
    folder = tmp_path / "hosts" / "keys"  # made with its parents
    files = make_keys(folder, ["x", "y"])
    assert list(files) == ["oracle", "env", "agent:x", "agent:y"]
    assert sorted(p.name for p in folder.iterdir()) == ["agent-x.key", "agent-y.key", "env.key", "oracle.key"]
    assert stat.S_IMODE(folder.stat().st_mode) == 0o700
    keys = {party: read_keys(path, party) for party, path in files.items()}
    for party, path in files.items():
        assert stat.S_IMODE(path.stat().st_mode) == 0o600, party
    assert sorted(keys["env"].peers) == ["agent:x", "agent:y", "oracle"]
    assert sorted(keys["oracle"].peers) == ["agent:x", "agent:y", "env"]
    assert sorted(keys["agent:x"].peers) == ["env", "oracle"], "an agent shares no key with another agent"
    for a, b in [("env", "agent:x"), ("env", "agent:y"), ("oracle", "agent:x"), ("env", "oracle")]:
        assert keys[a].with_peer(b) == keys[b].with_peer(a), (a, b)
    x_holds = set(keys["agent:x"].peers.values()) | {keys["agent:x"].own}
    y_only = {keys["agent:y"].with_peer("env"), keys["agent:y"].with_peer("oracle"), keys["agent:y"].own,
              keys["env"].own, keys["oracle"].own, keys["env"].with_peer("oracle")}
    assert not x_holds & y_only, "agent x holds nothing to tag as y, or as the environment or oracle to y"
    assert len({k.key_set for k in keys.values()}) == 1 and len(keys["env"].key_set) == 16
    with pytest.raises(AuthError) as err:
        keys["agent:x"].with_peer("agent:y")
    assert str(err.value) == "the keys of agent:x share none with agent:y; it shares keys with ['env', 'oracle']"
    other = {party: read_keys(path, party) for party, path in make_keys(tmp_path / "other", ["x", "y"]).items()}
    assert other["agent:x"].with_peer("env") != keys["agent:x"].with_peer("env"), "each set is drawn anew"
    assert other["env"].key_set != keys["env"].key_set


def test_keys_are_never_overwritten_and_a_run_folder_goes_on_with_all_of_its_own(tmp_path: Path):
    folder = tmp_path / "keys"
    assert existing_keys(folder, ["x"]) is None
    files = make_keys(folder, ["x"])
    before = {p: p.read_bytes() for p in files.values()}
    with pytest.raises(AuthError) as err:
        make_keys(folder, ["x"])
    assert str(err.value) == (f"{folder} already holds key files (agent-x.key, env.key, oracle.key); keys are never "
                              f"overwritten: remove them or pick another folder")
    assert {p: p.read_bytes() for p in files.values()} == before
    assert existing_keys(folder, ["x"]) == files
    (folder / "oracle.key").unlink()
    (folder / "env.key").unlink()
    with pytest.raises(AuthError) as err:
        existing_keys(folder, ["x"])
    assert str(err.value) == f"{folder} holds only some of the run's key files (missing env.key, oracle.key)"


def test_a_key_file_of_another_party_open_to_others_or_malformed_is_refused_in_one_line(tmp_path: Path):
    files = make_keys(tmp_path / "keys", ["x", "y"])
    with pytest.raises(AuthError) as err:
        read_keys(files["agent:y"], "agent:x")
    assert str(err.value) == (f"the key file {files['agent:y']} is agent:y's, not agent:x's: each node takes its own "
                              f"party's file (agent-x.key)")
    with pytest.raises(AuthError) as err:
        read_keys(files["agent:x"], "env")
    assert "is agent:x's, not env's" in str(err.value)
    os.chmod(files["env"], 0o640)
    with pytest.raises(AuthError) as err:
        read_keys(files["env"], "env")
    assert str(err.value) == (f"the key file {files['env']} is open to others (mode 640); accepted is 600: "
                              f"chmod 600 {files['env']}")
    data = json.loads(files["oracle"].read_text())
    for name, spoiled in [("short", {**data, "own": "ab" * 16}), ("format", {**data, "format": "other"}),
                          ("no-peers", {k: v for k, v in data.items() if k != "peers"}), ("list", [1])]:
        path = tmp_path / name
        path.write_text(json.dumps(spoiled))
        os.chmod(path, 0o600)
        with pytest.raises(AuthError) as err:
            read_keys(path, "oracle")
        assert str(err.value) == (f"the key file {path} is not an adrl key file; make one with "
                                  f"`adrl keys DIR --agents ID...`"), name
    missing = tmp_path / "missing.key"
    with pytest.raises(AuthError) as err:
        read_keys(missing, "env")
    assert str(err.value).startswith(f"cannot read the key file {missing} (No such file or directory)")
    link = tmp_path / "link.key"
    link.symlink_to(files["agent:x"])  # a private, well-formed file: refused only for being reached by a link
    with pytest.raises(AuthError) as err:
        read_keys(link, "agent:x")
    assert str(err.value).startswith(f"cannot read the key file {link} (Too many levels of symbolic links)")


def test_a_folders_key_is_made_once_for_its_owner_and_read_back(tmp_path: Path):
    path = tmp_path / "run.key"
    key = folder_key(path)
    assert len(key) == 32 and stat.S_IMODE(path.stat().st_mode) == 0o600
    assert folder_key(path) == key
    assert folder_key(tmp_path / "other.key") != key
    link = tmp_path / "link.key"
    link.symlink_to(path)
    with pytest.raises(AuthError) as err:
        folder_key(link)
    assert str(err.value) == f"the run's key {link} is not readable 64 hex digits; remove it to start the run afresh"
    os.chmod(path, 0o644)
    with pytest.raises(AuthError) as err:
        folder_key(path)
    assert str(err.value) == (f"the run's key {path} is open to others or not 64 hex digits (accepted: mode 600, "
                              f"32 bytes)")


def test_a_session_key_is_bound_to_the_pair_the_runs_nonce_and_the_session():
    key = session_key(bytes(32), bytes(16), "s")
    assert key == hmac.new(bytes(32), b"adrl session key\0" + struct.pack("<I", 16) + bytes(16)
                           + struct.pack("<I", 1) + b"s", hashlib.sha256).digest()
    assert len({key, session_key(bytes([1]) * 32, bytes(16), "s"), session_key(bytes(32), bytes([1]) * 16, "s"),
                session_key(bytes(32), bytes(16), "t")}) == 4


def answer(body: bytes) -> bytes:
    """An answer as an encoder writes it: the content, the tag's CDR length (32) and 32 zero bytes."""
    return body + struct.pack("<I", 32) + bytes(32)


def test_an_answer_is_signed_in_place_over_every_byte_before_the_tags_length():
    body = b"\x00\x01\x00\x00" + b"content!"
    signed = sign_answer(b"k", answer(body))
    assert TAG_LENGTH == 32 and len(signed) == len(body) + 36
    assert signed[:len(body)] == body and signed[len(body):len(body) + 4] == b"\x20\x00\x00\x00"
    assert signed[-32:] == hmac.new(b"k", body, hashlib.sha256).digest()
    assert answer_tag_problem(b"k", signed) is None
    assert answer_tag_problem(b"other", signed) == "bad_tag"


def test_a_known_answers_tag():
    signed = sign_answer(b"k", answer(b"body"))
    assert signed == b"body" + b"\x20\x00\x00\x00" + bytes.fromhex(
        "c6d811ef3aeb02437cd423f1abe13209041864630bdc4e2c04def5c7b0031a23")


def test_an_answer_without_room_for_a_tag_or_without_its_length_field_has_none():
    signed = sign_answer(b"k", answer(b"1234"))  # 4 + 4 + 32 = 40 bytes: the shortest taggable answer
    assert len(signed) == 40 and answer_tag_problem(b"k", signed) is None
    assert answer_tag_problem(b"k", signed[1:]) == "missing_tag"
    assert answer_tag_problem(b"k", b"") == "missing_tag"
    wrong_length = signed[:4] + struct.pack("<I", 31) + signed[8:]
    assert answer_tag_problem(b"k", wrong_length) == "missing_tag"
    for i in range(len(signed)):
        spoiled = bytearray(signed)
        spoiled[i] ^= 0x40
        assert answer_tag_problem(b"k", bytes(spoiled)) in ("bad_tag", "missing_tag"), i
    assert answer_tag_problem(b"k", signed[:-1] + bytes([signed[-1] ^ 1])) == "bad_tag"


def test_a_registrations_tag_covers_the_runs_nonce_and_each_of_its_fields_apart():
    key, nonce = bytes(32), bytes(range(16))
    tag = registration_tag(key, nonce, "x", "jal", "s1", "h")
    assert tag == hmac.new(key, b"adrl register\0" + b"".join(struct.pack("<I", len(f)) + f for f in (
        nonce, b"x", b"jal", b"s1", b"h")), hashlib.sha256).digest()
    assert registration_tag_problem(key, tag, nonce, "x", "jal", "s1", "h") is None
    assert registration_tag_problem(key, bytearray(tag), nonce, "x", "jal", "s1", "h") is None, "as a field gives it"
    assert registration_tag_problem(key, b"", nonce, "x", "jal", "s1", "h") == "missing_tag"
    for fields in [("y", "jal", "s1", "h"), ("x", "sarsa", "s1", "h"), ("x", "jal", "s2", "h"), ("x", "jal", "s1", "g"),
                   ("xj", "al", "s1", "h")]:
        assert registration_tag_problem(key, tag, nonce, *fields) == "bad_tag", fields
    assert registration_tag_problem(key, tag, bytes(16), "x", "jal", "s1", "h") == "bad_tag", "another run's nonce"
    assert registration_tag_problem(bytes([1]) * 32, tag, nonce, "x", "jal", "s1", "h") == "bad_tag"


def registered(**fields: object) -> SimpleNamespace:
    base = dict(accepted=True, message="m", index=1, agent_ids=["x", "y"], task="box-pushing", goal=[4, 4],
                extent=[9, 9], frame=[], episodes=300, greedy_every=10)
    return SimpleNamespace(**{**base, **fields})


def test_the_answer_to_a_registration_is_tagged_over_the_session_the_nonce_and_every_field():
    key, nonce = bytes(32), bytes(range(16))
    answer = registered()
    answer.tag = registered_tag(key, nonce, "s1", answer)
    assert registered_tag_problem(key, nonce, "s1", answer) is None
    assert registered_tag_problem(key, nonce, "s2", answer) == "bad_tag", "another process's answer"
    assert registered_tag_problem(key, bytes(16), "s1", answer) == "bad_tag", "another run's answer"
    for field, value in [("accepted", False), ("message", "n"), ("index", 0), ("agent_ids", ["y", "x"]),
                         ("task", "navigation"), ("goal", [4, 5]), ("extent", [9, 8]), ("episodes", 30),
                         ("frame", [0.0] * 8 + [8.0]),
                         ("greedy_every", 0)]:
        spoiled = registered(**{field: value})
        spoiled.tag = answer.tag
        assert registered_tag_problem(key, nonce, "s1", spoiled) == "bad_tag", field
    answer.tag = b""
    assert registered_tag_problem(key, nonce, "s1", answer) == "missing_tag"


def state(body: bytes, agents: int) -> bytes:
    """A state as an encoder writes it: the content, the tags' CDR length and 32 zero bytes per agent."""
    return body + struct.pack("<I", 32 * agents) + bytes(32 * agents)


def test_a_state_carries_one_tag_per_agent_each_under_its_own_key_over_every_byte_before_the_tags():
    body = b"\x00\x01\x00\x00" + b"the state"
    keys = [b"kx", b"ky", b"kz"]
    signed = sign_state(keys, state(body, 3))
    assert signed[:len(body)] == body and signed[len(body):len(body) + 4] == struct.pack("<I", 96)
    for i, key in enumerate(keys):
        assert signed[len(body) + 4 + 32 * i:len(body) + 36 + 32 * i] == hmac.new(key, body, hashlib.sha256).digest()
        assert state_tag_problem(key, signed, i, 3) is None
    assert state_tag_problem(b"kx", signed, 1, 3) == "bad_tag", "x's tag is not y's"
    assert state_tag_problem(b"other", signed, 0, 3) == "bad_tag"
    assert state_tag_problem(b"kx", signed, 0, 2) == "missing_tag", "a state for another team size"
    assert state_tag_problem(b"kx", body, 0, 3) == "missing_tag"
    assert state_tag_problem(b"kx", state(body, 3), 0, 3) == "bad_tag", "zeros are no tag"
    y_tag = range(len(body) + 36, len(body) + 68)
    for i in range(len(signed)):
        spoiled = bytearray(signed)
        spoiled[i] ^= 0x40
        others = len(body) + 4 <= i < len(body) + 100 and i not in y_tag
        assert state_tag_problem(b"ky", bytes(spoiled), 1, 3) == (None if others else "bad_tag" if i in y_tag or
                                                                    i < len(body) else "missing_tag"), i


def test_the_oracles_answer_is_tagged_over_who_asked_its_challenge_the_question_and_the_costs():
    key, challenge = bytes(32), bytes(range(16))
    question = ("x", challenge, 2, [0, 0, 1, 1], [1, 1, 2, 2])
    tag = cost_tag(key, *question, [1.4142135623730951, float("inf")])
    assert cost_tag_problem(key, tag, *question, [1.4142135623730951, float("inf")]) is None
    assert cost_tag_problem(key, tag, *question, [1.4142135623730951, 1.0]) == "bad_tag", "a false feasible"
    assert cost_tag_problem(key, tag, "y", *question[1:], [1.4142135623730951, float("inf")]) == "bad_tag"
    assert cost_tag_problem(key, tag, "x", bytes(16), *question[2:], [1.4142135623730951, float("inf")]) == "bad_tag"
    assert cost_tag_problem(key, tag, "x", challenge, 2, [0, 0, 1, 2], [1, 1, 2, 2],
                            [1.4142135623730951, float("inf")]) == "bad_tag"
    assert cost_tag_problem(key, b"", *question, [1.4142135623730951, float("inf")]) == "missing_tag"


def by_hand(key: bytes, label: bytes, *fields: bytes) -> bytes:
    """A tag as docs/agent-contract.md spells it out ("Who may answer"): the label, a NUL, then each field as
    its length (uint32, little endian) and its bytes, under HMAC-SHA256: another implementation's reading."""
    content = label + b"\0" + b"".join(len(f).to_bytes(4, "little") + f for f in fields)
    return hmac.new(key, content, hashlib.sha256).digest()


def test_the_registration_answers_and_cost_answers_tags_are_those_the_contract_spells_out():
    key, nonce, challenge = bytes(range(32)), bytes(range(16)), bytes(range(100, 116))
    answer = registered(agent_ids=["x", "y", "zed"], goal=[4, -4], extent=[9, 8])
    assert registered_tag(key, nonce, "s1", answer) == by_hand(
        key, b"adrl registered", nonce, b"s1", b"\x01", b"m", (1).to_bytes(4, "little"), b"x\0y\0zed",
        b"box-pushing", struct.pack("<2i", 4, -4), struct.pack("<2i", 9, 8), b"", (300).to_bytes(4, "little"),
        (10).to_bytes(4, "little"))
    plane = registered(task="continuous-navigation", frame=[0.0, 0.0, 21.0, 21.0, 20.5, 20.5, 0.5, 1.0, 8.0])
    assert registered_tag(key, nonce, "s1", plane) == by_hand(
        key, b"adrl registered", nonce, b"s1", b"\x01", b"m", (1).to_bytes(4, "little"), b"x\0y",
        b"continuous-navigation", struct.pack("<2i", 4, 4), struct.pack("<2i", 9, 9),
        struct.pack("<9d", 0.0, 0.0, 21.0, 21.0, 20.5, 20.5, 0.5, 1.0, 8.0), (300).to_bytes(4, "little"),
        (10).to_bytes(4, "little"))
    assert cost_tag(key, "x", challenge, 2, [0, 0, 1, -1], [1, 1, 2, 2], [1.5, float("inf")]) == by_hand(
        key, b"adrl cost", b"x", challenge, (2).to_bytes(4, "little"), struct.pack("<4i", 0, 0, 1, -1),
        struct.pack("<4i", 1, 1, 2, 2), struct.pack("<2d", 1.5, float("inf")))
    assert cost_tag(key, "x", challenge, 2, [0.5, 0.25], [1.0, -2.0], [2.3], "d") == by_hand(
        key, b"adrl cost", b"x", challenge, (2).to_bytes(4, "little"), struct.pack("<2d", 0.5, 0.25),
        struct.pack("<2d", 1.0, -2.0), struct.pack("<1d", 2.3))
    assert session_key(key, nonce, "s1") == by_hand(key, b"adrl session key", nonce, b"s1")


def test_the_shortest_taggable_state_is_its_encapsulation_header_alone():
    signed = sign_state([b"k"], state(b"\x00\x01\x00\x00", 1))  # 4 + 4 + 32: the header, the length, one tag
    assert len(signed) == 40 and state_tag_problem(b"k", signed, 0, 1) is None
    assert state_tag_problem(b"k", signed[1:], 0, 1) == "missing_tag"
