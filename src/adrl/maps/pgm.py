"""PGM images as map_server reads them: P2 (ASCII) and P5 (binary), 8 and 16 bit, comments in the header.

Netpbm's rules: a header of magic, width, height and maxval (1..65535) separated
by whitespace, with ``#`` comments to the end of a line; P5 then has exactly one
whitespace byte and width x height samples of one byte (maxval < 256) or two
bytes, most significant first; P2 has the samples as decimal numbers. Anything
else is a MapError in one line.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import MapError
from .validate import check_image_size

MAGICS = (b"P2", b"P5")
MAX_MAXVAL = 65535


def read_pgm(path: Path) -> tuple[int, np.ndarray]:
    """(maxval, samples as a [row, col] uint16 array with row 0 at the top of the image)."""
    try:
        data = path.read_bytes()
    except IsADirectoryError:
        raise MapError(f"cannot read map image {path}: it is a directory, expected a PGM file") from None
    except OSError as err:
        raise MapError(f"cannot read map image {path}: {err.strerror}") from None
    magic = data[:2]
    if magic not in MAGICS:
        raise MapError(f"{path}: not a PGM image (magic {magic!r}; accepted are P2 and P5)")
    fields, pos = _header(data, path)
    width, height, maxval = fields
    if not 1 <= maxval <= MAX_MAXVAL:
        raise MapError(f"{path}: PGM maxval {maxval} is not accepted; it must be 1..{MAX_MAXVAL}")
    check_image_size(width, height, str(path))
    count = width * height
    if magic == b"P5":
        pos += 1  # the single whitespace byte after maxval
        size = 1 if maxval < 256 else 2
        body = data[pos:pos + count * size]
        if len(body) != count * size:
            raise MapError(f"{path}: PGM has {len(body) // size} pixels, header says {width} x {height} = {count}")
        samples = np.frombuffer(body, dtype=np.uint8 if size == 1 else ">u2").astype(np.uint16)
    else:
        tokens = data[pos:].split()
        if len(tokens) != count:
            raise MapError(f"{path}: PGM has {len(tokens)} pixels, header says {width} x {height} = {count}")
        bad = next((t for t in tokens if not t.isdigit()), None)
        if bad is not None:
            raise MapError(f"{path}: P2 pixel value {bad[:20]!r} is not a whole number 0..{maxval}")
        samples = np.array([int(t) for t in tokens], dtype=np.int64)
    if samples.size and int(samples.max()) > maxval:
        raise MapError(f"{path}: a pixel value {int(samples.max())} exceeds the PGM maxval {maxval}")
    return maxval, samples.astype(np.uint16).reshape(height, width)


def _header(data: bytes, path: Path) -> tuple[tuple[int, int, int], int]:
    """Width, height and maxval, and the position just after maxval."""
    values: list[int] = []
    pos = 2
    while len(values) < 3:
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            while pos < len(data) and data[pos:pos + 1] not in (b"\n", b"\r"):
                pos += 1
            continue
        start = pos
        while pos < len(data) and not data[pos:pos + 1].isspace() and data[pos:pos + 1] != b"#":
            pos += 1
        token = data[start:pos]
        if not token:
            raise MapError(f"{path}: truncated PGM header (expected 'P5 width height maxval')")
        if not token.isdigit():
            name = ("width", "height", "maxval")[len(values)]
            raise MapError(f"{path}: PGM {name} {token[:20]!r} is not a whole number")
        values.append(int(token))
    return (values[0], values[1], values[2]), pos
