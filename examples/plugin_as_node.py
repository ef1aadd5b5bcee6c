#!/usr/bin/env python3
"""Write a learner plugin and run it as a ROS 2 node beside a JAL-AD agent.

What it shows: a learner is a class with `act`, `learn`, `finish` and `greedy_component` (its
policy without exploration, for the greedy rollouts), and `apply` to take relayed discoveries
(docs/agent-contract.md). `GreedyPusher` below pushes the box toward
the goal along its own axis, explores a little, and never discovers; it is named in the
launch configuration as `plugin_as_node:GreedyPusher`, adrl checks it against the learner
contract (adrl.learners.contract.check_learner), and it runs as agent y's node with no
change to adrl.

Run: .venv/bin/python examples/plugin_as_node.py [--episodes N]   (about 15 s as shipped)
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import adrl.api as adrl
from adrl.learners.contract import check_learner
from adrl.runtime.launch_config import AgentSpec, LaunchConfig, WorldSpec
from adrl.worlds.action_sets import ActionSets


class GreedyPusher:
    """Agent y of box pushing: mostly the push along its own axis that brings the box closest to the goal."""

    def __init__(self, task, agent, config, cost, rng):
        self.task, self.agent, self.rng, self.sets = task, agent, rng, ActionSets(task)

    def act(self, obs):
        for discovery in obs.discoveries:
            self.apply(discovery)
        own = self.sets.get(obs.state)[self.agent]
        if self.rng.uniform() < 0.1:
            return own[self.rng.index(len(own))]
        return self.greedy_component(obs.state)

    def greedy_component(self, state):
        gap = self.task.goal[self.agent] - state[self.agent]
        return min(self.sets.get(state)[self.agent], key=lambda c: abs(gap - c[0]))

    def learn(self, joint):
        return []

    def finish(self, obs):
        return []

    def apply(self, discovery):
        self.sets.add(discovery.state, discovery.joint)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=40)
    args = parser.parse_args()
    print(check_learner(GreedyPusher, task="box-pushing", agent=1))
    config = LaunchConfig(world=WorldSpec("box-pushing", "box9", 300), episodes=args.episodes, seed=2, record=False,
                          agents=(AgentSpec("x", "jal-ad@0.1"), AgentSpec("y", "plugin_as_node:GreedyPusher")))
    with tempfile.TemporaryDirectory() as tmp:
        result = adrl.launch(config, Path(tmp), config_dir=Path(__file__).resolve().parent)
    first, last = result.episodes[0], result.episodes[-1]
    print(f"{len(result.episodes)} episodes as nodes: decisions {first.decisions} in the first, {last.decisions} "
          f"in the last; final-window path length {result.summary['path_length']:.2f}")


if __name__ == "__main__":
    main()
