"""adrl from Python: what a script imports to run things and get their results back.

    import adrl.api as adrl

    result = adrl.launch("launch/box_pushing.yaml", episodes=20)        # four ROS 2 processes
    result = adrl.launch("launch/box_pushing.yaml", in_process=True)    # the same run, no ROS
    print(result.summary["path_length"], result.recording)
    experiment = adrl.run_experiment("navigation", runs=2, episodes=200)
    for episode in adrl.open_log(result.recording).episodes(): ...

The CLI (``adrl launch``, ``adrl run``, ``adrl info``) is a thin layer over these
functions, so a script gets exactly what the commands produce: the same run
folder, the same summary and figures, the same recording.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .experiments.config import ExperimentConfig
from .json_files import read_json
from .names import EPISODES_FILE, RECORDING_FILE, SUMMARY_FILE
from .runtime.launch_config import LaunchConfig
from .worlds.environment import EpisodeMetrics

__all__ = ["ExperimentResult", "Log", "RunResult", "SweepResult", "launch", "load_launch", "open_log",
           "run_experiment", "sweep"]


@dataclass(frozen=True)
class RunResult:
    """One run's outputs: its folder and what is in it."""

    out: Path
    config: LaunchConfig
    episodes: list[EpisodeMetrics]
    """Per-episode metrics, as in episodes.csv."""
    summary: dict[str, Any]
    """summary.json: the final window's means and the totals."""
    recording: Path | None
    figures: list[Path]
    wall_time: float
    in_process: bool
    domain: int | None = None
    """The ROS domain the nodes used (None in-process)."""
    lost: dict[str, int] = field(default_factory=dict)
    """Per topic, messages published but not recorded (empty: none lost)."""
    restarts: list[Any] = field(default_factory=list)
    """The faults the run went on after (adrl.runtime.supervision.Restart), in order."""


@dataclass(frozen=True)
class ExperimentResult:
    out: Path
    config: ExperimentConfig
    summary: dict[str, Any]
    """summary.json: per map and variant, final-window means and 95% intervals over the runs."""
    episodes_csv: Path
    figures: list[Path]


@dataclass(frozen=True)
class SweepResult:
    out: Path
    rows: list[dict[str, Any]]
    """results.json: a row per trial, map, variant and run, with the run's final-window metrics."""
    report: Path
    """The report's folder: a figure per metric and swept key, iqm.csv and iqm.json."""


def sweep(file: str | Path, out: str | Path | None = None, *, workers: int | None = None, cluster: str = "",
          report: bool = True) -> SweepResult:
    """Every trial of a sweep file (adrl/experiments/sweep.py) into ``out``, then its report; a folder holding
    some of its trials already goes on from them."""
    from .experiments.sweep import SweepConfig, run_sweep
    from .experiments.sweep_report import REPORT, write_report

    folder = run_sweep(SweepConfig.load(file), Path(out) if out is not None else default_out("sweep"), workers,
                       cluster)
    if report:
        write_report(folder)
    return SweepResult(folder, read_json(folder / "results.json"), folder / REPORT)


def load_launch(path: str | Path) -> LaunchConfig:
    """A launch file, strictly validated (its folder's learner plugins become importable)."""
    return LaunchConfig.load(path)


def launch(config: LaunchConfig | str | Path, out: str | Path | None = None, *, in_process: bool = False,
           progress: Callable[[int, int, float], None] | None = None, config_dir: Path | None = None,
           foxglove: str = "", only: tuple[str, ...] = (), keys: tuple[str | Path, ...] = (),
           resume: bool = False, allow_other_version: bool = False, **overrides: Any) -> RunResult:
    """Run a launch file or config to the end, as nodes (default) or in this process, and return its outputs.

    ``overrides`` replace top-level fields (``episodes=20``, ``seed=3``, ``record=False``);
    ``config_dir`` (default: the launch file's folder) is put on the nodes' import path, for plugins.
    ``only`` (oracle, env, agent:ID) starts just those nodes, for one host of a multi-host run, with ``keys``,
    the key files of those parties (``adrl keys``; a full launch makes every party's in the run folder).
    ``foxglove`` ([HOST:]PORT) also serves the run live over the Foxglove WebSocket protocol (adrl/logs/live.py).
    ``resume`` goes on with the run in ``out`` from its last checkpoint (its launcher was killed); with
    ``allow_other_version`` also from one another version of adrl wrote (refused otherwise).
    Raises adrl.errors.AdrlError subclasses for bad input (before anything starts), RunStopped or NodeDied.
    """
    if config_dir is None and isinstance(config, (str, Path)):
        config_dir = Path(config).resolve().parent
    cfg = load_launch(config) if isinstance(config, (str, Path)) else config
    if overrides:
        cfg = dataclasses.replace(cfg, **overrides)
    folder = run_folder(cfg, out, in_process)
    cfg = dataclasses.replace(cfg, output=str(folder))
    if in_process:
        return _run_in_process(cfg, folder, foxglove)
    from .runtime.launcher import launch as launch_nodes

    result = launch_nodes(cfg, folder, config_dir=config_dir, progress=progress, only=only,
                          keys=tuple(Path(k) for k in keys),
                          env_overrides={"foxglove": foxglove} if foxglove else None, resume=resume,
                          allow_other_version=allow_other_version)
    if only and "env" not in only:
        return RunResult(folder, cfg, [], {}, None, [], result.wall_time, False, result.domain)
    collected = _collect(cfg, folder, result.wall_time, False, result.recording, result.domain, result.lost)
    return dataclasses.replace(collected, restarts=result.restarts)


