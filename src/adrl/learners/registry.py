"""Learner lookup: the paper's variants, the shipped extra learners, and plugins.

A learner spec is one of
    a variant name: sarsa, all-actions, sarsa-ad[@DELTA], jal, jal-ad[@DELTA]
    a shipped learner: independent (Sarsa on its own component), observer (never learns)
    a dotted path 'package.module:Class'
    the name of an entry point in the 'adrl.learners' group
Every learner class is built as ``cls(task, agent_index, config, cost, rng)`` and
implements the learner contract ``adrl.learners.contract.Learner`` (check it with ``check_learner``).
"""

from __future__ import annotations

import importlib
from collections.abc import Iterable, Sequence
from dataclasses import replace
from importlib.metadata import entry_points
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..maps import TileMap, resolve_map
from ..rng import RandomStream, agent_seeds, run_seed_of
from ..worlds.environment import Environment
from ..worlds.slip import GREEDY_ROLLOUTS, NO_SLIP, Slip
from ..worlds.tasks import Task
from .config import LearnerConfig
from .jal import CostFn, JointActionLearner
from .variants import VARIANT_HELP, VARIANTS, parse_spec, variant_config

ENTRY_POINT_GROUP = "adrl.learners"
SHIPPED: dict[str, str] = {
    "independent": "adrl.learners.independent:IndependentSarsa",
    "observer": "adrl.learners.observer:Observer",
}
SPEC_HELP = f"{VARIANT_HELP}, independent, observer, package.module:Class, or an '{ENTRY_POINT_GROUP}' entry point"


def load_class(spec: str) -> type:
    """The class named by 'package.module:Class' or by an entry point name."""
    if ":" in spec:
        module_name, _, attr = spec.partition(":")
        try:
            module = importlib.import_module(module_name)
        except ImportError as err:
            raise ConfigError(f"learner {spec!r}: cannot import module {module_name!r} ({err})") from err
        try:
            return getattr(module, attr)  # type: ignore[no-any-return]
        except AttributeError:
            raise ConfigError(f"learner {spec!r}: module {module_name!r} has no {attr!r}") from None
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name == spec:
            return ep.load()  # type: ignore[no-any-return]
    raise ConfigError(f"unknown learner {spec!r}; accepted are {SPEC_HELP}")


ENGINES = ("compiled", "reference")
"""'compiled': the compiled learners host the specs they implement (adrl/kernels/agent.py);
'reference': the readable classes host every spec. Both give the same numbers."""
ENGINE = "compiled"
"""The engine when none is named: ExperimentConfig and LaunchConfig (and from it every node) take it."""
RENAMED_ENGINES = {"fast": "compiled"}
"""Engine names of earlier versions, refused with their new name."""


def check_engine(engine: str) -> None:
    """ConfigError in one line unless ``engine`` is one of ENGINES."""
    if engine in ENGINES:
        return
    hint = f" ('{engine}' is now called {RENAMED_ENGINES[engine]!r})" if engine in RENAMED_ENGINES else ""
    raise ConfigError(f"engine={engine!r} is not accepted; use {' or '.join(repr(e) for e in ENGINES)}{hint}")


def build_learner(
    spec: str | type, task: Task, agent: int, base: LearnerConfig, cost: CostFn, rng: RandomStream,
    engine: str = "reference",
) -> Any:
    """One agent's learner from its spec (or from a class, for check_learner)."""
    if isinstance(spec, type):
        return spec(task, agent, replace(base), cost, rng)
    name = parse_spec(spec).name
    if engine == "compiled" and task.extent is not None:
        from .compiled import check_compiled, member, supports

        check_compiled(task)
        if supports(task, [spec]):
            from ..kernels.agent import CompiledLearner

            return CompiledLearner(task, member(agent, spec, base), cost, rng)
    if name in VARIANTS:
        return JointActionLearner(task, agent, variant_config(spec, base), cost, rng)
    cls = load_class(SHIPPED.get(spec, spec))
    return cls(task, agent, replace(base), cost, rng)


def plugin_imports(specs: Iterable[str]) -> list[str]:
    """What building ``specs`` would import that adrl does not ship, as a user should read it: "module 'm'" for
    'm:Class', "entry point 'e'" for an entry point's name (variants and shipped learners import nothing)."""
    found: list[str] = []
    for spec in specs:
        if parse_spec(spec).is_variant or spec in SHIPPED:
            continue
        what = f"module {spec.partition(':')[0]!r}" if ":" in spec else f"entry point {spec!r}"
        if what not in found:
            found.append(what)
    return found


def check_spec(spec: str) -> None:
    """Raise ConfigError now if a spec cannot be built later."""
    if parse_spec(spec).is_variant:
        variant_config(spec, LearnerConfig())
    else:
        load_class(SHIPPED.get(spec, spec))


def build_team(
    task: Task, members: Sequence[tuple[str | type, LearnerConfig]], cost: CostFn, streams: list[RandomStream],
    engine: str = "reference",
) -> list[Any]:
    """One learner per (spec, config), agent i getting stream i."""
    if len(members) != task.num_agents or len(streams) != task.num_agents:
        raise ConfigError(f"a team of {task.num_agents} needs as many learners and streams, "
                          f"got {len(members)} and {len(streams)}")
    return [build_learner(spec, task, i, config, cost, streams[i], engine) for i, (spec, config) in enumerate(members)]


def build_environment(tile_map: TileMap, task: Task, max_decisions: int, engine: str = "reference",
                      slip: Slip = NO_SLIP, seed: np.random.SeedSequence | None = None,
                      greedy_rollouts: int = GREEDY_ROLLOUTS) -> Environment:
    """The world of one run; ``engine`` 'compiled' hands it the compiled move the in-process kernel uses
    (adrl/kernels/move.py) where the task's module names compiled rules. Same numbers. Under a ``slip`` the
    environment draws from its own streams of the run's ``seed`` (adrl/worlds/slip.py)."""
    compiled_move = None
    if engine == "compiled":
        from ..kernels.move import CompiledMove
        from .compiled import check_compiled

        check_compiled(task)
        compiled_move = CompiledMove
    return Environment(tile_map, task, max_decisions, slip, seed, greedy_rollouts, compiled_move=compiled_move)


def build_team_run(
    task_kind: str, map_spec: str, max_decisions: int, members: Sequence[tuple[str | type, LearnerConfig]], seed: int,
    run: int,
    engine: str = "reference",
    slip: Slip = NO_SLIP,
    greedy_rollouts: int = GREEDY_ROLLOUTS,
) -> tuple[Environment, list[Any]]:
    """The environment and team of one run, seeded exactly as every runtime seeds them (docs/design.md, "Runs,
    seeds and stops"); ``engine`` 'compiled' hosts the learners the compiled learners implement on them (same
    numbers); ``slip`` (its model resolved) the noise of the run's decisions."""
    tile_map = resolve_map(map_spec)
    task = Task(task_kind, tile_map.goal, len(members), (tile_map.width, tile_map.height))  # type: ignore[arg-type]
    run_seed = run_seed_of(seed, run)
    env = build_environment(tile_map, task, max_decisions, engine, slip, run_seed, greedy_rollouts)
    streams = [RandomStream(s) for s in agent_seeds(run_seed, task.num_agents)]
    return env, build_team(task, members, env.oracle, streams, engine)
