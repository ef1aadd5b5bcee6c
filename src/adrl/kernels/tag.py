"""An answer's tag inside the agent's compiled step: HMAC with SHA-256, as adrl/auth/tags.py signs.

``sign_answer`` (adrl/auth/tags.py) tags every answer of a run with its session key through Python's hmac; on
the agent's usual step that is a slice, a one-shot OpenSSL call and two concatenations of bytes after the
compiled step returns, ~20 us right after a message woke the process (docs/design.md, "Distributed speed").
Here the same tag is written into the answer's template by the compiled step itself (FIPS 180-4's SHA-256,
RFC 2104's HMAC over the key's precomputed inner and outer blocks). Only the signing side is compiled: the
environment checks every tag with Python's hmac (``answer_tag_problem``), so a wrong tag here is refused
there, never accepted. Tests hold it to Python's hmac on RFC 4231's vectors and on random keys and
messages, and the agent's answers to ``Wire.answer``'s bytes (tests/core/test_compiled_tag.py).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .base import inline, njit

BLOCK = 64
"""SHA-256's block, in bytes: keys up to it are used as they are (longer ones are not needed here)."""

_K = np.array([
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2,
], np.int64)
_H0 = np.array([0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19],
               np.int64)
_MASK = 0xFFFFFFFF


@inline
def _rotr(x: Any, n: Any) -> Any:
    return ((x >> n) | (x << (32 - n))) & _MASK


@njit
def _compress(h: Any, block: Any, w: Any) -> Any:
    """One SHA-256 block (64 bytes) into the state ``h`` (8 words held in int64); ``w``: 64 words of scratch."""
    for i in range(16):
        w[i] = (np.int64(block[4 * i]) << 24) | (np.int64(block[4 * i + 1]) << 16) | \
            (np.int64(block[4 * i + 2]) << 8) | np.int64(block[4 * i + 3])
    for i in range(16, 64):
        s0 = _rotr(w[i - 15], 7) ^ _rotr(w[i - 15], 18) ^ (w[i - 15] >> 3)
        s1 = _rotr(w[i - 2], 17) ^ _rotr(w[i - 2], 19) ^ (w[i - 2] >> 10)
        w[i] = (w[i - 16] + s0 + w[i - 7] + s1) & _MASK
    a, b, c, d, e, f, g, hh = h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7]
    for i in range(64):
        t1 = (hh + (_rotr(e, 6) ^ _rotr(e, 11) ^ _rotr(e, 25)) + ((e & f) ^ ((e ^ _MASK) & g)) + _K[i] + w[i]) & _MASK
        t2 = ((_rotr(a, 2) ^ _rotr(a, 13) ^ _rotr(a, 22)) + ((a & b) ^ (a & c) ^ (b & c))) & _MASK
        hh, g, f, e, d, c, b, a = g, f, e, (d + t1) & _MASK, c, b, a, (t1 + t2) & _MASK
    h[0], h[1], h[2], h[3] = (h[0] + a) & _MASK, (h[1] + b) & _MASK, (h[2] + c) & _MASK, (h[3] + d) & _MASK
    h[4], h[5], h[6], h[7] = (h[4] + e) & _MASK, (h[5] + f) & _MASK, (h[6] + g) & _MASK, (h[7] + hh) & _MASK


@njit
def _finish(h: Any, message: Any, before: Any, out: Any, scratch: Any) -> Any:
    """SHA-256 of (``before`` bytes already in ``h``) + ``message`` into the 32 bytes of ``out``; ``scratch``:
    64 int64 words of work area."""
    w, block = scratch[:64], np.zeros(BLOCK, np.uint8)
    n = len(message)
    full = n // BLOCK
    for k in range(full):
        _compress(h, message[k * BLOCK:(k + 1) * BLOCK], w)
    rest = n - full * BLOCK
    block[:rest] = message[full * BLOCK:]
    block[rest] = 0x80
    bits = (before + n) * 8
    if rest + 1 > BLOCK - 8:
        _compress(h, block, w)
        block[:] = 0
    for i in range(8):
        block[BLOCK - 1 - i] = (bits >> (8 * i)) & 0xFF
    _compress(h, block, w)
    for i in range(8):
        for j in range(4):
            out[4 * i + j] = (h[i] >> (24 - 8 * j)) & 0xFF


@njit
def hmac_pads(key: Any) -> Any:
    """The states after the key's inner and outer blocks (RFC 2104): (2, 8) int64, for ``hmac_sha256``."""
    pads = np.zeros((2, 8), np.int64)
    w = np.zeros(64, np.int64)
    for p, byte in ((0, 0x36), (1, 0x5C)):
        block = np.full(BLOCK, byte, np.uint8)
        for i in range(len(key)):
            block[i] = key[i] ^ byte
        pads[p] = _H0
        _compress(pads[p], block, w)
    return pads


@njit
def hmac_sha256(pads: Any, message: Any, out: Any) -> Any:
    """HMAC-SHA256 of ``message`` under the key of ``pads`` (``hmac_pads``) into the 32 bytes of ``out``."""
    scratch = np.zeros(64, np.int64)
    inner_h, inner = pads[0].copy(), np.zeros(32, np.uint8)
    _finish(inner_h, message, BLOCK, inner, scratch)
    outer_h = pads[1].copy()
    _finish(outer_h, inner, BLOCK, out, scratch)


def key_pads(key: bytes) -> np.ndarray:
    """``hmac_pads`` of a key of up to BLOCK bytes (adrl/auth/tags.py's session keys are 32)."""
    if len(key) > BLOCK:
        raise ValueError(f"a key of {len(key)} bytes; compiled tags take keys of up to {BLOCK} bytes")
    pads: np.ndarray = hmac_pads(np.frombuffer(key, np.uint8))
    return pads
