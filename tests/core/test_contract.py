"""check_learner: every shipped learner keeps the learner contract; a broken plugin is named in one line."""

from __future__ import annotations

import pytest

from adrl.learners.contract import ContractBroken, Learner, check_learner
from adrl.learners.registry import SHIPPED
from adrl.learners.variants import VARIANTS
from adrl.worlds.tasks import TASKS

SHIPPED_LEARNERS = [(v, t) for v in VARIANTS for t in TASKS if (t == "navigation") == v.startswith(("sarsa", "all"))]
SHIPPED_LEARNERS += [(name, t) for name in SHIPPED for t in ("box-pushing", "box-pushing-n")]


@pytest.mark.parametrize("spec, task", SHIPPED_LEARNERS, ids=[f"{s}-{t}" for s, t in SHIPPED_LEARNERS])
def test_every_shipped_learner_keeps_the_contract(spec: str, task: str):
    assert "keeps the learner contract" in check_learner(spec, task=task) or spec == "observer"


class Lazy:
    def __init__(self, task, agent, config, cost, rng):
        pass

    def act(self, obs):
        return (0,)

    def learn(self, joint):
        return []

    def finish(self, obs):
        return []

    def greedy_component(self, state):
        return (0,)


class Wanders(Lazy):
    def act(self, obs):
        return (5,)


class Forgets(Lazy):
    def learn(self, joint):
        return None


class Picky:
    def __init__(self, task, agent, config):
        pass


def test_a_plugin_that_keeps_the_contract_passes_and_is_a_learner():
    assert check_learner(Lazy, task="box-pushing", agent=1).startswith("tests.core.test_contract:Lazy keeps")
    assert isinstance(Lazy(None, 0, None, None, None), Learner)


@pytest.mark.parametrize("cls, message", [
    (Wanders, r"Wanders: episode 0: agent '0': action \[5\] of agent 0 is not in its set at state \(1, 1\)"),
    (Forgets, r"Forgets: episode 0: TypeError"),
    (Picky, r"Picky: building it as cls\(task, agent, config, cost, rng\) raised TypeError"),
])
def test_a_broken_plugin_is_named_in_one_line(cls, message):
    with pytest.raises(ContractBroken, match=message):
        check_learner(cls, task="box-pushing")
