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
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, cast

import numpy as np

from ..errors import ConfigError
from ..json_files import dumps, read_json, write_json
from ..rng import ROOT_SEED
from ..validation import STRICT, parse, read_yaml
from .config import PRESETS, SECTIONS, ExperimentConfig
from .jobs import JobResult, jobs_of
from .studies import FINALS_FILE  # a trial's folder holds its runs' final-window values, and is marked done, as a study's
from .summary import FINAL_METRICS, run_finals
from .tables import write_table

SWEEP_FILE = "sweep.json"
"""The resolved sweep, in its folder: what ``adrl sweep --resume DIR`` and ``--report DIR`` read."""
RESULTS = "results"
"""results.csv and results.json: a row per trial, map, variant and run."""
TRIALS = "trials"
Direction = Literal["minimize", "maximize"]
DIRECTIONS: tuple[Direction, ...] = ("minimize", "maximize")
MAXIMIZED = ("greedy_success",)
"""Metrics where more is better; for every other one of FINAL_METRICS less is."""
LIST_KEYS = ("maps", "variants")
"""Experiment keys holding a list: a swept value may be a list, or names separated by spaces ("g1 g2")."""


@dataclass(frozen=True)
class Distribution:
    """Where a search draws one key from: a range (``low``..``high``, ``log`` for a log scale, ``integer`` for
    whole numbers) or a list of ``choices``."""

    __pydantic_config__ = STRICT

    low: float | None = None
    high: float | None = None
    log: bool = False
    integer: bool = False
    choices: tuple[Any, ...] = ()

    def check(self, key: str) -> None:
        """ConfigError in one line for an empty or malformed distribution."""
        ranged = self.low is not None or self.high is not None
        for choice in self.choices:
            if not isinstance(choice, (bool, int, float, str)) and not (
                    isinstance(choice, (list, tuple)) and all(isinstance(c, str) for c in choice)):
                raise ConfigError(f"search.space.{key}: choice {choice!r} is not accepted; accepted are numbers, "
                                  "strings, true/false and lists of names")
        if self.choices and ranged:
            raise ConfigError(f"search.space.{key}: give choices or low/high, not both")
        if not self.choices and not ranged:
            raise ConfigError(f"search.space.{key}: empty distribution; accepted are {{low, high[, log, integer]}} "
                              "or {choices: [...]}")
        if ranged:
            if self.low is None or self.high is None or not self.low < self.high:
                raise ConfigError(f"search.space.{key}: low={self.low!r}, high={self.high!r} is an empty range; "
                                  "accepted is low < high")
            if self.log and self.low <= 0:
                raise ConfigError(f"search.space.{key}: log=true needs low > 0, got low={self.low!r}")
            if self.integer and (self.low != int(self.low) or self.high != int(self.high)):
                raise ConfigError(f"search.space.{key}: integer=true needs whole low and high, got "
                                  f"{self.low!r}..{self.high!r}")

    def optuna(self) -> Any:
        """The Optuna distribution this is."""
        import optuna.distributions as d

        if self.choices:
            return d.CategoricalDistribution([_scalar(c) for c in self.choices])
        assert self.low is not None and self.high is not None
        if self.integer:
            return d.IntDistribution(int(self.low), int(self.high), log=self.log)
        return d.FloatDistribution(self.low, self.high, log=self.log)


@dataclass(frozen=True)
class Search:
    """``trials`` settings drawn from ``space``: at random, or by Optuna's TPE with ``optimize``."""

    __pydantic_config__ = STRICT

    space: dict[str, Distribution] = field(default_factory=dict)
    trials: int = 20
    seed: int = ROOT_SEED


@dataclass(frozen=True)
class Optimize:
    """Search for the setting that minimizes (or maximizes) a metric's mean over every run of a trial."""

    __pydantic_config__ = STRICT

    metric: str = "path_length"
    direction: str = ""
    """minimize or maximize; empty: maximize greedy_success, minimize the others."""

    @property
    def resolved_direction(self) -> str:
        return self.direction or ("maximize" if self.metric in MAXIMIZED else "minimize")


