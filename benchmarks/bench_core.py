#!/usr/bin/env python3
"""Core speed: decisions per second per variant, reference and compiled side by side, and the wall time
of the paper reproductions.

Usage: .venv/bin/python benchmarks/bench_core.py [--episodes N] [--full] [--slips-only] [--continuous-only]
       [--bare-only] [--repeats N]

Navigation runs on its own kernel and, beside it, as a team of one on the team kernel (issue 31: the
team kernel would replace it if within 10%). Then each variant with slips on (p = 0.2, each model) beside slips
off, on the kernel the experiment runner picks for each, alternating rounds (issue 37: at most 30% slower).

The continuous kernel (adrl/continuous/) beside the tile kernel on G1: fixed headings and Sarsa-AD with each
approximator design (issue 35: at least 200,000 decisions/s).

The limit (issue 36, --bare-only; in the full run too): a bare numba Sarsa loop on G1 and a bare two-agent JAL
loop on box9 (benchmarks/bare_loops.py), beside the kernels, alternating, each kernel's ratio to its loop: plain
Sarsa within 3x, Sarsa-AD within 5x, the team kernel's JAL within 5x.

Reference (issue 3): MushroomRL 1.10 tabular SARSA takes about 26 us per step on a
21 x 21 GridWorld here; the target is 20x its steps per second (about 770,000/s).
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from adrl.experiments.config import WorldSection, box_pushing_n, paper_box_pushing, paper_navigation
from adrl.experiments.jobs import Job
from adrl.experiments.runner import build_run, compiled_kernel, run_experiment
from adrl.kernels.navigation_run import NavigationKernel
from adrl.kernels.team_run import TeamKernel
from adrl.learners.compiled import member
from adrl.maps import resolve_map
from adrl.protocol.episode import run_episode
from adrl.worlds.tasks import Task

MUSHROOM_US_PER_STEP = 26.0


def decisions_per_second(config, map_spec: str, variant: str, episodes: int) -> tuple[float, int]:
    """The readable reference learner, driven by the in-process step loop."""
    env, agents = build_run(config, map_spec, variant, 0)
    started = time.perf_counter()
    decisions = sum(run_episode(env, agents).decisions for _ in range(episodes))
    return decisions / (time.perf_counter() - started), decisions


def navigation_kernel(config, map_spec: str, variant: str, seed: int) -> NavigationKernel:
    """Navigation's own compiled kernel."""
    return NavigationKernel(resolve_map(map_spec), member(0, variant, config.learner), config.max_decisions,
                            np.random.SeedSequence(seed))


def navigation_on_team_kernel(config, map_spec: str, variant: str, seed: int) -> TeamKernel:
    """Navigation as a team of one on the team kernel (the same numbers: tests/core/test_team_kernel.py)."""
    tile_map = resolve_map(map_spec)
    task = Task("navigation", tile_map.goal, 1, extent=(tile_map.width, tile_map.height))
    return TeamKernel(tile_map, task, [member(0, variant, config.learner)], config.max_decisions,
                      [np.random.SeedSequence(seed)])


def compiled_decisions_per_second(make, config, map_spec: str, variant: str, episodes: int) -> tuple[float, int]:
    """A compiled kernel made by ``make`` (loaded or compiled before timing)."""
    make(config, map_spec, variant, 0).advance(2)
    kernel = make(config, map_spec, variant, 1)
    started = time.perf_counter()
    rows = kernel.advance(episodes)
    decisions = sum(r[2] for r in rows)
    return decisions / (time.perf_counter() - started), decisions


def team_decisions_per_second(config, variant: str, episodes: int) -> tuple[float, int]:
    """The compiled team kernel (loaded or compiled before timing), same seeds as the reference's run 0."""
    kernel = compiled_kernel(config, Job("box9", variant, 0))
    kernel.advance(1)
    started = time.perf_counter()
    rows = kernel.advance(episodes)
    decisions = sum(r[2] for r in rows)
    return decisions / (time.perf_counter() - started), decisions


def runner_decisions_per_second(config, map_spec: str, variant: str, episodes: int) -> float:
    """The kernel the experiment runner picks for ``config`` (loaded or compiled before timing), without
    greedy rollouts: the learning steps alone."""
    config = dataclasses.replace(config, greedy_every=0, episodes=episodes + 1)
    kernel = compiled_kernel(config, Job(map_spec, variant, 0))
    kernel.advance(1)
    started = time.perf_counter()
    rows = kernel.advance(episodes)
    return sum(r[2] for r in rows) / (time.perf_counter() - started)


