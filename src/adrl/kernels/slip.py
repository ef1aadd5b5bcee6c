"""Noisy actions in compiled code: the twin of adrl/worlds/slip.py's ``slipped``, drawing what the
environment's RandomStream would draw, in the same order (tests hold the two equal byte for byte).

A stream is a PCG64 state in four uint64 (base.pcg64_double gives the doubles numpy's Generator would);
the team kernel keeps the environment's two, of its learning steps and of its greedy rollouts, in its
ledger (adrl/kernels/team_run.py).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..rng import RandomStream, env_seeds
from ..worlds.slip import Slip
from .base import inline, pcg64_double, pcg64_state
from .world import c, duration, transition

NONE, DRIFT, STALL, PUSH = range(4)
MODELS = {"drift": DRIFT, "stall": STALL, "push": PUSH}
"""Each slip model's code in compiled code (NONE: no slip)."""


def noise_arrays(slip: Slip, seed: np.random.SeedSequence | None) -> tuple[np.ndarray, np.ndarray]:
    """(p and the model's code, as float64[2]; the two streams' PCG64 states, (2, 4) uint64) of a run."""
    code = MODELS[slip.model] if slip.on else NONE
    rngs = np.zeros((2, 4), np.uint64)
    if slip.on:
        if seed is None:
            raise ValueError("a compiled run with a slip needs the run's seed for its slip streams")
        rngs[:] = [pcg64_state(RandomStream(s).generator) for s in env_seeds(seed)]
    return np.array([slip.p, code], np.float64), rngs


@inline
def draw_index(rng: Any, n: Any) -> Any:
    """RandomStream.index."""
    return min(int(pcg64_double(rng) * n), n - 1)


@inline
def gcd(a: Any, b: Any) -> Any:
    a, b = abs(a), abs(b)
    while b:
        a, b = b, a % b
    return a


@inline
def slipped(world: Any, noise: Any, rng: Any, s: Any, joint: Any, executed: Any) -> Any:
    """(intended end, reached corner, reward, distance) of ``joint`` at ``s`` (``executed``: room for the
    pushes that happened). Inlined: called instead, the noise study ran 15% longer (341 s against 298 s)."""
    intended, reward, distance = transition(world, s, joint)
    p, model = noise[0], int(noise[1])
    if model == NONE:
        return intended, intended, reward, distance
    if model == PUSH:
        for j in range(joint.shape[0]):
            executed[j, 0], executed[j, 1] = joint[j, 0], joint[j, 1]
            if (joint[j, 0] != 0 or joint[j, 1] != 0) and not pcg64_double(rng) >= p:
                executed[j, 0], executed[j, 1] = 0, 0
        reached, reward, distance = transition(world, s, executed)
        return intended, reached, reward, distance
    reached = slip_end(world, p, model, rng, s, intended)
    if reached == intended:
        return intended, intended, reward, distance
    stride = world.stride
    mx, my = reached // stride - s // stride, reached % stride - s % stride
    moved = 0.0 if mx == 0 and my == 0 else duration(mx, my)
    return intended, reached, 1.0 if reached == world.goal else 0.0, moved


@inline
def slip_end(world: Any, p: Any, model: Any, rng: Any, s: Any, intended: Any) -> Any:
    """Where a navigating decision from ``s`` aimed at ``intended`` ends under DRIFT or STALL (drawing from
    ``rng``); a blocked decision (``intended == s``) never slips and draws nothing. Both navigation kernels
    step with it: the team kernel through ``slipped``, navigation's own directly (adrl/kernels/navigation_run.py)."""
    if intended == s:
        return intended
    stride = world.stride
    reached = intended
    if model == DRIFT:
        if not pcg64_double(rng) >= p:
            ix, iy = intended // stride, intended % stride
            options = 0
            for k in range(world.a0.shape[0]):
                if _reachable(world, s, ix + world.a0[k, 0], iy + world.a0[k, 1]):
                    options += 1
            if options > 0:
                pick = draw_index(rng, options)
                for k in range(world.a0.shape[0]):
                    if _reachable(world, s, ix + world.a0[k, 0], iy + world.a0[k, 1]):
                        if pick == 0:
                            reached = (ix + world.a0[k, 0]) * stride + iy + world.a0[k, 1]
                            break
                        pick -= 1
    else:
        dx, dy = intended // stride - s // stride, intended % stride - s % stride
        units, corners = max(abs(dx), abs(dy)), gcd(dx, dy)
        for i in range(units):
            if pcg64_double(rng) < p:
                j = i * corners // units
                reached = s + j * (dx // corners) * stride + j * (dy // corners)
                break
    return reached


@inline
def _reachable(world: Any, s: Any, x: Any, y: Any) -> Any:
    """A drift's option: a corner of the map other than s, reachable from s in a straight line."""
    if not (0 <= x <= world.width and 0 <= y <= world.height):
        return False
    t = x * world.stride + y
    return t != s and c(world, s, t) < np.inf
