"""A sweep file read and checked: its base experiment, what it varies (a grid, or a search space of
distributions), what it optimises, and each trial's experiment (the sweep's run: sweep.py; docs/design.md,
"Sweeps")."""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from ..errors import ConfigError
from ..json_files import dumps
from ..rng import ROOT_SEED
from ..validation import STRICT, parse, read_yaml
from .config import PRESETS, SECTIONS, ExperimentConfig
from .summary import FINAL_METRICS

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
