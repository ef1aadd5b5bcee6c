"""Differential cases: a random world and team, run as nodes and in-process; episodes.csv must match byte for byte.

A case is drawn from its seed alone (``draw_case(seed)``), so a failure is
named by one number and re-run with ``scripts/differential --seed N``. Cases
cover random small maps with walls, both box-pushing tasks, teams of 2-4 drawn
from jal, jal-ad at several deltas, independent and a plugin defined here,
both Q initialisations, random seeds and epsilons.
"""

from __future__ import annotations

import dataclasses
import random
import tempfile
from dataclasses import dataclass
from pathlib import Path

from adrl.errors import MapError
from adrl.maps import TileMap, validate_map
from adrl.names import EPISODES_FILE
from adrl.runtime.in_process import run_in_process
from adrl.runtime.launch_config import LaunchConfig
from adrl.runtime.launcher import launch
from adrl.runtime.report import EpisodeTable

LEARNERS = ("jal", "jal-ad@0", "jal-ad@0.1", "jal-ad@0.5", "independent", "tests.ros.differential:GoalSeeker")


class GoalSeeker:
    """A plugin learner (not adrl's): mostly the own component that brings the box closest to the goal.

    It never discovers, but takes every relayed discovery into its set and uses it.
    """

    def __init__(self, task, agent, config, cost, rng) -> None:
        from adrl.worlds.action_sets import ActionSets

        self.task, self.agent, self.rng, self.epsilon = task, agent, rng, config.epsilon
        self.sets = ActionSets(task)

    def act(self, obs):
        for discovery in obs.discoveries:
            self.apply(discovery)
        own = self.sets.get(obs.state)[self.agent]
        if self.rng.uniform() < max(self.epsilon, 0.2):
            return own[self.rng.index(len(own))]
        return self.greedy_component(obs.state)

    def greedy_component(self, state):
        gx, gy = self.task.goal

        def gap(component):
            joint = tuple(component if i == self.agent else self.sets.get(state)[i][0]
                          for i in range(self.task.num_agents))
            dx, dy = self.task.displacement(joint)
            return (gx - state[0] - dx) ** 2 + (gy - state[1] - dy) ** 2

        return min(self.sets.get(state)[self.agent], key=gap)

    def learn(self, joint):
        return []

    def finish(self, obs):
        return []

    def apply(self, discovery):
        self.sets.add(discovery.state, discovery.joint)


@dataclass(frozen=True)
class Case:
    seed: int
    tile_map: TileMap
    config: LaunchConfig

    def describe(self) -> str:
        team = ", ".join(a.learner for a in self.config.agents)
        learner = self.config.learner
        return (f"case {self.seed}: {self.config.world.task} on a {self.tile_map.width}x{self.tile_map.height} map, "
                f"team [{team}], q_init {learner.q_init}, epsilon {learner.epsilon}, seed {self.config.seed}, "
                f"{self.config.episodes} episodes")


def random_map(rng: random.Random, name: str) -> TileMap:
    """A small map with walls whose goal the box can reach from the start."""
    while True:
        width, height = rng.randint(4, 7), rng.randint(4, 7)
        rows = tuple("".join("#" if rng.random() < 0.18 else "." for _ in range(width)) for _ in range(height))
        start = (rng.randint(0, width), rng.randint(0, height))
        goal = (rng.randint(0, width), rng.randint(0, height))
        if abs(start[0] - goal[0]) + abs(start[1] - goal[1]) < 3:
            continue
        tile_map = TileMap(name, rows, start, goal)
        try:
            validate_map(tile_map, name)
        except MapError:
            continue
        return tile_map


def draw_case(seed: int, map_dir: Path) -> Case:
    rng = random.Random(seed)
    tile_map = random_map(rng, f"diff{seed}")
    map_file = map_dir / f"diff{seed}.map"
    map_file.write_text(tile_map.to_text())
    task = rng.choice(["box-pushing", "box-pushing-n"])
    size = 2 if task == "box-pushing" else rng.randint(2, 4)
    agents = [{"id": f"a{i}", "learner": rng.choice(LEARNERS)} for i in range(size)]
    config = LaunchConfig.from_dict({
        "world": {"task": task, "map": str(map_file), "max_decisions": 150},
        "episodes": rng.randint(6, 14), "seed": rng.randint(0, 10**6), "record": False,
        "learner": {"alpha": rng.choice([0.1, 0.25, 0.5]), "gamma": 0.9, "epsilon": rng.choice([0.05, 0.1, 0.3]),
                    "delta": 0.1, "q_init": rng.choice(["state", "backup"])},
        "agents": agents,
        "greedy_every": rng.randint(0, 4),  # greedy rollouts (adrl/worlds/greedy.py) after every 1-4 episodes, or none
    }, f"case {seed}")
    return Case(seed, tile_map, config)


def run_case(case: Case, out: Path, domain_id: int | None = None) -> tuple[bytes, bytes]:
    """episodes.csv of the distributed run and of the in-process run, as bytes."""
    config = dataclasses.replace(case.config, domain_id=domain_id)
    launch(config, out / "distributed")
    reference = out / "in_process"
    with EpisodeTable(reference) as table:
        for metrics in run_in_process(config):
            table.append(metrics)
    return (out / "distributed" / EPISODES_FILE).read_bytes(), (reference / EPISODES_FILE).read_bytes()


def check_case(seed: int, domain_id: int | None = None) -> tuple[Case, bool]:
    with tempfile.TemporaryDirectory(prefix=f"adrl-diff{seed}-") as tmp:
        case = draw_case(seed, Path(tmp))
        distributed, in_process = run_case(case, Path(tmp), domain_id)
        return case, distributed == in_process and distributed.count(b"\n") == case.config.episodes + 1
