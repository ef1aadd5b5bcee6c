"""Run maps x variants x runs in parallel and write a run folder.

Run folder layout:
    config.json     the resolved ExperimentConfig (``adrl run --config`` re-runs it)
    episodes.csv    long format: map, variant, run, episode, metrics...
    summary.json    final-window means and 95% CIs per map and variant
    resumed.json    after ``--resume``: the episode each job continued from (0: started over)
    paths.json      the greedy path of run 0 of each map and variant
    figures/*.png   learning curves and maps with greedy paths
With ``loggers.tensorboard``, each run's TensorBoard event files too, in that folder
(adrl/experiments/tensorboard.py).
"""

from __future__ import annotations

import csv
import io
import shutil
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tqdm import tqdm

from ..continuous.readable_run import ReadableRun
from ..continuous.run import ContinuousKernel
from ..continuous.tasks import TEAM_TASK
from ..continuous.team_learner import ReadableTeam
from ..continuous.team_run import ContinuousTeam
from ..geometry import State
from ..json_files import write_json
from ..kernels.navigation_run import NavigationKernel
from ..kernels.team_run import TeamKernel
from ..learners.compiled import check_compiled, member, supports
from ..learners.registry import build_team_run
from ..learners.variants import variant_config
from ..maps import resolve_map
from ..names import EPISODES_FILE, RESUMED_FILE, SUMMARY_FILE
from ..protocol.episode import run_episode
from ..rng import agent_seeds, run_seed_of
from ..worlds.environment import METRIC_FIELDS, Environment
from ..worlds.greedy import greedy_due, roll_out
from ..worlds.tasks import Task
from .checkpoints import FOLDER as CHECKPOINTS, CheckpointStore
from .config import ExperimentConfig
from .engines import SerialEngine, open_engine
from .jobs import Job, JobResult, jobs_of


def build_run(config: ExperimentConfig, map_spec: str, variant: str, run: int) -> tuple[Environment, list[Any]]:
    """One run of an experiment: every agent hosts the same variant."""
    return build_team_run(config.task, map_spec, config.max_decisions,
                          [(variant, config.learner)] * config.num_agents, config.seed, run,
                          slip=config.slip, greedy_rollouts=config.greedy_rollouts)


def greedy_path(env: Environment, agents: list[Any]) -> list[State]:
    """The team's greedy rollout from the start (adrl/worlds/greedy.py), without learning."""
    return roll_out(env.tile_map.start, env.tile_map.goal, env.max_decisions,
                    lambda state: tuple(agent.greedy_component(state) for agent in agents), env.transition).path


def uses_compiled_kernel(config: ExperimentConfig) -> bool:
    """True when the runs go to a compiled kernel (navigation's, the team kernel: n <= 6), or to a continuous task's
    run, compiled or readable, which has the kernels' interface."""
    if config.continuous:
        return True
    if config.engine != "compiled":
        return False
    task = Task(config.task, (0, 0), config.num_agents)  # type: ignore[arg-type]
    check_compiled(task)
    return supports(task, config.variants)


def compiled_kernel(config: ExperimentConfig, job: Job) -> (NavigationKernel | TeamKernel | ContinuousKernel | ReadableRun
                                                            | ContinuousTeam | ReadableTeam):
    """The compiled run of one job, seeded as the reference's (build_run) is: navigation's own kernel for a
    run whose learners take the noise options at their defaults, else the team kernel (a team of one); a continuous
    task's run (adrl/continuous/run.py, the team's team_run.py, or their readable twins for ``engine: reference``),
    seeded the same way."""
    run_seed = run_seed_of(config.seed, job.run)
    tile_map = resolve_map(job.map_spec)
    if config.task == TEAM_TASK:
        team_class = ContinuousTeam if config.engine == "compiled" else ReadableTeam
        return team_class(config.world.plane(tile_map), variant_config(job.variant, config.learner),
                          config.max_decisions, agent_seeds(run_seed, config.num_agents), config.episodes,
                          config.greedy_every)
    if config.continuous:
        run_class = ContinuousKernel if config.engine == "compiled" else ReadableRun
        return run_class(config.world.plane(tile_map), variant_config(job.variant, config.learner),
                         config.max_decisions, agent_seeds(run_seed, 1)[0], config.episodes, config.greedy_every)
    members = [member(i, job.variant, config.learner) for i in range(config.num_agents)]
    if config.task == "navigation" and not (members[0].window_intended or members[0].success_weighted):
        return NavigationKernel(tile_map, members[0], config.max_decisions, agent_seeds(run_seed, 1)[0],
                                config.episodes, config.greedy_every, config.slip, run_seed, config.greedy_rollouts)
    task = Task(config.task, tile_map.goal, config.num_agents)  # type: ignore[arg-type]
    return TeamKernel(tile_map, task, members, config.max_decisions, agent_seeds(run_seed, config.num_agents),
                      config.episodes, config.greedy_every, config.slip, run_seed, config.greedy_rollouts)


