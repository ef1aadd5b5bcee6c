"""Map images as map_server reads them: PGM with adrl's own reader (exact errors), PNG and BMP through Pillow.

Every image becomes (maxval, shade samples, alpha-is-opaque mask): a multi-channel
image's shade is the mean of its colour channels, as in map_server, and its alpha
channel (if any) marks transparent pixels, which map_server's scale mode reads as
unknown.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..errors import MapError
from .pgm import read_pgm
from .validate import check_image_size

PILLOW_SUFFIXES = (".png", ".bmp")
SUFFIXES = (".pgm", *PILLOW_SUFFIXES)


def read_image(path: Path) -> tuple[int, np.ndarray, np.ndarray]:
    """(maxval, samples [row, col] top row first, opaque [row, col]) of a PGM, PNG or BMP map image."""
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise MapError(f"{path}: map images are {', '.join(SUFFIXES)}; got {suffix or 'no suffix'!r}")
    if suffix == ".pgm":
        maxval, samples = read_pgm(path)
        return maxval, samples, np.ones(samples.shape, dtype=np.bool_)
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as image:
            check_image_size(image.width, image.height, str(path))
            return _samples(image)
    except FileNotFoundError:
        raise MapError(f"cannot read map image {path}: No such file or directory") from None
    except IsADirectoryError:
        raise MapError(f"cannot read map image {path}: it is a directory, expected an image file") from None
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as err:
        raise MapError(f"{path}: not a readable {suffix[1:].upper()} image ({' '.join(str(err).split())})") from None


def _samples(image: Any) -> tuple[int, np.ndarray, np.ndarray]:
    if image.mode.startswith("I"):  # 16-bit grey
        data = np.clip(np.asarray(image, dtype=np.int64), 0, 65535).astype(np.uint16)
        return 65535, data, np.ones(data.shape, dtype=np.bool_)
    if image.mode == "L":
        data = np.asarray(image, dtype=np.uint16)
        return 255, data, np.ones(data.shape, dtype=np.bool_)
    rgba = np.asarray(image.convert("RGBA"), dtype=np.float64)  # colour, palette, bilevel, with or without alpha
    return 255, np.rint(rgba[..., :3].mean(axis=2)).astype(np.uint16), rgba[..., 3] == 255