def slips(episodes: int, repeats: int) -> None:
    """Decisions per second with slips on beside slips off, the same seeds, on the kernel the runner picks for each
    (navigation's own, the team kernel for box pushing): ``repeats`` alternating rounds, the median of the
    per-round ratios."""
    worlds = {"navigation": [("drift", WorldSection(slip=0.2, slip_model="drift")), ("stall", WorldSection(slip=0.2, slip_model="stall"))],
              "box-pushing": [("push", WorldSection(slip=0.2, slip_model="push"))]}
    worst = 0.0
    for config, map_spec in ((paper_navigation(runs=1), "g1"), (paper_box_pushing(runs=1), "box9")):
        for variant in config.variants:
            kinds = [("off", config), *((name, dataclasses.replace(config, world=world)) for name, world in worlds[config.task])]
            rates: dict[str, list[float]] = {name: [] for name, _ in kinds}
            for _ in range(repeats):
                for name, kind in kinds:
                    rates[name].append(runner_decisions_per_second(kind, map_spec, variant, episodes))
            cells = []
            for name, _ in kinds[1:]:
                ratios = [on / off - 1 for on, off in zip(rates[name], rates["off"], strict=True)]
                worst = min(worst, statistics.median(ratios))
                cells.append(f"{name} p=0.2 {statistics.median(rates[name]):>11,.0f} ({statistics.median(ratios):+.0%}; "
                             f"{min(ratios):+.0%} to {max(ratios):+.0%})")
            print(f"slips {map_spec:<4} {variant:<12} off {statistics.median(rates['off']):>11,.0f} decisions/s; "
                  f"{'; '.join(cells)}")
    print(f"slips: the slowest median {worst:+.0%} (medians of {repeats} alternating rounds; target at most 30% "
          f"slower: {'met' if worst >= -0.30 else 'missed'})")


