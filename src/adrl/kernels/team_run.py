"""The compiled in-process run of a team (navigation is a team of one): the environment's step and the protocol's order
around the compiled learners of adrl/kernels/learners.py.

``run_team`` is ``run_episode`` (adrl/protocol/episode.py) over ``Environment`` and ``EnvProtocol``
written over arrays: each agent learns from the previous joint action and then acts (or finishes), in
agent order; the discoveries of the answers go to the environment's ledger in agent order and are relayed
with the next state; then the joint action is executed. ``TeamKernel`` is one run of it that goes on in
parts (checkpoints), as ``NavigationKernel`` is for navigation; the experiment runner uses it for
team runs with ``engine: compiled``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from numba.experimental import structref

from ..geometry import State
from ..maps import TileMap
from ..rng import RandomStream
from ..worlds.environment import METRIC_FIELDS, array_metric_rows
from ..worlds.greedy import FAILED, NOT_EVALUATED, REACHED
from ..worlds.slip import GREEDY_ROLLOUTS, NO_SLIP, Slip
from ..worlds.tasks import Task
from . import learners as cl
from .base import Struct, evaluation_summary, greedy_due, njit, write_metrics
from .choice import greedy_component
from .slip import NONE, noise_arrays, slipped
from .tables import FOUND, Learners, Member, arrays_of, learners_state, learners_struct, new_learners, restore_learners
from .world import new_world, world_struct


class Ledger(NamedTuple):
    """The environment's side of a compiled run: its action sets (ActionSets), the discoveries waiting to be
    relayed, the counters (new actions, steps, pending relays) that go on between parts, and its noise."""

    n: np.ndarray
    c: np.ndarray
    pend_s: np.ndarray
    pend_j: np.ndarray
    counters: np.ndarray
    noise: np.ndarray
    """(p, the slip model's code): adrl/kernels/slip.py."""
    noise_rng: np.ndarray
    """(2, 4) uint64: the slip streams of the learning steps and of the greedy rollouts."""


@structref.register
class LedgerType(Struct):
    pass


class LedgerStruct(structref.StructRefProxy):
    pass


structref.define_proxy(LedgerStruct, LedgerType, list(Ledger._fields))


@njit
def _ledger_struct(fields: Any) -> Any:
    return LedgerStruct(*fields)  # made in compiled code: cached (tables.learners_struct)


@njit
def ledger_arrays(ledger: Any) -> Any:
    return ledger.n, ledger.c, ledger.pend_s, ledger.pend_j, ledger.counters, ledger.noise, ledger.noise_rng


@njit
def ledger_add(ledger: Any, s: Any, joint: Any) -> Any:
    """ActionSets.add on the environment's ledger; returns how many sets grew."""
    grown = 0
    for j in range(joint.shape[0]):
        known = False
        for k in range(ledger.n[s, j]):
            if ledger.c[s, j, k, 0] == joint[j, 0] and ledger.c[s, j, k, 1] == joint[j, 1]:
                known = True
                break
        if not known:
            k = ledger.n[s, j]
            if k == ledger.c.shape[2]:
                wider = np.zeros((ledger.c.shape[0], ledger.c.shape[1], 2 * k, 2), np.int64)
                wider[:, :, :k] = ledger.c
                ledger.c = wider
            ledger.c[s, j, k, 0], ledger.c[s, j, k, 1] = joint[j, 0], joint[j, 1]
            ledger.n[s, j] = k + 1
            grown += 1
    return grown


@njit
def rollout(world: Any, ls: Any, start: Any, max_decisions: Any, visited: Any, trail: Any, noise: Any,
            rng: Any) -> Any:
    """The team's greedy rollout (adrl/worlds/greedy.py, Rollout): (length, REACHED or FAILED, corners in
    ``trail``). Nothing is relayed: each learner follows its own sets, as in the step protocol. Under
    ``noise`` each move may slip (drawing from ``rng``), and only the goal, a stuck move or the cap end it."""
    s, length, decisions = start, 0.0, 0
    trail[0] = s
    if s == world.goal:
        return length, REACHED, 1
    joint = np.zeros((world.num_agents, 2), np.int64)
    executed = np.zeros((world.num_agents, 2), np.int64)
    revisit_fails = int(noise[1]) == NONE
    visited[:] = False
    visited[s] = True
    while True:
        for i in range(world.num_agents):
            joint[i, 0], joint[i, 1] = greedy_component(world, ls, i, s)
        before = s
        intended, s, _, distance = slipped(world, noise, rng, s, joint, executed)  # the environment's move
        decisions += 1
        length += distance
        trail[decisions] = s
        if s == world.goal:
            return length, REACHED, decisions + 1
        if intended == before or (revisit_fails and visited[s]) or decisions >= max_decisions:
            return length, FAILED, decisions + 1
        visited[s] = True


@njit
def evaluate(world: Any, ls: Any, start: Any, max_decisions: Any, visited: Any, trail: Any, noise: Any, rng: Any,
             rollouts: Any) -> Any:
    """Evaluation.summary of ``rollouts`` rollouts (one without noise): (mean length of those that reached
    the goal, else of all; REACHED when any did; the fraction that did)."""
    n = rollouts if int(noise[1]) != NONE else 1
    sums = np.zeros(3)
    for _ in range(n):
        length, outcome, _ = rollout(world, ls, start, max_decisions, visited, trail, noise, rng)
        sums[0] += length
        if outcome == REACHED:
            sums[1] += length
            sums[2] += 1
    return evaluation_summary(sums, n)


@njit
def run_team(world: Any, ls: Any, ledger: Any, start: Any, max_decisions: Any, first_episode: Any, episodes: Any,
             total: Any, every: Any, rollouts: Any, out: Any) -> Any:
    """Episodes first_episode .. of a run of ``total``, with a greedy rollout after those greedy_due names;
    ``counters`` holds (new actions, steps, pending relays) between parts."""
    n_agents = world.num_agents
    visited = np.zeros(ls.made.shape[1], np.bool_)
    trail = np.empty(max_decisions + 1, np.int64)
    joint = np.zeros((n_agents, 2), np.int64)
    chosen = np.zeros((n_agents, 2), np.int64)
    executed = np.zeros((n_agents, 2), np.int64)
    noise, noise_rng = ledger.noise, ledger.noise_rng
    pend_s, pend_j, counters = ledger.pend_s, ledger.pend_j, ledger.counters
    relay_s = np.zeros(pend_s.shape[0], np.int64)
    relay_j = np.zeros(pend_j.shape, np.int64)
    new_total, total_steps, n_pend = counters[0], counters[1], counters[2]
    for episode in range(episodes):
        s = start
        decisions, complexity, path, ret, reward = 0, 0, 0.0, 0.0, 0.0
        terminal, truncated, has_prev = False, False, False
        n_relay = n_pend
        relay_s[:n_relay], relay_j[:n_relay] = pend_s[:n_relay], pend_j[:n_relay]
        n_pend = 0
        while True:
            ended = terminal or truncated
            for i in range(n_agents):
                ls.n_found[i] = 0
                if has_prev:
                    cl.learn(world, ls, i, joint)
                if ended:
                    cl.finish(world, ls, i, s, reward, terminal, relay_s, relay_j, n_relay)
                else:
                    k = cl.act(world, ls, i, s, reward, relay_s, relay_j, n_relay)
                    chosen[i] = ls.comps[i, s, i, k]
            for i in range(n_agents):
                for f in range(ls.n_found[i]):
                    new_total += ledger_add(ledger, ls.found_s[i, f], ls.found_j[i, f])
                    pend_s[n_pend], pend_j[n_pend] = ls.found_s[i, f], ls.found_j[i, f]
                    n_pend += 1
            if ended:
                break
            joint[...] = chosen
            has_prev = True
            decisions += 1
            for j in range(n_agents):
                complexity += ledger.n[s, j]
            _, s, reward, distance = slipped(world, noise, noise_rng[0], s, joint, executed)
            path += distance
            ret += reward
            total_steps += 1
            terminal = s == world.goal
            truncated = not terminal and decisions >= max_decisions
            n_relay = n_pend
            relay_s[:n_relay], relay_j[:n_relay] = pend_s[:n_relay], pend_j[:n_relay]
            n_pend = 0
        greedy_length, greedy_reached, greedy_success = 0.0, NOT_EVALUATED, float(NOT_EVALUATED)
        if greedy_due(first_episode + episode, total, every):
            greedy_length, greedy_reached, greedy_success = evaluate(world, ls, start, max_decisions, visited, trail,
                                                                     noise, noise_rng[1], rollouts)
        write_metrics(out, episode, first_episode + episode, path, decisions, complexity, new_total, ret,
                      total_steps, s != world.goal, greedy_length, greedy_reached, greedy_success)
    counters[0], counters[1], counters[2] = new_total, total_steps, n_pend
    return 0


class TeamKernel:
    """One compiled team run that goes on in parts; ``state()`` / ``restore()`` make a checkpoint."""

    def __init__(self, tile_map: TileMap, task: Task, members: Sequence[Member],
                 max_decisions: int, seeds: Sequence[np.random.SeedSequence], episodes: int = 0,
                 greedy_every: int = 0, slip: Slip = NO_SLIP, run_seed: np.random.SeedSequence | None = None,
                 greedy_rollouts: int = GREEDY_ROLLOUTS) -> None:
        """``episodes``: the run's length, and ``greedy_every`` its greedy schedule (adrl/worlds/greedy.py);
        ``slip`` (its model resolved) the noise, drawn from the environment's streams of ``run_seed``."""
        self.tile_map, self.task, self.max_decisions = tile_map, task, max_decisions
        self.total, self.greedy_every, self.greedy_rollouts = episodes, greedy_every, greedy_rollouts
        obst = np.array([[ch == "#" for ch in row] for row in tile_map.rows], dtype=np.bool_)
        self.world = new_world(task, tile_map.width, tile_map.height, obst)
        self.world_struct = world_struct(self.world)
        learners = new_learners(self.world, task, members,
                                [RandomStream(seed) for seed in seeds], max_decisions + 2)
        n_states, n_agents, room = learners.made.shape[1], task.num_agents, learners.comps.shape[3]
        ledger_c = np.zeros((n_states, n_agents, room, 2), np.int64)
        ledger_c[:, :, :len(self.world.a0)] = self.world.a0
        ledger = Ledger(np.full((n_states, n_agents), len(self.world.a0), np.int64), ledger_c,
                        np.zeros(FOUND * n_agents, np.int64), np.zeros((FOUND * n_agents, n_agents, 2), np.int64),
                        np.zeros(3, np.int64), *noise_arrays(slip, run_seed))
        self._set(learners, ledger, 0)

    def _set(self, learners: Learners, ledger: Ledger, episodes: int) -> None:
        self.learners_struct, self.ledger_struct = learners_struct(learners), _ledger_struct(tuple(ledger))
        self.episodes = episodes

    def advance(self, episodes: int) -> list[tuple[Any, ...]]:
        """The next ``episodes`` episodes' metric rows (METRIC_FIELDS order)."""
        out = np.zeros((episodes, len(METRIC_FIELDS)), np.float64)
        start = self.tile_map.start[0] * self.world.stride + self.tile_map.start[1]
        run_team(self.world_struct, self.learners_struct, self.ledger_struct, start, self.max_decisions,
                 self.episodes, episodes, self.total, self.greedy_every, self.greedy_rollouts, out)
        self.episodes += episodes
        return array_metric_rows(out)

    def greedy_path(self) -> list[State]:
        """The team's greedy rollout from the start now, without noise (the figures' path: where the learned
        policy means to go)."""
        stride = self.world.stride
        trail = np.empty(self.max_decisions + 1, np.int64)
        visited = np.zeros((self.tile_map.width + 1) * stride, np.bool_)
        noise, rngs = noise_arrays(NO_SLIP, None)
        _, _, n = rollout(self.world_struct, self.learners_struct, self.tile_map.start[0] * stride
                          + self.tile_map.start[1], self.max_decisions, visited, trail, noise, rngs[1])
        return [(int(s) // stride, int(s) % stride) for s in trail[:n]]

    def state(self) -> dict[str, Any]:
        learners = Learners(*arrays_of(self.learners_struct))
        ledger = Ledger(*ledger_arrays(self.ledger_struct))
        return {"learners": learners_state(learners), "ledger": {k: v.copy() for k, v in ledger._asdict().items()},
                "episodes": self.episodes}

    def restore(self, state: dict[str, Any]) -> None:
        self._set(restore_learners(state["learners"]), Ledger(**{k: v.copy() for k, v in state["ledger"].items()}),
                  int(state["episodes"]))
