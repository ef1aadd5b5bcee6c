#!/usr/bin/env python3
"""Launch the distributed run from Python and print its summary.

What it shows: `adrl.api.launch` starts the oracle, the environment and both JAL-AD
agents of `launch/box_pushing.yaml` as four ROS 2 processes, runs them to the end and
returns the run's outputs (metrics, summary, recording, figures); the same call with
`in_process=True` runs the same team without ROS and gets the same numbers.

Run: .venv/bin/python examples/launch_from_python.py [--episodes N]   (about 20 s as shipped)
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import adrl.api as adrl

LAUNCH_FILE = Path(__file__).resolve().parent.parent / "launch" / "box_pushing.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=60)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        nodes = adrl.launch(LAUNCH_FILE, Path(tmp) / "nodes", episodes=args.episodes)
        alone = adrl.launch(LAUNCH_FILE, Path(tmp) / "alone", in_process=True, episodes=args.episodes)
        print(f"as nodes on ROS domain {nodes.domain}: {nodes.wall_time:.1f} s, recording {nodes.recording.name}")
        for key in ("path_length", "decisions", "sample_complexity", "new_actions"):
            print(f"  {key:<18} {nodes.summary[key]:10.2f}")
        first, last = nodes.episodes[0], nodes.episodes[-1]
        print(f"decisions per episode: the first {first.decisions}, the last {last.decisions}")
        same = [e.as_row() for e in nodes.episodes] == [e.as_row() for e in alone.episodes]
        print(f"in-process: {alone.wall_time:.1f} s, the same {len(alone.episodes)} episodes: {same}")


if __name__ == "__main__":
    main()