@dataclass(frozen=True)
class SweepConfig:
    """A sweep file: the base experiment and what to vary."""

    __pydantic_config__ = STRICT

    base: str = ""
    """A preset (navigation, box-pushing) or an experiment file; empty: ExperimentConfig's defaults."""
    experiment: dict[str, Any] = field(default_factory=dict)
    """Experiment keys over the base (runs, episodes, maps, learner: {...}, ...)."""
    grid: dict[str, tuple[Any, ...]] = field(default_factory=dict)
    """Key -> values: every combination is a trial, in the file's order (the last key varies fastest)."""
    search: Search | None = None
    optimize: Optimize | None = None

    def __post_init__(self) -> None:
        if bool(self.grid) == (self.search is not None):
            raise ConfigError("a sweep has a grid or a search (not both, not neither)")
        if self.base and self.base not in PRESETS and not Path(self.base).is_file():
            raise ConfigError(f"base={self.base!r} is neither a preset ({', '.join(PRESETS)}) nor an experiment file")
        for key, values in self.grid.items():
            _check_key(key, "grid")
            if not values:
                raise ConfigError(f"grid.{key}: empty list of values; give at least one")
        if self.search is not None:
            if not self.search.space:
                raise ConfigError("search.space is empty; give at least one key to draw")
            if not isinstance(self.search.trials, int) or self.search.trials < 1:
                raise ConfigError(f"search.trials={self.search.trials!r} must be a whole number >= 1")
            for key, dist in self.search.space.items():
                _check_key(key, "search.space")
                dist.check(key)
        if self.optimize is not None:
            if self.search is None:
                raise ConfigError("optimize needs a search: {space: ...} to search in (a grid is run whole)")
            if self.optimize.metric not in FINAL_METRICS:
                raise ConfigError(f"optimize.metric={self.optimize.metric!r} is unknown; accepted are "
                                  f"{', '.join(FINAL_METRICS)}")
            if self.optimize.direction not in ("", *DIRECTIONS):
                raise ConfigError(f"optimize.direction={self.optimize.direction!r}; accepted are "
                                  f"{', '.join(DIRECTIONS)}")
        self.base_config()
        for trial, params in enumerate(self.grid_points()):
            self.trial_config(params, trial)
        for key, dist in (self.search.space.items() if self.search else ()):  # each end and choice, refused now
            for value in dist.choices or (dist.low, dist.high):  # rather than trials into the search
                self.trial_config({key: int(value) if dist.integer else _scalar(value)}, 0)

    def with_experiment(self, **keys: Any) -> SweepConfig:
        """The same sweep with experiment keys set over its own (``loggers={"tensorboard": DIR}``)."""
        return dataclasses.replace(self, experiment=_merged(self.experiment, keys))

    @property
    def swept(self) -> tuple[str, ...]:
        return tuple(self.grid) if self.grid else tuple(self.search.space) if self.search else ()

    def base_config(self) -> ExperimentConfig:
        if self.base in PRESETS:
            start = PRESETS[self.base]()
        elif self.base:
            start = ExperimentConfig.load(self.base)
        else:
            start = ExperimentConfig()
        return ExperimentConfig.from_dict(_merged(dataclasses.asdict(start), self.experiment), "sweep experiment")

    def trial_config(self, params: dict[str, Any], trial: int) -> ExperimentConfig:
        """The experiment of one trial: the base with its settings; refused in one line naming them."""
        data = dataclasses.asdict(self.base_config())
        for key, value in params.items():
            _set(data, key, value)
        if data["loggers"]["tensorboard"]:  # a folder per trial: the trials' runs share map, variant and run
            data["loggers"] = {**data["loggers"],
                               "tensorboard": str(Path(data["loggers"]["tensorboard"]) / f"trial-{trial:04d}")}
        shown = ", ".join(f"{k}={v!r}" for k, v in params.items())
        return ExperimentConfig.from_dict(data, f"sweep trial {trial} ({shown})")

    def grid_points(self) -> list[dict[str, Any]]:
        keys = list(self.grid)
        return [dict(zip(keys, values, strict=True)) for values in itertools.product(*self.grid.values())]

    def to_json(self) -> str:
        return dumps(dataclasses.asdict(self), indent=2, sort_keys=True)

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "sweep") -> SweepConfig:
        """Strictly typed (adrl.validation): unknown keys, wrong types and out-of-range values are refused."""
        return parse(cls, data, source)

    @classmethod
    def load(cls, path: str | Path) -> SweepConfig:
        return cls.from_dict(read_yaml(path, "sweep file"), str(path))


def _check_key(key: str, where: str) -> None:
    """A swept key must be an experiment key (dotted into its sections: learner.delta, world.slip)."""
    head, _, rest = key.partition(".")
    fields = [f.name for f in dataclasses.fields(ExperimentConfig)]
    if head not in fields or (rest and head not in SECTIONS) or (head in SECTIONS and not rest):
        raise ConfigError(f"{where}: unknown key {key!r}; accepted are experiment keys "
                          f"({', '.join(n for n in fields if n not in SECTIONS)}) and "
                          f"{', '.join(f'{s}.KEY' for s in SECTIONS)}")
    if rest:
        inner = {f.name for f in dataclasses.fields(SECTIONS[head])}
        if rest not in inner:
            raise ConfigError(f"{where}: unknown key {key!r}; accepted in {head} are {', '.join(sorted(inner))}")


def _set(data: dict[str, Any], key: str, value: Any) -> None:
    head, _, rest = key.partition(".")
    if rest:
        data[head] = {**data[head], rest: value}
    else:
        data[head] = value.split() if head in LIST_KEYS and isinstance(value, str) else value


def _merged(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in over.items():
        out[key] = _merged(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def _scalar(value: Any) -> Any:
    """Optuna's choices are numbers, strings or booleans: a list of names (maps: [g1, g2]) is the names with
    spaces between ("g1 g2"), which LIST_KEYS read back as the list."""
    return " ".join(value) if isinstance(value, (list, tuple)) else value


def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


# --- running -----------------------------------------------------------------------------------------------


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
