"""The CLI's verbs on recorded logs (like the ros2 bag verbs): info, repair, rerun, plot, replay.

Kept apart from ``adrl.cli``, which builds the parser and runs experiments and launches.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def cmd_info(args: argparse.Namespace) -> int:
    from .logs.reader import format_info, read_info

    print(format_info(read_info(args.file)))
    return 0


def cmd_repair(args: argparse.Namespace) -> int:
    from .logs.reader import repair

    print(repair(args.file, args.output))
    return 0


def cmd_rerun(args: argparse.Namespace) -> int:
    from .logs.rerun import rerun

    report = rerun(args.file, trust_plugins=args.trust_plugins)
    if report.matches:
        print(f"match: all {report.episodes} recorded episodes are reproduced exactly")
        return 0
    print(f"MISMATCH at episode {report.mismatch} of {report.episodes}: {report.detail}")
    return 1


def cmd_plot(args: argparse.Namespace) -> int:
    import numpy as np

    from .experiments.figures import INPUTS, plot_curves
    from .logs.reader import read_episodes, read_info

    groups: dict[str, list[list[Any]]] = {}
    for file in args.files:
        info = read_info(file)
        team = info.run.get("launch", {}).get("agents", [])
        label = "+".join(a.get("learner", "?") for a in team) or Path(file).stem
        groups.setdefault(label, []).append(read_episodes(file))
    lengths = sorted({len(r) for runs in groups.values() for r in runs})
    length = lengths[0]
    if len(lengths) > 1:
        print(f"note: the logs hold {', '.join(map(str, lengths))} episodes; plotting the first {length} of each")
    curves = {}
    for label, runs in groups.items():
        curves[label] = {m: np.array([[getattr(e, m) for e in r[:length]] for r in runs], dtype=float)
                         for m in INPUTS}
    window = args.window or max(1, min(900, length // 3))
    out = plot_curves(curves, window, f"{len(args.files)} log(s)", Path(args.out))
    print(f"wrote {out} ({', '.join(f'{k}: {len(v)} run(s)' for k, v in groups.items())}, window {window})")
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    import os
    import subprocess
    import tempfile

    from .logs.reader import read_info
    from .runtime.node_process import BIN, write_params

    read_info(args.file)
    values = {"input": str(Path(args.file).resolve()), "rate": args.rate, "loop": args.loop,
              "start_offset": args.start_offset, "topics": args.topics or [""],
              "wait_for_subscribers": args.wait_for_subscribers, "wait_timeout": args.wait_timeout,
              "delay": args.delay, "start_paused": args.start_paused, "ack_timeout": args.ack_timeout}
    with tempfile.TemporaryDirectory() as tmp:
        params = write_params(Path(tmp) / "replay.yaml", values)
        env = dict(os.environ)
        if args.domain_id is not None:
            env["ROS_DOMAIN_ID"] = str(args.domain_id)
        return subprocess.call([str(BIN / "replay_node"), "--ros-args", "--params-file", str(params)], env=env)
