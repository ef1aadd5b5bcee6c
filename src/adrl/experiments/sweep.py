"""Sweeps: one experiment at many settings (a grid, a random search or an Optuna search) times its runs.

A sweep file names a base experiment and what to vary; every setting is a *trial*, run as an ordinary
experiment into ``DIR/trials/NNNN/`` (a run folder: ``adrl run --config`` re-runs any one). All trials' runs
share one process pool or one Ray cluster (engines.py). ``DIR/results.csv`` and ``results.json`` hold one row
per (trial, map, variant, run) with the run's final-window metrics. A stopped sweep goes on where it stopped:
finished trials are read back, the others continue from their checkpoints; a search's trial i is drawn from a
sampler seeded by (seed, i) given the trials before it, so a resumed search asks what an unbroken one would.
docs/design.md, "Sweeps".
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any, cast

import numpy as np

from ..errors import ConfigError
from ..json_files import read_json, write_json
from .config import ExperimentConfig
from .jobs import JobResult, jobs_of
from .studies import FINALS_FILE  # a trial's folder holds its runs' final-window values, and is marked done, as a study's
from .summary import FINAL_METRICS, run_finals
from .sweep_spec import (  # the spec, re-exported: a sweep is read and run from here
    DIRECTIONS,
    LIST_KEYS,
    MAXIMIZED,
    RESULTS,
    SWEEP_FILE,
    TRIALS,
    Direction,
    Distribution,
    Optimize,
    Search,
    SweepConfig,
    _plain,
)
from .tables import write_table

__all__ = ["DIRECTIONS", "FINALS_FILE", "LIST_KEYS", "MAXIMIZED", "RESULTS", "SWEEP_FILE", "TRIALS",
           "Direction", "Distribution", "Optimize", "Search", "SweepConfig", "Trials", "best_trial",
           "objective", "resolved", "result_rows", "run_sweep", "total_runs", "trial_folder"]


def trial_folder(out: Path, trial: int) -> Path:
    return out / TRIALS / f"{trial:04d}"


def result_rows(trial: int, params: dict[str, Any], config: ExperimentConfig,
                finals: dict[str, Any]) -> list[dict[str, Any]]:
    """A trial's rows of the results table: its settings, then per map, variant and run the final-window
    metrics (empty where a run has none)."""
    rows = []
    for map_spec, variants in finals.items():
        for variant, metrics in variants.items():
            for run in range(config.runs):
                row: dict[str, Any] = {"trial": trial, **{k: _cell(v) for k, v in params.items()}, "map": map_spec,
                                       "variant": variant, "run": run}
                row.update({m: metrics[m][run] for m in FINAL_METRICS})
                rows.append(row)
    return rows


def _cell(value: Any) -> Any:
    return " ".join(value) if isinstance(value, (list, tuple)) else value


def objective(finals: dict[str, Any], metric: str) -> float:
    """A trial's score: the metric's mean over every run, map and variant that has a value."""
    values = [v for variants in finals.values() for metrics in variants.values() for v in metrics[metric]
              if v is not None]
    return float(np.mean(values)) if values else math.nan


class Trials:
    """The trials of a sweep folder so far: their settings and finals, read back from their folders."""

    def __init__(self, sweep: SweepConfig, out: Path) -> None:
        self.sweep, self.out = sweep, out
        self.done: dict[int, tuple[dict[str, Any], dict[str, Any]]] = {}
        for folder in sorted((out / TRIALS).glob("[0-9]" * 4)):
            if (folder / FINALS_FILE).is_file():
                record = read_json(folder / FINALS_FILE)
                self.done[int(folder.name)] = (record["params"], record["finals"])

    def record(self, trial: int, params: dict[str, Any], config: ExperimentConfig, results: list[JobResult],
               figures: bool) -> None:
        from .runner import write_run_folder

        folder = trial_folder(self.out, trial)
        write_run_folder(config, folder, results, figures)
        finals = run_finals(config, results)
        write_json(folder / FINALS_FILE, {"params": {k: _plain(v) for k, v in params.items()}, "finals": finals})
        self.done[trial] = (params, finals)

    def rows(self) -> list[dict[str, Any]]:
        out = []
        for trial in sorted(self.done):
            params, finals = self.done[trial]
            rows = result_rows(trial, params, self.sweep.trial_config(params, trial), finals)
            if self.sweep.optimize is not None:
                score = objective(finals, self.sweep.optimize.metric)
                for row in rows:
                    row["objective"] = score
            out += rows
        return out


def resolved(sweep: SweepConfig) -> SweepConfig:
    """The sweep with its base written out (no preset name or file left to look up): what its folder records,
    so the folder alone re-runs, resumes or reports it."""
    return dataclasses.replace(sweep, base="", experiment=dataclasses.asdict(sweep.base_config()))


def run_sweep(sweep: SweepConfig, out: Path, workers: int | None = None, cluster: str = "", figures: bool = False,
              progress: Callable[[int], None] | None = None) -> Path:
    """Every trial of a sweep into ``out`` (those already there are kept), then the results table; returns the
    folder. ``workers`` overrides the base experiment's; ``progress(n)`` is told of each finished run."""
    sweep = resolved(sweep)
    out.mkdir(parents=True, exist_ok=True)
    recorded = out / SWEEP_FILE
    if recorded.exists() and recorded.read_text().strip() != sweep.to_json():
        raise ConfigError(f"{out} holds another sweep ({SWEEP_FILE} differs); pass a new --out or the same file")
    recorded.write_text(sweep.to_json() + "\n")
    trials = Trials(sweep, out)
    pool = workers or sweep.base_config().workers
    if sweep.search is not None:
        _search(sweep, trials, pool, cluster, figures, progress)
    else:
        todo = [(i, p) for i, p in enumerate(sweep.grid_points()) if i not in trials.done]
        _run_trials(todo, sweep, trials, pool, cluster, figures, progress)
    rows = trials.rows()
    write_table(out / f"{RESULTS}.csv", rows)
    write_json(out / f"{RESULTS}.json", rows)
    if sweep.optimize is not None:
        write_json(out / "best.json", best_trial(sweep, trials))
    return out


