"""A compiled (numba) kernel for single-agent Sarsa / All-actions / Sarsa-AD runs, with or without slips.

It is the same algorithm as ``JointActionLearner`` with one agent driven by
``run_episode`` (the readable reference), specialised to arrays: per state an
action list of displacements with their Q values, the segment test on
integers, and the agent's random stream consumed in the same order. Tests run
both on the same seeds and compare every episode's metrics exactly; the
experiment runner uses this kernel for navigation runs (``engine: compiled``) whose
learners take the noise options at their defaults (the windows of the states reached, today's
potential test); the others go to the team kernel (adrl/kernels/team_run.py), a team of one.
Its slips are the team kernel's (``slip_end`` of adrl/kernels/slip.py, drawn from the environment's
streams in the same order), and so are its greedy evaluations under noise.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..geometry import State
from ..maps import ATOMIC_MOVES, TileMap
from ..rng import BLOCK
from ..worlds.environment import METRIC_FIELDS, array_metric_rows
from ..worlds.greedy import FAILED, NOT_EVALUATED, REACHED
from ..worlds.slip import GREEDY_ROLLOUTS, NO_SLIP, Slip
from ..worlds.tasks import Task
from .base import evaluation_summary, greedy_due, index, inline, njit as _njit, uniform, write_metrics
from .discovery import potential_test, window_value
from .geometry import COMPILED, cost as segment_cost, new_cost_cache, phi
from .slip import NONE, noise_arrays, slip_end
from .tables import Member
from .world import duration, new_world, world_struct

CAPACITY = 512
"""Most actions one state may hold; a run that needs more stops with an error."""

DENSE = 1024
"""Maps of at most this many corners (the paper's, four-rooms) keep c(s, s') in a dense table of corner pairs, 8 MB
at most, read in one load where the typed Dict of the cost cache hashes (twice, to find and to read) and a short
segment is tested tile by tile: Sarsa on G1 1.6x as fast (docs/performance.md, "In-process speed"). Larger maps use
the cost cache, whose memory grows with the pairs asked, not with the map's area."""

KEPT = ("n_act", "seen", "block", "pos", "counters", "noise_rng")
"""The arrays a checkpoint keeps whole (``NavigationKernel.state``); ``noise_rng``: the slip streams."""


