"""Which learners the compiled engine hosts, and what it takes of each (adrl/kernels/tables.py, ``Member``).

The compiled kernels know no learner specs or configurations (they sit below this layer); this module
turns a spec and its LearnerConfig into the kernels' named ``Member`` record, and says when the
compiled engine can host a team at all.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..kernels.rules import rules_of
from ..kernels.tables import DISCOVERY_MODES, INDEPENDENT, JAL, MAX_AGENTS, Member
from ..worlds.tasks import Task
from .config import LearnerConfig
from .variants import VARIANTS, parse_spec, variant_config

KINDS = {**{name: JAL for name in VARIANTS}, "independent": INDEPENDENT}
"""The learner specs the compiled learners implement: every variant (JointActionLearner with a discovery
mode, which comes with its config) and independent Sarsa."""


def supports(task: Task, specs: Sequence[str]) -> bool:
    """True when the compiled learners can host this team (otherwise the reference learners do)."""
    return (task.rules.compiled is not None and 1 <= task.num_agents <= MAX_AGENTS
            and all(parse_spec(spec).name in KINDS for spec in specs))


def check_compiled(task: Task) -> None:
    """Refuse in one line, naming the task, to run a task whose module names no compiled rules on the
    compiled engine (adrl/kernels/rules.py, ``rules_of``)."""
    rules_of(task)


def member(agent: int, spec: str, config: LearnerConfig) -> Member:
    """The kernels' record of one learner: its kind, and its configuration by name (a variant's own settings
    applied, as the reference builds it: adrl/learners/variants.py)."""
    name = parse_spec(spec).name
    if name in VARIANTS:
        config = variant_config(spec, config)
    return Member(agent=agent, kind=KINDS[name], discovery=DISCOVERY_MODES[config.discovery], alpha=config.alpha,
                  gamma=config.gamma, epsilon=config.epsilon, delta=config.delta, q_backup=config.q_init == "backup",
                  test_final_window=config.test_final_window, window_intended=config.window_states == "intended",
                  success_weighted=config.success_weighted)
