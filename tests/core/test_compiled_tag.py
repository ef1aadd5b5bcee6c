"""The compiled answer tag equals Python's hmac with SHA-256 (adrl/auth.py signs with it)."""

from __future__ import annotations

import hashlib
import hmac

import numpy as np
import pytest

from adrl.kernels.tag import BLOCK, hmac_sha256, key_pads


def tag(key: bytes, message: bytes) -> bytes:
    out = np.zeros(32, np.uint8)
    hmac_sha256(key_pads(key), np.frombuffer(message, np.uint8), out)
    return out.tobytes()


@pytest.mark.parametrize("key, message, expected", [  # RFC 4231, test cases 1, 2 and 4
    (b"\x0b" * 20, b"Hi There", "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7"),
    (b"Jefe", b"what do ya want for nothing?", "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843"),
    (bytes(range(1, 26)), b"\xcd" * 50, "82558a389a443c0ea4cc819899f2083a85f0faa3e578f8077a2e3ff46729665b"),
])
def test_rfc_4231_vectors(key, message, expected):
    assert tag(key, message).hex() == expected


def test_random_keys_and_messages_of_every_length_near_the_block_edges():
    rng = np.random.default_rng(5)
    for length in [*range(0, 3 * BLOCK + 2), 1000]:
        key = rng.bytes(int(rng.integers(1, BLOCK + 1)))
        message = rng.bytes(length)
        assert tag(key, message) == hmac.digest(key, message, hashlib.sha256), length


def test_a_key_longer_than_a_block_is_refused_in_one_line():
    with pytest.raises(ValueError, match="65 bytes"):
        key_pads(bytes(65))
