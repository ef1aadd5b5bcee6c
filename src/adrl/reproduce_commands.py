"""`adrl reproduce`: the paper's experiments and the studies beyond them (noise, continuous maps), with their
parameters; apart from cli.py as the sweep, launch and log verbs are."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from .api import default_out
from .errors import AdrlError
from .experiments.config import PRESETS, Loggers, box_pushing_n
from .experiments.engines import CLUSTER_HELP
from .run_report import run_and_report


def cmd_reproduce(args: argparse.Namespace) -> int:
    """Run the task's reproduction or study and print its report."""
    overrides: dict[str, Any] = {"workers": args.workers, "seed": args.seed}
    overrides.update({k: getattr(args, k) for k in ("runs", "episodes") if getattr(args, k) is not None})
    out = Path(args.out) if args.out else default_out(f"paper-{args.task}")
    if args.tensorboard:
        if args.task in ("noise", "continuous"):
            raise AdrlError(f"--tensorboard is for navigation, box-pushing and box-pushing-n (the {args.task} study is "
                            "many experiments); give it to `adrl run` for one of them")
        overrides["loggers"] = Loggers(tensorboard=args.tensorboard)
    if args.task == "continuous":
        from .experiments.continuous_study import EPISODES, run_continuous_study

        started = time.perf_counter()
        report = run_continuous_study(out, overrides.get("runs", 20), overrides.get("episodes", EPISODES), args.seed,
                                      args.workers, cluster=args.cluster)
        print(report)
        print(f"done in {time.perf_counter() - started:.1f} s; study folder: {out}")
        return 0
    if args.task == "noise":
        from .experiments.noise import run_noise_study

        started = time.perf_counter()
        report = run_noise_study(out, overrides.get("runs", 20), overrides.get("episodes", 10000), args.seed,
                                 args.workers, cluster=args.cluster)
        print(report)
        print(f"done in {time.perf_counter() - started:.1f} s; study folder: {out}")
        return 0
    if args.task != "box-pushing-n":
        from .experiments.paper_claims import write_claims

        config = PRESETS[args.task](**overrides)
        run_and_report(config, out, cluster=args.cluster)
        print(write_claims(config, out))
        return 0
    from .experiments.scaling import write_scaling_report

    overrides.setdefault("runs", 20)
    overrides.setdefault("episodes", 20000)
    from .experiments.scaling import joint_table_entries, peak_memory_mb

    for n in args.agents:
        entries = joint_table_entries(n)
        print(f"--- {n} agents: each JAL agent's joint table holds {entries:,} values per state "
              f"({entries * 8 / 1024:,.1f} KiB as float64) before any discovery ---")
        loggers = {"loggers": Loggers(str(Path(args.tensorboard) / f"n{n}"))} if args.tensorboard else {}
        run_and_report(box_pushing_n(n, **{**overrides, **loggers}), out / f"n{n}", cluster=args.cluster)
        print(f"peak memory so far: {peak_memory_mb():,.0f} MB (the largest process: this one or a worker)")
    print(write_scaling_report(out, args.agents))
    return 0



def add_reproduce_arguments(reproduce_cmd: argparse.ArgumentParser) -> None:
    """`adrl reproduce TASK`: its arguments."""
    reproduce_cmd.description = ("The paper's parameters; 20 runs x 10,000 episodes by default (box-pushing-n: 20 "
                                 "runs x 20,000 episodes for each number of agents; 5 and 6 when asked).")
    reproduce_cmd.add_argument("task", choices=[*sorted(PRESETS), "box-pushing-n", "noise", "continuous"],
                               help="navigation, box-pushing (section 4), box-pushing-n (section 6), noise: "
                                    "slip probabilities 0-0.3 on G1, G2, four-rooms and box9, or continuous: fixed "
                                    "headings against discovery on continuous maps, 20 runs x 3000 episodes by "
                                    "default (docs/results.md)")
    reproduce_cmd.add_argument("--runs", type=int, help="runs per map and variant (default 20)")
    reproduce_cmd.add_argument("--episodes", type=int, help="episodes per run (default 10000; 20000 for box-pushing-n)")
    reproduce_cmd.add_argument("--agents", type=int, nargs="+", default=[2, 3, 4],
                                help="box-pushing-n: team sizes (default 2 3 4; the compiled kernel takes 1-6)")
    reproduce_cmd.add_argument("--workers", type=int, default=2)
    reproduce_cmd.add_argument("--seed", type=int, default=0)
    reproduce_cmd.add_argument("--out", help="run folder (default runs/paper-TASK-TIMESTAMP)")
    reproduce_cmd.add_argument("--cluster", default="", metavar="ADDRESS", help=CLUSTER_HELP)
    reproduce_cmd.add_argument("--tensorboard", default="", metavar="DIR",
                               help="also write each run's TensorBoard event files to DIR/MAP/VARIANT/run-K "
                                    "(box-pushing-n: DIR/nN/...; tensorboard --logdir DIR)")
    reproduce_cmd.set_defaults(func=cmd_reproduce)