def _run_trials(todo: list[tuple[int, dict[str, Any]]], sweep: SweepConfig, trials: Trials, workers: int,
                cluster: str, figures: bool, progress: Callable[[int], None] | None) -> None:
    """Trials whose settings are known, all their runs in one pool."""
    from .runner import run_plan, start_run_folder

    if not todo:
        return
    configs = [sweep.trial_config(params, trial) for trial, params in todo]
    plan = [(config, start_run_folder(config, trial_folder(trials.out, trial),
                                      resume=_started(trial_folder(trials.out, trial), config)))
            for (trial, _), config in zip(todo, configs, strict=True)]

    def finished(k: int, results: list[JobResult]) -> None:
        trial, params = todo[k]
        trials.record(trial, params, configs[k], results, figures)

    run_plan(plan, workers, finished, (lambda _: progress(1)) if progress else None, cluster)


def _started(folder: Path, config: ExperimentConfig) -> bool:
    """A trial folder a stopped sweep began with this very experiment: its checkpoints go on."""
    config_file = folder / "config.json"
    return config_file.is_file() and config_file.read_text().strip() == config.to_json()


def _search(sweep: SweepConfig, trials: Trials, workers: int, cluster: str, figures: bool,
            progress: Callable[[int], None] | None) -> None:
    """Random search, or Optuna's TPE with ``optimize``: trial i is asked of a sampler seeded by (seed, i) that
    has been told trials 0..i-1, so the settings depend on the seed and the results so far, never on timing.
    A random search's trials need no results first, so all of them share one pool."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    assert sweep.search is not None
    search, goal = sweep.search, sweep.optimize
    space = {key: dist.optuna() for key, dist in search.space.items()}
    study = optuna.create_study(direction=cast(Direction, goal.resolved_direction if goal else "minimize"))
    drawn: list[tuple[int, dict[str, Any]]] = []
    for trial in range(search.trials):
        seed = int(np.random.SeedSequence([search.seed, trial]).generate_state(1)[0])
        study.sampler = optuna.samplers.TPESampler(seed=seed) if goal else optuna.samplers.RandomSampler(seed=seed)
        asked = study.ask(space)
        params = {key: asked.params[key] for key in space}
        if trial in trials.done and trials.done[trial][0] != {k: _plain(v) for k, v in params.items()}:
            raise ConfigError(f"{trials.out}: trial {trial} was run with other settings than this sweep asks; "
                              "pass a new --out")
        if goal is None:
            study.tell(asked, 0.0)
            drawn += [] if trial in trials.done else [(trial, params)]
            continue
        if trial not in trials.done:
            _run_trials([(trial, params)], sweep, trials, workers, cluster, figures, progress)
        score = objective(trials.done[trial][1], goal.metric)
        study.tell(asked, score if math.isfinite(score) else None,
                   state=None if math.isfinite(score) else optuna.trial.TrialState.FAIL)
    _run_trials(drawn, sweep, trials, workers, cluster, figures, progress)


def best_trial(sweep: SweepConfig, trials: Trials) -> dict[str, Any]:
    """The optimized sweep's best trial: its number, settings and score."""
    assert sweep.optimize is not None
    scores = {t: objective(finals, sweep.optimize.metric) for t, (_, finals) in trials.done.items()}
    finite = {t: s for t, s in scores.items() if math.isfinite(s)}
    if not finite:
        return {"trial": None, "why_trial_null": "no trial had a value of the metric"}
    pick = min if sweep.optimize.resolved_direction == "minimize" else max
    trial = pick(finite, key=lambda t: (finite[t], t))
    return {"trial": trial, "metric": sweep.optimize.metric, "direction": sweep.optimize.resolved_direction,
            "value": finite[trial], "params": {k: _plain(v) for k, v in trials.done[trial][0].items()},
            "folder": f"{TRIALS}/{trial:04d}"}


def total_runs(sweep: SweepConfig) -> int:
    """Runs of every trial (the progress bar's total; a search that draws the maps or variants is counted with
    the base's)."""
    if sweep.search is not None:
        return sweep.search.trials * len(jobs_of(sweep.base_config()))
    return sum(len(jobs_of(sweep.trial_config(p, i))) for i, p in enumerate(sweep.grid_points()))