def continuous(episodes: int, tile_rate: float) -> None:
    """The compiled continuous step on G1 read as a continuous map, beside the tile kernel's Sarsa-AD."""
    from adrl.continuous.run import ContinuousKernel
    from adrl.experiments.continuous_study import continuous_navigation
    from adrl.learners.variants import variant_config

    config = continuous_navigation(maps=("g1",))
    plane = config.world.plane(resolve_map("g1"))
    for approximator in ("per-action", "displacement"):
        for variant in ("sarsa", "sarsa-ad@0"):
            learner = variant_config(variant, dataclasses.replace(config.learner, approximator=approximator))
            ContinuousKernel(plane, learner, config.max_decisions, np.random.SeedSequence(1), 1, 0).advance(1)
            kernel = ContinuousKernel(plane, learner, config.max_decisions, np.random.SeedSequence(0), episodes, 100)
            started = time.perf_counter()
            decisions = sum(row[2] for row in kernel.advance(episodes))
            rate = decisions / (time.perf_counter() - started)
            print(f"continuous G1 {approximator:<12} {variant:<10} compiled {rate:>11,.0f} decisions/s "
                  f"({1e6 / rate:.2f} us each; {rate / 200_000:.1f}x the 200,000 target; the tile kernel's "
                  f"sarsa-ad@0 {tile_rate:,.0f})")
    from adrl.continuous.team_run import ContinuousTeam
    from adrl.experiments.continuous_study import continuous_box_pushing

    for agents in (2, 3, 4):
        team = continuous_box_pushing(agents)
        plane = team.world.plane(resolve_map("box9"))
        for variant in team.variants:
            learner = variant_config(variant, team.learner)
            seeds = np.random.SeedSequence(0).spawn(agents)
            kernel = ContinuousTeam(plane, learner, team.max_decisions, seeds, episodes // 3, 100)
            started = time.perf_counter()
            decisions = sum(row[2] for row in kernel.advance(episodes // 3))
            rate = decisions / (time.perf_counter() - started)
            print(f"continuous box9 team n={agents} {variant:<11} compiled {rate:>9,.0f} joint decisions/s "
                  f"({5 ** agents} joint actions of the atomic pushes a state)")


BARE_TARGETS = {"sarsa": 3.0, "all-actions": None, "sarsa-ad@0": 5.0, "sarsa-ad@1": 5.0, "jal": 5.0, "jal-ad@0.1": None}
"""Issue 36: each kernel's slowdown against its bare loop at most this (None: printed, no target)."""


def bare(episodes: int, repeats: int) -> None:
    """Each kernel beside the bare loop of its task, repeats alternating; medians of the per-repeat ratios."""
    import statistics

    from bare_loops import bare_rate, jal_loop, sarsa_loop

    nav, box = paper_navigation(runs=1), paper_box_pushing(runs=1)
    cases = [(variant, nav, "g1", sarsa_loop, navigation_kernel) for variant in nav.variants]
    cases += [(variant, box, "box9", jal_loop, None) for variant in box.variants]
    for variant, config, map_spec, loop, make in cases:
        ratios, kernel_rates, bare_rates = [], [], []
        for _ in range(repeats):
            if make is not None:
                rate, decisions = compiled_decisions_per_second(make, config, map_spec, variant, episodes * 10)
            else:
                rate, decisions = team_decisions_per_second(config, variant, episodes * 10)
            limit = bare_rate(loop, config, map_spec, decisions)
            kernel_rates.append(rate)
            bare_rates.append(limit)
            ratios.append(limit / rate)
        target = BARE_TARGETS[variant]
        verdict = "" if target is None else f"; target <= {target:.0f}x: {'met' if statistics.median(ratios) <= target else 'MISSED'}"
        print(f"bare {map_spec:<4} {variant:<12} kernel {statistics.median(kernel_rates):>12,.0f} decisions/s, bare loop "
              f"{statistics.median(bare_rates):>12,.0f}: the kernel is {statistics.median(ratios):.1f}x slower (median of "
              f"{repeats}; {min(ratios):.1f}-{max(ratios):.1f}){verdict}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=2000, help="episodes per variant (default 2000)")
    parser.add_argument("--full", action="store_true", help="also time both full paper reproductions")
    parser.add_argument("--slips-only", action="store_true", help="only slips on beside slips off")
    parser.add_argument("--bare-only", action="store_true", help="only the kernels beside the bare loops")
    parser.add_argument("--repeats", type=int, default=3,
                        help="alternating repeats of the bare-loop pairs and of the slips' rounds (default 3)")
    parser.add_argument("--continuous-only", action="store_true",
                        help="only the continuous kernel beside the tile kernel's Sarsa-AD")
    args = parser.parse_args()
    if args.bare_only:
        bare(args.episodes, args.repeats)
        return
    if args.slips_only:
        slips(args.episodes * 10, args.repeats)
        return
    nav = paper_navigation(runs=1)
    tile_rate, _ = compiled_decisions_per_second(navigation_kernel, nav, "g1", "sarsa-ad@0", args.episodes * 10)
    continuous(args.episodes, tile_rate)
    if args.continuous_only:
        return
    target = 20 * 1e6 / MUSHROOM_US_PER_STEP
    print(f"target: {target:,.0f} decisions/s (20x MushroomRL's {1e6 / MUSHROOM_US_PER_STEP:,.0f})")
    for variant in nav.variants:
        rate, _ = decisions_per_second(nav, "g1", variant, args.episodes)
        fast, _ = compiled_decisions_per_second(navigation_kernel, nav, "g1", variant, args.episodes * 10)
        team, _ = compiled_decisions_per_second(navigation_on_team_kernel, nav, "g1", variant, args.episodes * 10)
        print(f"G1   {variant:<12} reference {rate:>10,.0f} decisions/s ({1e6 / rate:.2f} us each); "
              f"compiled {fast:>12,.0f} decisions/s ({1e6 / fast:.3f} us each, {fast / target:.1f}x target); "
              f"on the team kernel {team:>11,.0f} ({team / fast:.2f}x navigation's kernel)")
    for agents in (2, 3, 4):
        box = paper_box_pushing(runs=1) if agents == 2 else box_pushing_n(agents, runs=1)
        for variant in box.variants:
            rate, _n = decisions_per_second(box, "box9", variant, args.episodes)
            fast, _m = team_decisions_per_second(box, variant, args.episodes * 10)
            print(f"box9 {box.task} n={agents} {variant:<11} reference {rate:>9,.0f} joint decisions/s; compiled "
                  f"{fast:>11,.0f} ({fast / rate:.0f}x; target 20x)")
    slips(args.episodes * 10, args.repeats)
    bare(args.episodes, args.repeats)
    if args.full:
        for name, config in (("navigation", paper_navigation()), ("box pushing", paper_box_pushing())):
            with tempfile.TemporaryDirectory() as tmp:
                started = time.perf_counter()
                run_experiment(config, Path(tmp), show_progress=False, figures=False)
                print(f"full {name} reproduction ({config.runs} runs x {config.episodes} episodes x "
                      f"{len(config.maps) * len(config.variants)} map-variants, {config.workers} workers): "
                      f"{time.perf_counter() - started:.1f} s")


if __name__ == "__main__":
    main()
