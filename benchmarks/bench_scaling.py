#!/usr/bin/env python3
"""How cost grows (issue #36 item 5): with the map's size, the team's size and the run's length; tables on
stdout, CSV/JSON and figures in --out (docs/performance.md, "Load and scale", shows the figures).

1. Maps: navigation on the compiled kernel (Sarsa and Sarsa-AD@0) on seeded maps of 20², 100², 400² and 1000²
   tiles with random rectangular obstacles (about 10% of the tiles), and a robot map written as map_saver
   writes it (a PGM occupancy image at 0.05 m a cell and its YAML, rooms and doorways) coarse-grained into
   400² tiles. Each case in a process of its own: decisions per second, its peak resident memory, the states
   the run visited. Expected: the per-decision cost flat; memory growing with the states visited, not with the
   map's area; on 400² tiles at least 1 million decisions/s within 2 GB.
2. Teams: box-pushing-n on box9, n = 2..6 agents, JAL-AD@0.1: the compiled team kernel in-process (joint
   decisions per second, the joint tables' entries, peak memory; a quarter of the episodes for each agent
   more) and the same team as ROS 2 nodes (one process per agent, joint steps per second, 8 episodes), whose
   episodes must equal the in-process run's.
3. Hosts (root): the same team with n = 2, 4, 6 agents, each agent, the environment and the oracle on a simulated
   host of its own (a network namespace each on one bridge: UDP, subnet discovery), beside all on one host,
   joint steps per second from the recordings, 20 episodes each (tests/ros/hosts.py makes the hosts).
4. Length: 10^6 in-process episodes of G1 Sarsa-AD@0 on the compiled kernel, resident memory sampled every
   50,000 episodes: flat after warm-up (at most 5% growth) expected.

Usage: .venv/bin/python benchmarks/bench_scaling.py [--only maps|teams|hosts|length] [--out DIR]
       [--episodes N] [--length-episodes N] [--team-episodes N]
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SIZES = (20, 100, 400, 1000)
TEAMS = (2, 3, 4, 5, 6)
OBSTACLE_FRACTION = 0.10
ROBOT_TILES = 400
MAX_DECISIONS_PER_SIDE = 20
"""An episode's cap: this many decisions per tile of the map's side (a random walk's first episodes are long)."""


def random_map(size: int, seed: int) -> str:
    """A size x size map text: random rectangles (1-5 tiles a side) until about OBSTACLE_FRACTION of the tiles,
    start at the bottom-left corner, goal at the top-right; the first seed whose goal is reachable."""
    from adrl.maps import MapError, parse_map

    for attempt in range(100):
        rng = np.random.default_rng([seed, attempt])
        grid = np.zeros((size, size), dtype=bool)
        while grid.mean() < OBSTACLE_FRACTION:
            w, h = rng.integers(1, 6, size=2)
            x, y = rng.integers(0, size, size=2)
            grid[y:y + h, x:x + w] = True
        grid[:2, :2] = grid[-2:, -2:] = False
        rows = "\n".join("".join("#" if cell else "." for cell in row) for row in grid)
        text = f"name: random{size}\nstart: 0 0\ngoal: {size} {size}\ngrid:\n{rows}\n"
        try:
            parse_map(text, f"random{size}")
        except MapError:
            continue
        return text
    raise RuntimeError(f"no reachable {size}² map in 100 seeds")


def robot_map(folder: Path, tiles: int) -> Path:
    """A map_saver-style occupancy image (trinary PGM, 0.05 m a cell) of a building of rooms joined by doorways,
    and its YAML with adrl's keys: 0.1-m tiles (2 x 2 cells), ``tiles`` x ``tiles`` of them."""
    cells = 2 * tiles
    image = np.full((cells, cells), 254, dtype=np.uint8)
    image[:4, :] = image[-4:, :] = image[:, :4] = image[:, -4:] = 0
    room = cells // 8
    for k in range(1, 8):  # walls every `room` cells, each with a doorway of 12 cells per room
        image[k * room:k * room + 2, :] = 0
        image[:, k * room:k * room + 2] = 0
        for j in range(8):
            door = j * room + room // 2
            image[k * room:k * room + 2, door:door + 12] = 254
            image[door:door + 12, k * room:k * room + 2] = 254
    image[200:260, 100:300] = 205  # an unknown patch (unmapped furniture)
    header = f"P5\n{cells} {cells}\n255\n".encode()
    (folder / "building.pgm").write_bytes(header + image.tobytes())
    resolution, tile = 0.05, 0.1
    far = (tiles - 10) * tile  # inside the outer wall and clear of the last room's walls
    (folder / "building.yaml").write_text(
        f"image: building.pgm\nmode: trinary\nresolution: {resolution}\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        f"occupied_thresh: 0.65\nfree_thresh: 0.196\ntile_size: {tile}\nstart_xy: [1.0, 1.0]\n"
        f"goal_xy: [{far:.1f}, {far:.1f}]\nname: building\n")
    return folder / "building.yaml"


def peak_mb() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def resident_mb() -> float:
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * 4096 / 2**20


def map_case(spec: str, variant: str, episodes: int) -> dict:
    """One navigation run on the compiled kernel (loaded or compiled by a first episode on G1, untimed)."""
    from bench_core import navigation_kernel

    from adrl.experiments.config import paper_navigation
    from adrl.maps import resolve_map

    tile_map = resolve_map(spec)
    config = paper_navigation(runs=1, max_decisions=MAX_DECISIONS_PER_SIDE * max(tile_map.width, tile_map.height))
    navigation_kernel(config, "g1", variant, 1).advance(1)
    before = peak_mb()
    kernel = navigation_kernel(config, spec, variant, 0)
    started = time.perf_counter()
    rows = kernel.advance(episodes)
    seconds = time.perf_counter() - started
    decisions = int(sum(r[2] for r in rows))
    return {"map": tile_map.name, "tiles": tile_map.width * tile_map.height, "variant": variant,
            "episodes": episodes, "decisions": decisions, "decisions_per_s": decisions / seconds,
            "states": int(kernel.seen.sum()), "corners": int(kernel.seen.size), "peak_mb": peak_mb(),
            "peak_mb_before_run": before}


def team_case(agents: int, episodes: int) -> dict:
    """The compiled team kernel, box-pushing-n with ``agents`` agents, JAL-AD@0.1."""
    from adrl.experiments.config import box_pushing_n
    from adrl.experiments.jobs import Job
    from adrl.experiments.runner import compiled_kernel
    from adrl.experiments.scaling import joint_table_entries

    config = box_pushing_n(agents, runs=1, episodes=episodes + 1, variants=("jal-ad@0.1",))
    kernel = compiled_kernel(config, Job("box9", "jal-ad@0.1", 0))
    kernel.advance(1)
    started = time.perf_counter()
    rows = kernel.advance(episodes)
    seconds = time.perf_counter() - started
    decisions = int(sum(r[2] for r in rows))
    return {"agents": agents, "episodes": episodes, "joint_decisions_per_s": decisions / seconds,
            "joint_entries_per_state": joint_table_entries(agents), "peak_mb": peak_mb()}


def length_case(episodes: int, every: int) -> dict:
    """G1 Sarsa-AD@0, ``episodes`` in chunks of ``every``, the resident memory after each."""
    from bench_core import navigation_kernel

    from adrl.experiments.config import paper_navigation

    kernel = navigation_kernel(paper_navigation(runs=1), "g1", "sarsa-ad@0", 0)
    # The samples go into an array made before the loop: a tuple kept per sample would be made among the
    # dropped rows' objects and pin a 1 MiB pymalloc arena each time, which this would measure as growth.
    chunks = range(every, episodes + 1, every)
    samples, started = np.zeros((len(chunks), 2)), time.perf_counter()
    for number, done in enumerate(chunks):
        kernel.advance(every)  # the rows are dropped, as a run folder's writer would have them written
        samples[number] = done, resident_mb()
    return {"episodes": episodes, "seconds": time.perf_counter() - started,
            "samples": [(int(done), float(mb)) for done, mb in samples]}


def child(case: dict) -> dict:
    """Run one case in a fresh process (its peak memory its own), returning its JSON line."""
    run = subprocess.run([sys.executable, __file__, "--child", json.dumps(case)], cwd=ROOT / "benchmarks",
                         capture_output=True, text=True, timeout=3600)
    if run.returncode:
        raise RuntimeError(f"{case}: {run.stderr.strip().splitlines()[-1] if run.stderr.strip() else run.returncode}")
    return json.loads(run.stdout.strip().splitlines()[-1])


def write_table(out: Path, name: str, rows: list[dict]) -> None:
    (out / f"{name}.json").write_text(json.dumps(rows, indent=1) + "\n")
    flat = [{k: v for k, v in row.items() if not isinstance(v, list)} for row in rows]
    with open(out / f"{name}.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(flat[0]))
        writer.writeheader()
        writer.writerows(flat)


def maps(out: Path, episodes: int) -> None:
    folder = out / "maps"
    folder.mkdir(exist_ok=True)
    specs = []
    for size in SIZES:
        path = folder / f"random{size}.map"
        path.write_text(random_map(size, seed=size))
        specs.append(str(path))
    specs.append(str(robot_map(folder, ROBOT_TILES)))
    rows = []
    for spec in specs:
        for variant in ("sarsa", "sarsa-ad@0"):
            row = child({"kind": "map", "spec": spec, "variant": variant, "episodes": episodes})
            row["series"] = f"{variant}, {'robot map' if spec.endswith('.yaml') else 'random obstacles'}"
            rows.append(row)
            print(f"map {row['map']:<11} {row['tiles']:>9,} tiles  {variant:<10} {row['decisions_per_s']:>11,.0f} "
                  f"decisions/s ({1e9 / row['decisions_per_s']:>5.0f} ns each)  peak {row['peak_mb']:>7,.0f} MB "
                  f"({row['peak_mb_before_run']:,.0f} before the run)  states visited {row['states']:>9,} of "
                  f"{row['corners']:,}", flush=True)
    write_table(out, "maps", rows)
    at_400 = [r for r in rows if r["tiles"] == 400 * 400 and r["map"].startswith("random")]
    print("expectation: 400² tiles at >= 1,000,000 decisions/s within 2 GB: " + "; ".join(
        f"{r['variant']} {r['decisions_per_s']:,.0f}/s, {r['peak_mb']:,.0f} MB "
        f"({'met' if r['decisions_per_s'] >= 1e6 and r['peak_mb'] <= 2048 else 'MISSED'})" for r in at_400))
    plot(out / "scaling-maps.png", rows, "tiles", ("decisions_per_s", "peak_mb"), "map tiles",
         ("decisions per second", "peak memory (MB)"), "series")


def teams(out: Path, episodes: int) -> None:
    rows = []
    for agents in TEAMS:
        row = child({"kind": "team", "agents": agents, "episodes": max(20, episodes // 4 ** (agents - 2))})
        row.update(distributed(agents, episodes))
        rows.append(row)
        print(f"team n={agents}  in-process ({row['episodes']} episodes) {row['joint_decisions_per_s']:>9,.0f} joint "
              f"decisions/s, joint tables "
              f"{row['joint_entries_per_state']:>9,} values a state, peak {row['peak_mb']:,.0f} MB;  as nodes "
              f"{row['distributed_steps_per_s']:>6,.0f} joint steps/s over {row['distributed_episodes']} episodes, "
              f"episodes equal to in-process: {row['equal']}", flush=True)
    write_table(out, "teams", rows)
    plot(out / "scaling-teams.png", rows, "agents", ("joint_decisions_per_s", "distributed_steps_per_s"),
         "agents", ("joint decisions/s, in-process", "joint steps/s, as ROS 2 nodes"), None)


def team_data(agents: int, episodes: int) -> dict:
    """launch/box_pushing_n4.yaml with ``agents`` JAL-AD agents (a, b, ...), recorded, ``episodes`` long."""
    import yaml

    data = yaml.safe_load((ROOT / "launch" / "box_pushing_n4.yaml").read_text())
    data["agents"] = [{"id": chr(ord("a") + i), "learner": "jal-ad@0.1"} for i in range(agents)]
    return {**data, "episodes": episodes, "record": True}


def distributed(agents: int, episodes: int) -> dict:
    """box-pushing-n with ``agents`` JAL-AD agents as ROS 2 nodes (recorded) and in-process; the nodes' joint
    steps per second from the recording's episode summaries, from episode E/4's to the last (start-up left out)."""
    from mcap.reader import make_reader

    from adrl.api import launch
    from adrl.names import EPISODE_TOPIC
    from adrl.runtime.launch_config import LaunchConfig

    config = LaunchConfig.from_dict(team_data(agents, episodes=8), f"box-pushing-n, {agents} agents")
    with tempfile.TemporaryDirectory() as tmp:
        nodes = launch(config, Path(tmp) / "nodes")
        alone = launch(config, Path(tmp) / "alone", in_process=True)
        with open(nodes.recording, "rb") as handle:  # type: ignore[arg-type]
            stamps = sorted(m.log_time for _, _, m in make_reader(handle).iter_messages(topics=[EPISODE_TOPIC]))
    first = len(stamps) // 4
    steps = sum(e.decisions for e in nodes.episodes[first + 1:])
    return {"distributed_episodes": len(nodes.episodes),
            "distributed_steps_per_s": steps / ((stamps[-1] - stamps[first]) / 1e9),
            "equal": nodes.episodes == alone.episodes}


HOST_TEAMS = (2, 4, 6)
HOST_EPISODES = 20


def team_launch(folder: Path, agents: int, discovery: str, domain: int) -> Path:
    """box-pushing-n with ``agents`` JAL-AD agents, recorded, on ``domain`` with ``discovery``."""
    import yaml

    data = {**team_data(agents, HOST_EPISODES), "domain_id": domain, "network": {"discovery": discovery}}
    path = folder / f"n{agents}-{discovery}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def hosts(out: Path) -> None:
    sys.path.insert(0, str(ROOT))
    from bench_hosts import ADRL, steps_per_second
    from tests.conftest import hold_domain
    from tests.ros.hosts import SimulatedHosts

    from adrl.auth import make_keys

    domain, lock = hold_domain()
    rows = []
    try:
        for agents in HOST_TEAMS:
            with tempfile.TemporaryDirectory() as tmp:
                folder = Path(tmp)
                launch_file = team_launch(folder, agents, "localhost", domain)
                subprocess.run([ADRL, "launch", str(launch_file), "--out", str(folder / "one")], check=True,
                               capture_output=True, timeout=1800)
                one = steps_per_second(folder / "one" / "run.mcap")
                launch_file = team_launch(folder, agents, "subnet", domain)
                ids = [chr(ord("a") + i) for i in range(agents)]
                keys = make_keys(folder / "keys", ids)
                parts = {"oracle": "oracle", "env": "env", **{f"agent-{i}": f"agent:{i}" for i in ids}}
                with SimulatedHosts(list(parts)) as simulated:
                    started = [simulated.start(host, [ADRL, "launch", str(launch_file), "--only", node, "--out",
                                                      str(folder / host), "--key", str(keys[node])],
                                               folder / f"{host}.out") for host, node in parts.items()]
                    for process in started:
                        if process.wait(timeout=1800) != 0:
                            raise SystemExit(f"a simulated host failed (n = {agents})")
                apart = steps_per_second(folder / "env" / "run.mcap")
            rows.append({"agents": agents, "hosts": agents + 2, "one_host_steps_per_s": one,
                         "own_hosts_steps_per_s": apart})
            print(f"hosts: n={agents} agents, {agents + 2} simulated hosts {apart:>6,.0f} joint steps/s; all on one host "
                  f"{one:>6,.0f} ({apart / one:.0%})", flush=True)
    finally:
        lock.close()
    write_table(out, "hosts", rows)
    plot(out / "scaling-hosts.png", rows, "agents", ("own_hosts_steps_per_s", "one_host_steps_per_s"), "agents",
         ("joint steps/s, a host each", "joint steps/s, one host"), None, log=False)


def length(out: Path, episodes: int) -> None:
    every = max(1, episodes // 20)
    row = child({"kind": "length", "episodes": episodes, "every": every})
    samples = row["samples"]
    warm = samples[len(samples) // 10][1]
    growth = samples[-1][1] / warm - 1
    print(f"length: {episodes:,} episodes of G1 Sarsa-AD@0 in {row['seconds']:.0f} s; resident memory after "
          f"warm-up (episode {samples[len(samples) // 10][0]:,}) {warm:,.1f} MB, at the end {samples[-1][1]:,.1f} MB: "
          f"{growth:+.1%} (expected at most +5%: {'met' if growth <= 0.05 else 'MISSED'})")
    write_table(out, "length", [{"episode": e, "resident_mb": m} for e, m in samples])
    plot(out / "scaling-length.png", [{"episode": e, "resident_mb": m} for e, m in samples], "episode",
         ("resident_mb",), "episodes", ("resident memory (MB)",), None, log=False)


def plot(path: Path, rows: list[dict], x: str, ys: tuple[str, ...], xlabel: str, ylabels: tuple[str, ...],
         group: str | None, log: bool = True) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(ys), figsize=(5 * len(ys), 3.8), squeeze=False)
    for ax, y, label in zip(axes[0], ys, ylabels, strict=True):
        groups = sorted({r[group] for r in rows}) if group else [None]
        for g in groups:
            chosen = [r for r in rows if group is None or r[group] == g]
            ax.plot([r[x] for r in chosen], [r[y] for r in chosen], "o-", label=g)
        if log:
            ax.set_xscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(label)
        if group:
            ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"figure: {path}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=("maps", "teams", "hosts", "length"), help="one part only")
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "scaling", help="tables and figures")
    parser.add_argument("--episodes", type=int, default=200, help="episodes per map case (default 200)")
    parser.add_argument("--team-episodes", type=int, default=2000, help="episodes per team in-process (default 2000)")
    parser.add_argument("--length-episodes", type=int, default=1_000_000, help="the length run (default 10^6)")
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        case = json.loads(args.child)
        kind = case.pop("kind")
        result = {"map": map_case, "team": team_case, "length": length_case}[kind](**case)
        print(json.dumps(result))
        return
    args.out.mkdir(parents=True, exist_ok=True)
    if args.only in (None, "maps"):
        maps(args.out, args.episodes)
    if args.only in (None, "teams"):
        import rclpy  # noqa: F401 - the distributed part needs ROS 2; fail here, not after the maps

        teams(args.out, args.team_episodes)
    if args.only in (None, "hosts"):
        hosts(args.out)
    if args.only in (None, "length"):
        length(args.out, args.length_episodes)


if __name__ == "__main__":
    main()