@_njit
def run(obst: Any, width: Any, height: Any, start: Any, goal: Any, atomic: Any, alpha: Any, gamma: Any,
        epsilon: Any, mode: Any, delta: Any, q_backup: Any, final_window: Any, max_decisions: Any,
        first_episode: Any, episodes: Any, counters: Any, gen: Any, block: Any, pos: Any, n_act: Any, disp: Any,
        q: Any, seen: Any, cache: Any, table: Any, total: Any, every: Any, world: Any, noise: Any, noise_rng: Any,
        rollouts: Any, out: Any) -> Any:
    """Episodes first_episode .. first_episode + episodes - 1 of a run of ``total``, with a greedy evaluation
    after those greedy_due names; the run's counters (new actions, steps) come in and go out through
    ``counters``, so a run can go on in parts (checkpoints) with the same numbers. ``noise`` and
    ``noise_rng``: the slip and its two streams (adrl/kernels/slip.py), ``world`` the map for a drift's
    options."""
    stride = height + 1
    slipping = int(noise[1]) != NONE
    visited = np.zeros(n_act.shape[0], np.bool_)
    trail = np.empty(max_decisions + 1, np.int64)
    gx, gy = goal // stride, goal % stride
    new_total = counters[0]
    total_steps = counters[1]
    states = np.empty(max_decisions + 2, np.int64)
    acts = np.empty(max_decisions + 2, np.int64)
    rewards = np.empty(max_decisions + 2, np.float64)
    for episode in range(episodes):
        s = start
        n_states = 0
        path = 0.0
        decisions = 0
        complexity = 0
        ret = 0.0
        truncated = False
        last_reward = 0.0
        while True:
            # --- the agent observes s (first visit: A0 and Q0) ---
            first_visit(obst, width, height, cache, table, stride, s, goal, gx, gy, atomic, gamma, q_backup, n_act, disp,
                        q, seen)
            states[n_states] = s
            if n_states > 0:
                rewards[n_states - 1] = last_reward
            n_states += 1
            ended = s == goal or truncated
            if ended:
                if s == goal and n_states >= 2:
                    ps, pa = states[n_states - 2], acts[n_states - 2]
                    q[ps, pa] += alpha * (rewards[n_states - 2] - q[ps, pa])
                    new_total += window(obst, width, height, cache, table, stride, states, acts, rewards, n_states - 2,
                                        n_states - 2, mode, delta, gamma, gx, gy, n_act, disp, q, goal,
                                        q_backup, atomic)
                    if final_window:
                        new_total += window(obst, width, height, cache, table, stride, states, acts, rewards,
                                            n_states - 1, n_states - 2, mode, delta, gamma, gx, gy, n_act, disp,
                                            q, goal, q_backup, atomic)
                break
            # --- act: epsilon-greedy, random ties ---
            n = n_act[s]
            if uniform(gen, block, pos) < epsilon:
                a = index(gen, block, pos, n)
            else:
                best = q[s, 0]
                for k in range(1, n):
                    if q[s, k] > best:
                        best = q[s, k]
                ties = 0
                for k in range(n):
                    if q[s, k] == best:
                        ties += 1
                pick = 0 if ties == 1 else index(gen, block, pos, ties)
                a = -1
                for k in range(n):
                    if q[s, k] == best:
                        if pick == 0:
                            a = k
                            break
                        pick -= 1
            acts[n_states - 1] = a
            decisions += 1
            complexity += n_act[s]
            # --- learn: back up the previous step with Q(s, a), then the window test ---
            if n_states >= 2:
                ps, pa = states[n_states - 2], acts[n_states - 2]
                ddx, ddy = disp[ps, pa, 0], disp[ps, pa, 1]
                if slipping and s != ps:  # the duration taken (tasks.taken_duration); the same without slips
                    ddx, ddy = s // stride - ps // stride, s % stride - ps % stride
                target = rewards[n_states - 2] + gamma ** math.sqrt(ddx * ddx + ddy * ddy) * q[s, a]
                q[ps, pa] += alpha * (target - q[ps, pa])
                if mode != 0:  # a call of many arrays each decision, for nothing without discovery
                    new_total += window(obst, width, height, cache, table, stride, states, acts, rewards, n_states - 2,
                                        n_states - 1, mode, delta, gamma, gx, gy, n_act, disp, q, goal, q_backup,
                                        atomic)
            # --- the environment steps ---
            _, s, distance = step(obst, width, height, cache, table, stride, world, noise, noise_rng[0], s, disp[s, a, 0],
                                  disp[s, a, 1])
            path += distance
            reward = 1.0 if distance > 0.0 and s == goal else 0.0
            ret += reward
            last_reward = reward
            total_steps += 1
            truncated = s != goal and decisions >= max_decisions
        greedy_length, greedy_reached, greedy_success = 0.0, NOT_EVALUATED, float(NOT_EVALUATED)
        if greedy_due(first_episode + episode, total, every):
            greedy_length, greedy_reached, greedy_success = evaluate(
                obst, width, height, cache, table, stride, start, goal, gx, gy, atomic, gamma, q_backup, max_decisions,
                n_act, disp, q, seen, visited, trail, world, noise, noise_rng[1], rollouts)
        write_metrics(out, episode, first_episode + episode, path, decisions, complexity, new_total, ret,
                      total_steps, s != goal, greedy_length, greedy_reached, greedy_success)
    counters[0] = new_total
    counters[1] = total_steps
    return 0