def compile_kernels(config: ExperimentConfig) -> None:
    """Run the experiment's compiled kernel for one episode here, before any worker starts: a cold cache
    is then compiled and written once, and every worker loads it (numba's cache, one per machine)."""
    if uses_compiled_kernel(config):
        compiled_kernel(config, jobs_of(config)[0]).advance(1)


CHUNK = {"kernel": 500, "reference": 20}
"""Episodes between looks at the clock for a checkpoint (adrl/experiments/checkpoints.py)."""


def run_job(args: tuple[ExperimentConfig, Job, CheckpointStore | None]) -> JobResult:
    """One run to its end; with a checkpoint store, from its last checkpoint, saving one at the first
    episode boundary ``checkpoint_period`` seconds after the last (the state is saved whole, so the rows
    are those of an unbroken run). A run that never reached a checkpoint leaves none: it is re-run."""
    config, job, store = args
    saved = store.load(job) if store is not None else None
    if saved is not None and saved.finished:
        return JobResult(job, saved.payload["rows"], saved.payload["path"], saved.episodes)
    rows: list[tuple[Any, ...]] = list(saved.payload["rows"]) if saved is not None else []
    advance: Callable[[int], list[tuple[Any, ...]]]
    if uses_compiled_kernel(config):
        kernel = compiled_kernel(config, job)
        if saved is not None:
            kernel.restore(saved.payload["kernel"])
        advance, snapshot, greedy = kernel.advance, lambda: {"kernel": kernel.state()}, kernel.greedy_path
        chunk = CHUNK["kernel" if config.engine == "compiled" else "reference"]
    else:
        chunk = CHUNK["reference"]
        env, agents = saved.payload["team"] if saved is not None else build_run(config, job.map_spec, job.variant,
                                                                                job.run)

        def advance(n: int) -> list[tuple[Any, ...]]:
            return [tuple(getattr(m, name) for name in METRIC_FIELDS) for m in (
                run_episode(env, agents, greedy=greedy_due(env.episode + 1, config.episodes, config.greedy_every))
                for _ in range(n))]

        def snapshot() -> dict[str, Any]:
            return {"team": (env, agents)}

        def greedy() -> list[State]:
            return greedy_path(env, agents)

    period = config.checkpoint_period if store is not None else 0.0
    if not period:
        chunk = config.episodes
    saved_at, checkpointed = time.monotonic(), saved is not None
    while len(rows) < config.episodes:
        rows += advance(min(chunk, config.episodes - len(rows)))
        if period and len(rows) < config.episodes and time.monotonic() - saved_at >= period:
            store.save(job, len(rows), False, {"rows": rows, **snapshot()})  # type: ignore[union-attr]
            saved_at, checkpointed = time.monotonic(), True
    path = greedy() if job.run == 0 else []
    if period and (checkpointed or time.monotonic() - saved_at >= period):
        store.save(job, len(rows), True, {"rows": rows, "path": path})  # type: ignore[union-attr]
    return JobResult(job, rows, path, saved.episodes if saved is not None else 0)


def run_jobs(
    config: ExperimentConfig, progress: Callable[[JobResult], None] | None = None,
    store: CheckpointStore | None = None, cluster: str = "",
) -> list[JobResult]:
    """All jobs of an experiment, in a fixed order whatever the parallelism or the engine."""
    out: list[list[JobResult]] = []
    run_plan([(config, store)], config.workers, lambda _, results: out.append(results), progress, cluster)
    return out[0]


def run_plan(
    plan: list[tuple[ExperimentConfig, CheckpointStore | None]], workers: int,
    finished: Callable[[int, list[JobResult]], None], progress: Callable[[JobResult], None] | None = None,
    cluster: str = "",
) -> None:
    """The jobs of several experiments in one pool of ``workers`` processes, or as Ray tasks on ``cluster``
    (adrl/experiments/engines.py; a study of many small experiments pays the pool's start once):
    ``finished(i, results)`` gets experiment i's results, in its fixed order, as soon as its last job is in,
    so only the experiments under way are held in memory."""
    args = [(config, job, store) for config, store in plan for job in jobs_of(config)]
    owner = [i for i, (config, _) in enumerate(plan) for _ in jobs_of(config)]
    pending = [len(jobs_of(config)) for config, _ in plan]
    gathered: list[dict[Job, JobResult]] = [{} for _ in plan]

    def take(index: int, result: JobResult) -> None:
        gathered[index][result.job] = result
        if progress:
            progress(result)
        pending[index] -= 1
        if not pending[index]:
            results, gathered[index] = gathered[index], {}
            finished(index, [results[job] for job in jobs_of(plan[index][0])])

    with open_engine(cluster, workers, len(args)) as engine:
        if not isinstance(engine, SerialEngine):
            for config, _ in {c.to_json(): (c, s) for c, s in plan}.values():
                compile_kernels(config)
        for index, result in engine.map_unordered(_run_owned, list(zip(owner, args, strict=True))):
            take(index, result)


