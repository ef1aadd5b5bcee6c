"""Tile-coded features of a state and an action, hashed into one weight vector (tiles3's way, Sutton & Barto
section 9.5.4), for the linear Sarsa of the continuous tasks (docs/design.md, "Function approximation that
takes new actions").

A state (x, y) falls in one tile of each of T tilings of square tiles ``tile_width`` wide, tiling t offset by
t/T of a tile along (1, 3) (the asymmetric offsets that tile coding recommends). What joins the state's tile
depends on the design (``learner.approximator``):

- ``per-action``: the action's own id: every action has weights of its own, and a new one starts at the
  potential Phi (nothing learned), its weights at the discovering state set to the window's value, as the
  tabular learners start it.
- ``displacement``: the action's displacement (dx, dy) in polar tiles, A angle sectors and magnitude bands one
  step length wide, offset per tiling like the state's: a new action starts from what actions of a similar
  direction and length learned near here.

Q(s, a) = Phi(s) + sum over tilings of w[feature]: the potential is the start every design shares (with all
weights zero, Q = Phi, the tabular learners' Q0).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..kernels.base import inline
from ..learners.config import APPROXIMATORS

PER_ACTION, DISPLACEMENT = APPROXIMATORS.index("per-action"), APPROXIMATORS.index("displacement")
"""The designs' codes in compiled code."""
TILINGS = 8
TILE_WIDTH = 1.0
"""A state tile's width, in step lengths."""
ANGLE_SECTORS = 16
WEIGHT_BITS = 21
"""2^21 weights per learner (16 MB): hashed features collide rarely at these maps' sizes."""

_M1, _M2 = np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB)
_K = (np.uint64(0x9E3779B97F4A7C15), np.uint64(0xC2B2AE3D27D4EB4F), np.uint64(0x165667B19E3779F9),
      np.uint64(0x27D4EB2F165667C5))


@inline
def mix(h: Any) -> Any:
    """splitmix64's finaliser: every bit of the key moves every bit of the index."""
    h = (h ^ (h >> np.uint64(30))) * _M1
    h = (h ^ (h >> np.uint64(27))) * _M2
    return h ^ (h >> np.uint64(31))


@inline
def feature(t: Any, tx: Any, ty: Any, key: Any, mask: Any) -> Any:
    """The weight index of (tiling t, state tile (tx, ty), action key)."""
    h = np.uint64(t) * _K[0] + np.uint64(tx & 0xFFFFFFFF) * _K[1] + np.uint64(ty & 0xFFFFFFFF) * _K[2] \
        + np.uint64(key) * _K[3]
    return np.int64(mix(h) & mask)


@inline
def state_tile(t: Any, tilings: Any, width: Any, x: Any, y: Any) -> Any:
    """(tx, ty) of point (x, y) in tiling t (metres from the map's origin)."""
    ox = width * ((t * 1) % tilings) / tilings
    oy = width * ((t * 3) % tilings) / tilings
    return np.int64(math.floor((x + ox) / width)), np.int64(math.floor((y + oy) / width))


@inline
def displacement_key(t: Any, tilings: Any, sectors: Any, step: Any, dx: Any, dy: Any) -> Any:
    """The displacement's polar tile in tiling t, as one action key (sector, band)."""
    angle = math.atan2(dy, dx)
    if angle < 0.0:
        angle += 2.0 * math.pi
    sector = np.int64(math.floor(angle / (2.0 * math.pi) * sectors + t / tilings)) % sectors
    band = np.int64(math.floor(math.sqrt(dx * dx + dy * dy) / step + t / tilings))
    return sector * 65536 + band