def run_experiment(config: ExperimentConfig | str | Path, out: str | Path | None = None, *,
                   show_progress: bool = False, cluster: str = "", **overrides: Any) -> ExperimentResult:
    """Maps x variants x runs in-process: a preset name (navigation, box-pushing, box-pushing-n4), an
    experiment file, or a config; ``overrides`` replace fields (``runs=2, episodes=200``). ``cluster``: run
    them as Ray tasks ('ray' for a Ray on this machine, or an address; adrl/experiments/engines.py)."""
    from .experiments.config import PRESETS
    from .experiments.runner import run_experiment as run

    if isinstance(config, str) and config in PRESETS:
        cfg = PRESETS[config]()
    elif isinstance(config, (str, Path)):
        cfg = ExperimentConfig.load(config)
    else:
        cfg = config
    if overrides:
        cfg = ExperimentConfig.from_dict({**dataclasses.asdict(cfg), **overrides}, "run_experiment overrides")
    folder = run(cfg, Path(out) if out is not None else default_out("run"), show_progress=show_progress,
              cluster=cluster)
    return ExperimentResult(folder, cfg, read_json(folder / SUMMARY_FILE), folder / EPISODES_FILE,
                            sorted((folder / "figures").glob("*.png")))


class Log:
    """An MCAP recording of a run (distributed or in-process): its record, episodes and messages."""

    def __init__(self, path: str | Path) -> None:
        from .logs.reader import check_file, read_info

        self.path = Path(path)
        check_file(self.path)
        self.info = read_info(self.path)
        """Topics, types, counts, duration and the run record (``info.run``: configuration and seed)."""

    def episodes(self) -> list[EpisodeMetrics]:
        """Every episode's metrics, from the recorded episode summaries."""
        from .logs.reader import read_episodes

        return read_episodes(self.path)

    def messages(self, topics: set[str] | None = None) -> Iterator[tuple[str, int, Any]]:
        """(topic, log time in ns, decoded message) in log order, optionally only some topics."""
        from .logs.reader import iter_raw
        from .messages import Wire

        wire = Wire()
        for topic, type_name, log_time, _, data in iter_raw(self.path, topics):
            yield topic, log_time, wire.decode(data, type_name)

    def launch_config(self) -> LaunchConfig:
        """The recorded configuration, ready to run again (``launch(log.launch_config())``)."""
        return LaunchConfig.from_dict(self.info.run["launch"], f"{self.path} (run record)")


def open_log(path: str | Path) -> Log:
    return Log(path)


def default_out(name: str) -> Path:
    """runs/NAME-TIMESTAMP: where a run goes when no folder is given."""
    return Path("runs") / f"{name}-{time.strftime('%Y%m%d-%H%M%S')}"


def run_folder(config: LaunchConfig, out: str | Path | None = None, in_process: bool = False) -> Path:
    """A launch's folder: ``out``, else the config's ``output``, else runs/launch-… (runs/in-process-…)."""
    if out is not None:
        return Path(out)
    return Path(config.output) if config.output else default_out("in-process" if in_process else "launch")


def _run_in_process(config: LaunchConfig, out: Path, foxglove: str = "") -> RunResult:
    from .logs.in_process import record_in_process
    from .runtime.in_process import run_in_process
    from .runtime.preflight import check_run
    from .runtime.report import EpisodeTable

    check_run(config, out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    recording = out / RECORDING_FILE
    if config.record or foxglove:
        episodes = record_in_process(config, recording if config.record else None, foxglove)
    else:
        episodes = run_in_process(config)
    with EpisodeTable(out) as table:
        for metrics in episodes:
            table.append(metrics)
    return _collect(config, out, time.perf_counter() - started, True, recording if config.record else None)


def _collect(config: LaunchConfig, out: Path, wall_time: float, in_process: bool, recording: Path | None,
             domain: int | None = None, lost: dict[str, int] | None = None) -> RunResult:
    from .runtime.report import read_episode_table, summary_window, write_run_report

    summary = write_run_report(out, "+".join(a.learner for a in config.agents), config.world.map,
                               window=summary_window(config.episodes))
    return RunResult(out, config, read_episode_table(out / EPISODES_FILE), summary, recording,
                     sorted((out / "figures").glob("*.png")), wall_time, in_process, domain, lost or {})