def _run_owned(item: tuple[int, tuple[ExperimentConfig, Job, CheckpointStore | None]]) -> tuple[int, JobResult]:
    return item[0], run_job(item[1])


def episodes_csv(results: list[JobResult]) -> str:
    """The long-format table; floats in repr form so equal runs give equal bytes."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(("map", "variant", "run", *METRIC_FIELDS))
    for result in results:
        prefix = (result.job.map_spec, result.job.variant, result.job.run)
        writer.writerows(prefix + tuple(int(v) if isinstance(v, bool) else v for v in row) for row in result.rows)
    return out.getvalue()


def resumed_record(results: list[JobResult]) -> dict[str, Any]:
    """What a resume continued from, job by job: the record that tells a resumed run from one started over
    (the rows of both are the same bytes, by design)."""
    jobs = [{"map": r.job.map_spec, "variant": r.job.variant, "run": r.job.run, "from_episode": r.resumed_from}
            for r in results]
    return {"continued": sum(1 for j in jobs if j["from_episode"]), "started_over": sum(1 for j in jobs if not j["from_episode"]),
            "jobs": jobs}


def run_experiment(config: ExperimentConfig, out_dir: Path, show_progress: bool = True, figures: bool = True,
                   resume: bool = False, allow_other_version: bool = False, cluster: str = "") -> Path:
    """Run everything (on ``cluster`` when given: engines.open_engine), write the run folder, return its path.
    With ``resume``, the folder's runs go on from
    their checkpoints (finished ones are kept; with ``allow_other_version`` also those another version of adrl
    wrote); the checkpoints are removed once the outputs are written."""
    if config.loggers.tensorboard:
        from .tensorboard import check_logdir

        check_logdir(config.loggers.tensorboard)
    store = start_run_folder(config, out_dir, resume, allow_other_version)
    with tqdm(total=len(jobs_of(config)), unit="run", disable=not show_progress, desc="runs", smoothing=0.1) as bar:
        results = run_jobs(config, progress=lambda _: bar.update(), store=store, cluster=cluster)
    write_run_folder(config, out_dir, results, figures, resume)
    shutil.rmtree(out_dir / CHECKPOINTS, ignore_errors=True)
    return out_dir


def start_run_folder(config: ExperimentConfig, out_dir: Path, resume: bool = False,
                     allow_other_version: bool = False) -> CheckpointStore | None:
    """A run folder's config.json, and its runs' checkpoint store (None without checkpoints): a fresh run never
    continues an old one's checkpoints; a resumed one keeps them."""
    out_dir.mkdir(parents=True, exist_ok=True)
    config_json = config.to_json()
    if not resume:
        (out_dir / "config.json").write_text(config_json + "\n")
        shutil.rmtree(out_dir / CHECKPOINTS, ignore_errors=True)
    return CheckpointStore(out_dir, config_json, allow_other_version) if config.checkpoint_period else None


def write_run_folder(config: ExperimentConfig, out_dir: Path, results: list[JobResult], figures: bool = True,
                     resume: bool = False) -> None:
    """What a run folder holds beside config.json (the module's docstring), from the runs' results."""
    from .summary import summarise

    (out_dir / EPISODES_FILE).write_text(episodes_csv(results))
    if resume:
        write_json(out_dir / RESUMED_FILE, resumed_record(results), indent=1)
    write_json(out_dir / SUMMARY_FILE, summarise(config, results), sort_keys=True)
    paths = {f"{r.job.map_spec}/{r.job.variant}": [list(s) for s in r.greedy_path] for r in results if r.job.run == 0}
    write_json(out_dir / "paths.json", paths, indent=1, sort_keys=True)
    if config.loggers.tensorboard:
        from .tensorboard import write_finished_runs

        write_finished_runs(config.loggers.tensorboard, results, config.to_json())
    if figures:
        from .figures import write_figures

        write_figures(config, results, out_dir / "figures")