@inline
def first_visit(obst: Any, width: Any, height: Any, cache: Any, table: Any, stride: Any, s: Any, goal: Any, gx: Any, gy: Any,
                atomic: Any, gamma: Any, q_backup: Any, n_act: Any, disp: Any, q: Any, seen: Any) -> Any:
    """A0 and Q0 at a state on its first sight (JointActionLearner._ensure with one agent)."""
    if seen[s] or s == goal:
        return
    seen[s] = True
    n_act[s] = atomic.shape[0]
    sx, sy = s // stride, s % stride
    for k in range(atomic.shape[0]):
        disp[s, k, 0], disp[s, k, 1] = atomic[k, 0], atomic[k, 1]
        if q_backup:
            outcome, _ = move(obst, width, height, cache, table, stride, s, atomic[k, 0], atomic[k, 1])
            if outcome == goal:
                q[s, k] = 1.0
            else:
                q[s, k] = gamma ** math.sqrt(atomic[k, 0] ** 2 + atomic[k, 1] ** 2) * phi(
                    outcome // stride, outcome % stride, gx, gy)
        else:
            q[s, k] = phi(sx, sy, gx, gy)


@inline
def move(obst: Any, width: Any, height: Any, cache: Any, table: Any, stride: Any, s: Any, dx: Any, dy: Any) -> Any:
    """Environment.transition: the corner a displacement leads to from s, and the distance moved."""
    sx, sy = s // stride, s % stride
    t = (sx + dx) * stride + (sy + dy)
    if (dx != 0 or dy != 0) and 0 <= sx + dx <= width and 0 <= sy + dy <= height and \
            pair_cost(obst, width, height, cache, table, s, t, stride) < math.inf:
        return t, math.sqrt(dx * dx + dy * dy)
    return s, 0.0


@inline
def pair_cost(obst: Any, width: Any, height: Any, cache: Any, table: Any, a: Any, b: Any, stride: Any) -> Any:
    """c(a, b) from the dense ``table`` of a small map (NaN: not asked yet), else from the cost cache."""
    if table.shape[0] == 0:
        return segment_cost(obst, width, height, cache, a, b, stride, COMPILED)
    value = table[a, b]
    if value != value:
        value = segment_cost(obst, width, height, cache, a, b, stride, COMPILED)
        table[a, b] = value
        table[b, a] = value
    return value


@inline
def step(obst: Any, width: Any, height: Any, cache: Any, table: Any, stride: Any, world: Any, noise: Any, rng: Any, s: Any,
         dx: Any, dy: Any) -> Any:
    """The environment's step of a decision (``slipped`` of adrl/kernels/slip.py for a team of one): (intended
    end, reached corner, distance moved); the reward is 1 exactly when a move reached the goal."""
    intended, distance = move(obst, width, height, cache, table, stride, s, dx, dy)
    if int(noise[1]) == NONE or intended == s:
        return intended, intended, distance
    reached = slip_end(world, noise[0], int(noise[1]), rng, s, intended)
    if reached == intended:
        return intended, intended, distance
    if reached == s:
        return intended, s, 0.0
    return intended, reached, duration(reached // stride - s // stride, reached % stride - s % stride)


@_njit
def evaluate(obst: Any, width: Any, height: Any, cache: Any, table: Any, stride: Any, start: Any, goal: Any, gx: Any, gy: Any,
             atomic: Any, gamma: Any, q_backup: Any, max_decisions: Any, n_act: Any, disp: Any, q: Any, seen: Any,
             visited: Any, trail: Any, world: Any, noise: Any, rng: Any, rollouts: Any) -> Any:
    """The team kernel's ``evaluate`` (adrl/kernels/team_run.py): ``rollouts`` greedy rollouts under noise,
    one without; (mean length, REACHED or FAILED, the fraction that reached the goal)."""
    n = rollouts if int(noise[1]) != NONE else 1
    sums = np.zeros(3)
    for _ in range(n):
        length, outcome, _ = rollout(obst, width, height, cache, table, stride, start, goal, gx, gy, atomic, gamma, q_backup,
                                     max_decisions, n_act, disp, q, seen, visited, trail, world, noise, rng)
        sums[0] += length
        if outcome == REACHED:
            sums[1] += length
            sums[2] += 1
    return evaluation_summary(sums, n)


@_njit
def rollout(obst: Any, width: Any, height: Any, cache: Any, table: Any, stride: Any, start: Any, goal: Any, gx: Any, gy: Any,
            atomic: Any, gamma: Any, q_backup: Any, max_decisions: Any, n_act: Any, disp: Any, q: Any, seen: Any,
            visited: Any, trail: Any, world: Any, noise: Any, rng: Any) -> Any:
    """The greedy rollout (adrl/worlds/greedy.py, Rollout): (length, REACHED or FAILED, corners in ``trail``).
    Under ``noise`` each move may slip (drawing from ``rng``), and only the goal, a stuck move or the cap end it."""
    s, length, decisions = start, 0.0, 0
    trail[0] = s
    if s == goal:
        return length, REACHED, 1
    revisit_fails = int(noise[1]) == NONE
    visited[:] = False
    visited[s] = True
    while True:
        first_visit(obst, width, height, cache, table, stride, s, goal, gx, gy, atomic, gamma, q_backup, n_act, disp, q,
                    seen)
        a = 0
        for k in range(1, n_act[s]):
            if q[s, k] > q[s, a]:
                a = k
        before = s
        intended, s, distance = step(obst, width, height, cache, table, stride, world, noise, rng, s, disp[s, a, 0],
                                     disp[s, a, 1])
        decisions += 1
        length += distance
        trail[decisions] = s
        if s == goal:
            return length, REACHED, decisions + 1
        if intended == before or (revisit_fails and visited[s]) or decisions >= max_decisions:
            return length, FAILED, decisions + 1
        visited[s] = True


@_njit
def window(obst: Any, width: Any, height: Any, cache: Any, table: Any, stride: Any, states: Any, acts: Any, rewards: Any,
           end: Any, q3_index: Any, mode: Any, delta: Any, gamma: Any, gx: Any, gy: Any, n_act: Any, disp: Any,
           q: Any, goal: Any, q_backup: Any, atomic: Any) -> Any:
    # Algorithm 1 lines 16-18 on (s1, s2, s3) = states[end-2 .. end]; Q(s3, a3) = q[s3, acts[end]]
    # when end <= q3_index (a3 was chosen), else 0 (s3 is the goal)
    if mode == 0 or end < 2:
        return 0
    s1, s2, s3 = states[end - 2], states[end - 1], states[end]
    if s3 == s1:
        return 0
    c13 = pair_cost(obst, width, height, cache, table, s1, s3, stride)
    if c13 == math.inf:
        return 0
    dx, dy = s3 // stride - s1 // stride, s3 % stride - s1 % stride
    for k in range(n_act[s1]):
        if disp[s1, k, 0] == dx and disp[s1, k, 1] == dy:
            return 0
    if mode == 2 and not potential_test(
            gamma, delta, c13, phi(s3 // stride, s3 % stride, gx, gy),
            pair_cost(obst, width, height, cache, table, s1, s2, stride), phi(s2 // stride, s2 % stride, gx, gy)):
        return 0
    q3 = 0.0 if (s3 == goal or end > q3_index) else q[s3, acts[end]]
    k = n_act[s1]
    if k == disp.shape[1]:
        raise ValueError("a state ran out of action capacity")
    disp[s1, k, 0], disp[s1, k, 1] = dx, dy
    q[s1, k] = window_value(rewards[end - 2], rewards[end - 1], gamma, c13, q3)
    n_act[s1] = k + 1
    return 1


class NavigationKernel:
    """One compiled navigation run that goes on in parts: its whole state is these arrays and the
    generator, so ``state()`` / ``restore()`` make a checkpoint (adrl/experiments/checkpoints.py)."""

    def __init__(self, tile_map: TileMap, member: Member, max_decisions: int,
                 seed: np.random.SeedSequence, episodes: int = 0, greedy_every: int = 0, slip: Slip = NO_SLIP,
                 run_seed: np.random.SeedSequence | None = None, greedy_rollouts: int = GREEDY_ROLLOUTS) -> None:
        """``episodes``: the run's length, and ``greedy_every`` its greedy schedule (adrl/worlds/greedy.py);
        ``slip`` (its model resolved) the noise, drawn from the environment's streams of ``run_seed``, as the
        team kernel's are."""
        self.tile_map, self.member, self.max_decisions = tile_map, member, max_decisions
        self.total, self.greedy_every, self.greedy_rollouts = episodes, greedy_every, greedy_rollouts
        width, height = tile_map.width, tile_map.height
        self.stride = height + 1
        self.obst = np.array([[ch == "#" for ch in row] for row in tile_map.rows], dtype=np.bool_)
        self.noise, self.noise_rng = noise_arrays(slip, run_seed)
        # a drift's options are read from the world's c(s, s'); without a slip a one-tile world of the same
        # type stands in (the whole map's table of short moves is ~650 B a corner)
        world_map = (tile_map.goal, width, height, self.obst) if slip.on else ((0, 0), 1, 1, np.zeros((1, 1), np.bool_))
        goal, w, h, grid = world_map
        self.world = world_struct(new_world(Task("navigation", goal, 1), w, h, grid))
        n_states = (width + 1) * self.stride
        self.n_act = np.zeros(n_states, np.int64)
        self.disp = np.zeros((n_states, CAPACITY, 2), np.int64)
        self.q = np.zeros((n_states, CAPACITY), np.float64)
        self.seen = np.zeros(n_states, np.bool_)
        self.cache = new_cost_cache()
        self.table = np.full((n_states, n_states) if n_states <= DENSE else (0, 0), np.nan)
        """c(s, s') by corner pair on a small map (DENSE), NaN until asked; (0, 0) on a larger one."""
        self.gen = np.random.Generator(np.random.PCG64(seed))
        self.block = np.empty(BLOCK, np.float64)
        self.pos = np.array([BLOCK], np.int64)
        self.counters = np.zeros(2, np.int64)
        self.episodes = 0

    def advance(self, episodes: int) -> list[tuple[Any, ...]]:
        """The next ``episodes`` episodes' metric rows (METRIC_FIELDS order)."""
        tile_map, m = self.tile_map, self.member
        out = np.zeros((episodes, len(METRIC_FIELDS)), np.float64)
        start = tile_map.start[0] * self.stride + tile_map.start[1]
        goal = tile_map.goal[0] * self.stride + tile_map.goal[1]
        run(self.obst, tile_map.width, tile_map.height, start, goal, np.array(ATOMIC_MOVES, np.int64), m.alpha,
            m.gamma, m.epsilon, m.discovery, m.delta, m.q_backup, m.test_final_window, self.max_decisions,
            self.episodes, episodes, self.counters, self.gen, self.block, self.pos, self.n_act, self.disp, self.q,
            self.seen, self.cache, self.table, self.total, self.greedy_every, self.world, self.noise, self.noise_rng,
            self.greedy_rollouts, out)
        self.episodes += episodes
        return array_metric_rows(out)

    def greedy_path(self) -> list[State]:
        """The greedy rollout from the start now, without noise (the figures' path: where the learned policy means
        to go; the same as after the last episode)."""
        tile_map, stride = self.tile_map, self.stride
        goal = tile_map.goal[0] * stride + tile_map.goal[1]
        trail = np.empty(self.max_decisions + 1, np.int64)
        noise, rngs = noise_arrays(NO_SLIP, None)
        _, _, n = rollout(self.obst, tile_map.width, tile_map.height, self.cache, self.table, stride,
                          tile_map.start[0] * stride + tile_map.start[1], goal, tile_map.goal[0], tile_map.goal[1],
                          np.array(ATOMIC_MOVES, np.int64), self.member.gamma, self.member.q_backup,
                          self.max_decisions, self.n_act, self.disp, self.q, self.seen,
                          np.zeros(self.n_act.shape[0], np.bool_), trail, self.world, noise, rngs[1])
        return [(int(s) // stride, int(s) % stride) for s in trail[:n]]

    def state(self) -> dict[str, Any]:
        """Everything the next episodes depend on. Not the cost cache nor the table: they memoise a pure function,
        so empty ones give the same numbers; and the action tables only as far as any state uses them."""
        used = max(1, int(self.n_act.max()))
        arrays = {name: getattr(self, name).copy() for name in KEPT}
        return {**arrays, "disp": self.disp[:, :used].copy(), "q": self.q[:, :used].copy(),
                "generator": self.gen.bit_generator.state, "episodes": self.episodes}

    def restore(self, state: dict[str, Any]) -> None:
        for name in KEPT:
            getattr(self, name)[...] = state[name]
        used = state["q"].shape[1]
        self.disp[:, :used], self.q[:, :used] = state["disp"], state["q"]
        self.gen.bit_generator.state = state["generator"]
        self.episodes = int(state["episodes"])
