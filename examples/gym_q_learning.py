#!/usr/bin/env python3
"""Train a 20-line tabular Q-learner on adrl/Navigation-v0 through Gymnasium's API alone.

What it shows: `import adrl.envs` registers the environment; the learner sees only
observations, the action mask and rewards; actions are indices into one fixed Discrete
space of displacements, and the environment discovers longer moves (Sarsa-AD's test) and
unmasks them; `info["duration"]` gives SMDP discounting (gamma ** c).

Run: .venv/bin/python examples/gym_q_learning.py [--episodes N]   (about 10 s as shipped)
"""

from __future__ import annotations

import argparse
from collections import defaultdict

import gymnasium as gym
import numpy as np

import adrl.envs  # noqa: F401 - registers adrl/Navigation-v0


def train(episodes: int, alpha: float = 0.2, gamma: float = 0.9, epsilon: float = 0.1, seed: int = 0) -> list[int]:
    env = gym.make("adrl/Navigation-v0", map="g1", max_decisions=500)
    rng, q, decisions = np.random.default_rng(seed), defaultdict(lambda: np.ones(env.action_space.n)), []  # optimistic
    obs, info = env.reset(seed=seed)
    for _ in range(episodes):
        done, steps = False, 0
        while not done:
            s, allowed = tuple(obs["corner"]), np.flatnonzero(info["action_mask"])
            a = rng.choice(allowed) if rng.random() < epsilon else allowed[np.argmax(q[s][allowed])]
            obs, reward, terminated, truncated, info = env.step(a)
            nxt = np.flatnonzero(info["action_mask"])
            target = reward + (0.0 if terminated else gamma ** info["duration"] * q[tuple(obs["corner"])][nxt].max())
            q[s][a] += alpha * (target - q[s][a])
            done, steps = terminated or truncated, steps + 1
        decisions.append(steps)
        obs, info = env.reset()
    return decisions


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=300)
    args = parser.parse_args()
    decisions = train(args.episodes)
    tenth = max(1, len(decisions) // 10)
    print(f"decisions per episode: first {tenth} episodes {np.mean(decisions[:tenth]):.1f}, "
          f"last {tenth} {np.mean(decisions[-tenth:]):.1f}")


if __name__ == "__main__":
    main()
