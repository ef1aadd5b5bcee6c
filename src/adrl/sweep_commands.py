"""`adrl sweep`: the command and its arguments (the sweeps themselves: adrl/experiments/sweep.py)."""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

from .api import default_out
from .errors import AdrlError
from .experiments.engines import CLUSTER_HELP


def cmd_sweep(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from .experiments.sweep import SWEEP_FILE, Optimize, SweepConfig, Trials, best_trial, run_sweep, total_runs
    from .experiments.sweep_report import write_report

    if args.report:
        print(write_report(Path(args.report)))
        return 0
    if bool(args.file) == bool(args.resume):
        raise AdrlError("give a sweep file (adrl sweep FILE.yaml), or --resume DIR, or --report DIR")
    if args.resume:
        out = Path(args.resume)
        if not (out / SWEEP_FILE).is_file():
            raise AdrlError(f"{out} is not a sweep folder (no {SWEEP_FILE}); pass the folder `adrl sweep` wrote")
        sweep = SweepConfig.load(out / SWEEP_FILE)
    else:
        sweep = SweepConfig.load(args.file)
        out = Path(args.out) if args.out else default_out("sweep")
    if args.trials is not None:
        if sweep.search is None:
            raise AdrlError("--trials is for a sweep with a search (a grid has as many trials as points)")
        sweep = dataclasses.replace(sweep, search=dataclasses.replace(sweep.search, trials=args.trials))
    if args.optimize:
        sweep = dataclasses.replace(sweep, optimize=Optimize(args.optimize, args.direction))
    if args.tensorboard:
        sweep = sweep.with_experiment(loggers={"tensorboard": args.tensorboard})
    started = time.perf_counter()
    with tqdm(total=total_runs(sweep), unit="run", desc="sweep", smoothing=0.05) as bar:
        run_sweep(sweep, out, args.workers, args.cluster, figures=args.figures, progress=bar.update)
    print(f"done in {time.perf_counter() - started:.1f} s; sweep folder: {out} (results.csv, results.json, trials/)")
    if sweep.optimize is not None:
        best = best_trial(sweep, Trials(sweep, out))
        print(f"best trial: {best['trial']} ({best.get('metric')} {best.get('value')}): {best.get('params')}")
    if not args.no_report:
        print(write_report(out))
    return 0


def add_sweep_arguments(sweep_cmd: argparse.ArgumentParser) -> None:
    """The ``sweep`` command's arguments."""
    sweep_cmd.description = (
        "Run every trial of a sweep file (docs/running.md, \"Sweeps\"): a base experiment, and a grid "
                    "of values or a search space of keys (learner.alpha, learner.delta, world.slip, maps, "
                    "num_agents, ...). Each trial is a run folder in DIR/trials/NNNN; DIR/results.csv and "
                    "results.json hold one row per trial, map, variant and run with its final-window metrics; "
                    "DIR/report/ the figures (each metric against each swept key, 95%% intervals) and the "
                    "interquartile means (iqm.csv). A stopped sweep goes on with --resume DIR.")
    sweep_cmd.add_argument("file", nargs="?", help="sweep YAML file (see examples/sweeps/*.yaml)")
    sweep_cmd.add_argument("--out", help="sweep folder (default runs/sweep-TIMESTAMP)")
    sweep_cmd.add_argument("--resume", metavar="DIR", help="go on with a stopped sweep from its folder")
    sweep_cmd.add_argument("--report", metavar="DIR", help="only draw the report of a finished sweep folder")
    sweep_cmd.add_argument("--optimize", metavar="METRIC",
                           help="search with Optuna's TPE for the trial with the best mean METRIC over its runs "
                                "(greedy_path_length, greedy_success, path_length, sample_complexity, new_actions); "
                                "needs a search space in the file")
    sweep_cmd.add_argument("--direction", choices=("minimize", "maximize"), default="",
                           help="with --optimize (default: maximize greedy_success, minimize the others)")
    sweep_cmd.add_argument("--trials", type=int, help="override the file's search.trials")
    sweep_cmd.add_argument("--workers", type=int, help="processes (default the base experiment's workers)")
    sweep_cmd.add_argument("--cluster", default="", metavar="ADDRESS", help=CLUSTER_HELP)
    sweep_cmd.add_argument("--figures", action="store_true", help="also draw each trial's figures")
    sweep_cmd.add_argument("--tensorboard", metavar="DIR",
                           help="also write each run's TensorBoard events, in DIR/trial-NNNN/MAP/VARIANT/run-K")
    sweep_cmd.add_argument("--no-report", action="store_true", help="skip the report at the end")
    sweep_cmd.set_defaults(func=cmd_sweep)
