#!/usr/bin/env python3
"""Across hosts, measured in one run on this machine (needs root for the simulated hosts):

1. distributed two-agent box pushing on one host (localhost discovery) and on four simulated
   hosts (a network namespace each, joined by a bridge: UDP between them, subnet discovery),
   joint steps per second from the recorded episode summaries, repeats alternating;
2. what the tags cost per message (adrl/auth/tags.py; benchmarks/auth_costs.py).

Usage: .venv/bin/python benchmarks/bench_hosts.py [--episodes N] [--repeats N]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from benchmarks.auth_costs import print_costs  # noqa: E402
from tests.conftest import hold_domain  # noqa: E402
from tests.ros.hosts import SimulatedHosts  # noqa: E402

from adrl.auth import make_keys  # noqa: E402
from adrl.logs.reader import read_episodes  # noqa: E402

ADRL = str(Path(sys.executable).parent / "adrl")
PARTS = {"oracle": "oracle", "env": "env", "x": "agent:x", "y": "agent:y"}


def steps_per_second(recording: Path) -> float:
    """Joint steps between the first and the last episode summary, per second of log time."""
    from mcap.reader import make_reader

    with open(recording, "rb") as handle:
        times = [m.log_time for _, _, m in make_reader(handle).iter_messages(topics=["/adrl/episode"])]
    episodes = read_episodes(recording)  # EpisodeMetrics.steps counts the run's steps so far
    return (episodes[-1].steps - episodes[0].steps) / ((times[-1] - times[0]) / 1e9)


def write_launch(folder: Path, discovery: str, domain: int, episodes: int) -> Path:
    import yaml

    data = yaml.safe_load((ROOT / "launch" / "box_pushing.yaml").read_text())
    data.update(episodes=episodes, domain_id=domain, network={"discovery": discovery}, record=True)
    path = folder / f"{discovery}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def one_host(folder: Path, domain: int, episodes: int) -> float:
    launch = write_launch(folder, "localhost", domain, episodes)
    subprocess.run([ADRL, "launch", str(launch), "--out", str(folder / "one")], check=True, capture_output=True)
    return steps_per_second(folder / "one" / "run.mcap")


def four_hosts(folder: Path, domain: int, episodes: int) -> float:
    launch = write_launch(folder, "subnet", domain, episodes)
    keys = make_keys(folder / "keys", ["x", "y"])
    with SimulatedHosts(list(PARTS)) as hosts:
        parts = [hosts.start(host, [ADRL, "launch", str(launch), "--only", node, "--out", str(folder / host),
                                    "--key", str(keys[node])], folder / f"{host}.out") for host, node in PARTS.items()]
        for process in parts:
            if process.wait(timeout=900) != 0:
                raise SystemExit(f"a host failed: see {folder}")
    return steps_per_second(folder / "env" / "run.mcap")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=300, help="episodes per run (default 300)")
    parser.add_argument("--repeats", type=int, default=3, help="one-host/four-host pairs (default 3)")
    args = parser.parse_args()
    domain, lock = hold_domain()
    one, four = [], []
    try:
        for repeat in range(args.repeats):
            with tempfile.TemporaryDirectory() as tmp:
                first_four = repeat % 2 == 1  # alternate the order: the machine drifts
                if first_four:
                    four.append(four_hosts(Path(tmp), domain, args.episodes))
                one.append(one_host(Path(tmp), domain, args.episodes))
                if not first_four:
                    four.append(four_hosts(Path(tmp), domain, args.episodes))
            print(f"repeat {repeat + 1}/{args.repeats}: one host {one[-1]:,.0f} joint steps/s, "
                  f"four simulated hosts {four[-1]:,.0f} joint steps/s", flush=True)
    finally:
        lock.close()
    ratio = statistics.median(f / o for f, o in zip(four, one, strict=False))
    print(f"distributed box pushing, 2 JAL-AD agents, {args.episodes} episodes: one host "
          f"{statistics.median(one):,.0f} joint steps/s; four hosts over UDP (network namespaces on a bridge, "
          f"subnet discovery) {statistics.median(four):,.0f} joint steps/s = {100 * ratio:.0f}% of one host "
          f"(median of {args.repeats} alternating pairs)")
    print("what the tags cost per message (each alone):")
    print_costs()


if __name__ == "__main__":
    main()
