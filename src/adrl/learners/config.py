"""Learner configuration: one frozen dataclass, the single source of CLI flags and ROS parameters."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, fields
from typing import Literal

from ..errors import ConfigError
from ..ranges import Range, check_ranges
from ..validation import STRICT

QInit = Literal["state", "backup"]
DiscoveryMode = Literal["none", "all", "potential"]
WindowStates = Literal["reached", "intended"]


@dataclass(frozen=True)
class LearnerConfig:
    """Parameters of Sarsa / Sarsa-AD / JAL / JAL-AD (the paper's Algorithm 1)."""

    __pydantic_config__ = STRICT

    alpha: float = 0.125
    """Learning rate, in (0, 1]."""
    gamma: float = 0.9
    """Discount per unit of distance (SMDP: gamma ** c(s, s')), in (0, 1)."""
    epsilon: float = 0.15
    """Exploration probability of epsilon-greedy, in [0, 1]."""
    discovery: DiscoveryMode = "potential"
    """'none' (plain Sarsa/JAL), 'all' (no potential test), 'potential' (Sarsa-AD)."""
    delta: float = 0.0
    """Slack of the potential test (line 16), >= 0; the paper uses 0 and 1 (0.1 for JAL)."""
    q_init: QInit = "state"
    """Phi initialisation: 'state' Q0(s,a) = Phi(s); 'backup' Q0(s,a_ss') = gamma**c Phi(s')."""
    test_final_window: bool = False
    """Also test the window whose third state is the goal (Algorithm 1 never does)."""
    window_states: WindowStates = "reached"
    """Under noise, the states a window's discovery is built from: 'reached' (Algorithm 1 as written: where
    the decisions ended) or 'intended' (each decision's end without a slip, chained from s1: what the two
    decisions meant to do). The same without noise (docs/design.md, "Noisy actions")."""
    success_weighted: bool = False
    """Under noise, weight each side of the potential test by its action's observed success rate (per
    displacement; untried: 1). The same without noise (docs/design.md, "Noisy actions")."""

    def __post_init__(self) -> None:
        check_ranges(self, LEARNER_RANGES)
        if self.discovery not in ("none", "all", "potential"):
            raise ConfigError(f"discovery={self.discovery!r} is not accepted; use 'none', 'all' or 'potential'")
        if self.q_init not in ("state", "backup"):
            raise ConfigError(f"q_init={self.q_init!r} is not accepted; use 'state' or 'backup'")
        if self.window_states not in ("reached", "intended"):
            raise ConfigError(f"window_states={self.window_states!r} is not accepted; use 'reached' or 'intended'")


LEARNER_RANGES = {
    "alpha": Range(0.0, 1.0, low_open=True),
    "gamma": Range(0.0, 1.0, low_open=True, high_open=True),
    "epsilon": Range(0.0, 1.0),
    "delta": Range(0.0, 1e9),
}


def field_docs(cls: type) -> dict[str, str]:
    """The docstring under each dataclass field (for --help and ROS descriptors)."""
    import ast
    import inspect
    import textwrap

    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body  # type: ignore[attr-defined]
    docs: dict[str, str] = {}
    for node, nxt in itertools.pairwise(body):
        if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and isinstance(nxt, ast.Expr)
                and isinstance(nxt.value, ast.Constant)):
            docs[node.target.id] = str(nxt.value.value)
    names = {f.name for f in fields(cls)}
    return {k: v for k, v in docs.items() if k in names}
