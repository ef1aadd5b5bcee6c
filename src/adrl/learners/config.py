"""Learner configuration: one frozen dataclass, the single source of CLI flags and ROS parameters."""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass, fields
from typing import Literal, get_args

from ..errors import ConfigError
from ..ranges import Range, check_choice, check_ranges
from ..validation import STRICT

QInit = Literal["state", "backup"]
DiscoveryMode = Literal["none", "all", "potential"]
WindowStates = Literal["reached", "intended"]
Approximator = Literal["per-action", "displacement"]
ActionScope = Literal["region", "everywhere"]
DISCOVERY_MODES: tuple[str, ...] = get_args(DiscoveryMode)
APPROXIMATORS: tuple[str, ...] = get_args(Approximator)
"""The continuous tasks' designs; their codes in compiled code are their places here."""
ACTION_SCOPES: tuple[str, ...] = get_args(ActionScope)
"""Where a discovered displacement is offered: in the region (a square one step length wide) of the state it was
found at, or in every state."""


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

    approximator: Approximator = "per-action"
    """Continuous tasks: how an action enters the linear approximator: 'per-action' (weights of its own; a new one
    starts at the discovering window's value) or 'displacement' (features over the state and the displacement; a
    new one starts from what similar displacements learned). docs/design.md, "Function approximation"."""
    action_scope: ActionScope = "region"
    """Continuous tasks: where a discovered displacement is offered: 'region' (the square, one step length wide,
    of the state it was found at) or 'everywhere'."""
    tilings: int = 8
    """Continuous tasks: tilings of the tile coding, 1..64."""
    tile_width: float = 1.0
    """Continuous tasks: a state tile's width, in step lengths, > 0."""

    def __post_init__(self) -> None:
        check_ranges(self, LEARNER_RANGES)
        for name, kind in (("discovery", DiscoveryMode), ("q_init", QInit), ("window_states", WindowStates),
                           ("approximator", Approximator), ("action_scope", ActionScope)):
            check_choice(name, getattr(self, name), get_args(kind))
        if not (isinstance(self.tilings, int) and not isinstance(self.tilings, bool) and 1 <= self.tilings <= 64):
            raise ConfigError(f"tilings={self.tilings!r} is out of range; accepted is a whole number 1..64")


LEARNER_RANGES = {
    "alpha": Range(0.0, 1.0, low_open=True),
    "gamma": Range(0.0, 1.0, low_open=True, high_open=True),
    "epsilon": Range(0.0, 1.0),
    "delta": Range(0.0, 1e9),
    "tile_width": Range(0.0, 1e6, low_open=True),
}
CONTINUOUS_KEYS = ("approximator", "action_scope", "tilings", "tile_width")
"""The learner keys of the continuous tasks alone (a tile task's record leaves them out; adrl/continuous/)."""


@functools.cache
def field_docs(cls: type) -> dict[str, str]:
    """The docstring under each dataclass field (for --help and ROS descriptors); read once per class (the
    source's parse is a tenth of a second of every `adrl run`)."""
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
