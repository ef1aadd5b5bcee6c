"""The run secret, the agents' keys and the tags on what agents send (docs/agent-contract.md, "Who may answer").

The keys and tags are pinned to values of HMAC-SHA256 over the bytes the contract names, so another
implementation of an agent (or the compiled tag, adrl/kernels/tag.py) can check itself against them.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import stat
import struct
from pathlib import Path

import pytest

from adrl.auth import (
    TAG_LENGTH,
    AuthError,
    agent_key,
    agent_keys,
    answer_tag_problem,
    create_secret,
    read_secret,
    registration_tag,
    registration_tag_problem,
    sign_answer,
)

SECRET = bytes(range(32))
KEY_X = bytes.fromhex("9a1df3af601220a6bffbb2d7d2b15a19194ddc1e43553acf2f73f0f7237be6f3")
"""HMAC-SHA256(bytes 0..31, b"adrl agent key\\0x")."""


def private(path: Path, text: str, mode: int = 0o600) -> Path:
    path.write_text(text)
    os.chmod(path, mode)
    return path


def test_a_new_secret_is_64_hex_digits_for_its_owner_only_in_a_new_folder(tmp_path: Path):
    path = tmp_path / "a" / "b" / "run.secret"
    create_secret(path)
    text = path.read_text()
    assert text.endswith("\n") and len(text) == 65 and bytes.fromhex(text.strip())
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert read_secret(path) == bytes.fromhex(text.strip())
    create_secret(path)
    assert path.read_text() == text
    other = tmp_path / "a" / "b" / "other.secret"
    create_secret(other)
    assert other.read_text() != text, "each secret is drawn anew"


def test_a_secret_is_read_stripped_and_needs_at_least_32_hex_digits(tmp_path: Path):
    assert read_secret(private(tmp_path / "s", "  " + "ab" * 16 + "\n\n")) == bytes([0xAB]) * 16
    assert read_secret(str(private(tmp_path / "t", "0f" * 40))) == bytes([0x0F]) * 40
    for name, text in [("short", "ab" * 15), ("odd", "a" * 33), ("not-hex", "zz" * 16), ("empty", "")]:
        path = private(tmp_path / name, text)
        with pytest.raises(AuthError) as err:
            read_secret(path)
        assert str(err.value) == f"the run's secret {path} is not at least 32 hex digits; make one with `adrl secret FILE`"


@pytest.mark.parametrize("mode", [0o640, 0o604, 0o610, 0o601, 0o620, 0o602, 0o666])
def test_a_secret_open_to_the_group_or_others_is_refused(tmp_path: Path, mode: int):
    path = private(tmp_path / "s", "ab" * 16, mode)
    with pytest.raises(AuthError) as err:
        read_secret(path)
    assert str(err.value) == f"the run's secret {path} is open to others (mode {mode:o}); accepted is 600: chmod 600 {path}"


def test_an_owner_only_secret_may_have_any_owner_bits(tmp_path: Path):
    assert read_secret(private(tmp_path / "s", "ab" * 16, 0o700)) == bytes([0xAB]) * 16
    assert read_secret(private(tmp_path / "r", "ab" * 16, 0o400)) == bytes([0xAB]) * 16


def test_a_missing_secret_says_where_one_comes_from(tmp_path: Path):
    path = tmp_path / "missing.secret"
    with pytest.raises(AuthError) as err:
        read_secret(path)
    assert str(err.value) == (f"cannot read the run's secret {path} (No such file or directory); expected the file "
                              f"`adrl launch` wrote to the run folder, or one made with `adrl secret FILE`")


def test_each_agents_key_is_the_hmac_of_its_id():
    assert agent_key(SECRET, "x") == KEY_X
    assert agent_key(SECRET, "y") != KEY_X and agent_key(bytes(32), "x") != KEY_X
    assert agent_keys(SECRET, ["x", "y"]) == {"x": KEY_X, "y": agent_key(SECRET, "y")}
    assert agent_keys(SECRET, []) == {}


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


def test_a_registrations_tag_covers_each_of_its_fields_apart():
    key = bytes(32)
    tag = registration_tag(key, "x", "jal", "s1", "h")
    assert tag == bytes.fromhex("86fa643eaf345ed73faa73318bd57b2f7bd93b360ae523dcfa70ff60b90f75c4")
    assert registration_tag_problem(key, tag, "x", "jal", "s1", "h") is None
    assert registration_tag_problem(key, bytearray(tag), "x", "jal", "s1", "h") is None, "as a message field gives it"
    assert registration_tag_problem(key, b"", "x", "jal", "s1", "h") == "missing_tag"
    for fields in [("y", "jal", "s1", "h"), ("x", "sarsa", "s1", "h"), ("x", "jal", "s2", "h"), ("x", "jal", "s1", "g"),
                   ("xj", "al", "s1", "h")]:
        assert registration_tag_problem(key, tag, *fields) == "bad_tag", fields
    assert registration_tag_problem(bytes([1]) * 32, tag, "x", "jal", "s1", "h") == "bad_tag"
