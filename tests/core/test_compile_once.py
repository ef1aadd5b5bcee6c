"""Compiled once per machine: a fresh process loads every kernel from numba's disk cache and compiles
nothing, whether it is an experiment worker or an agent node (docs/design.md, "Compiled kernels")."""

from __future__ import annotations

import json
import subprocess
import sys

PROBE = """
import json, sys
from numba.core import event
compiled = []
class Listener(event.Listener):
    def on_start(self, e):
        pass
    def on_end(self, e):
        compiled.append(type(e.data["dispatcher"]).__name__ + " " + getattr(e.data["dispatcher"], "__qualname__", "?"))
event.register("numba:compile", Listener())
from adrl.kernels import warm
if sys.argv[1] == "worker":
    import numpy as np
    from adrl.learners.compiled import member
    from adrl.learners.config import LearnerConfig
    from adrl.kernels.navigation_run import NavigationKernel
    from adrl.kernels.team_run import TeamKernel
    from adrl.maps import resolve_map
    seeds = np.random.SeedSequence(1).spawn(2)
    members = [member(i, "jal-ad", LearnerConfig()) for i in range(2)]
    kernel = TeamKernel(resolve_map("box9"), warm.warm_task("box-pushing"), members, 50, seeds)
    kernel.advance(2)
    kernel.restore(kernel.state())
    NavigationKernel(resolve_map("g1"), member(0, "sarsa-ad", LearnerConfig()), 50, seeds[0]).advance(2)
else:
    warm.compile_agent()
print(json.dumps(compiled))
"""


def compiled_in_a_fresh_process(role: str) -> list[str]:
    run = subprocess.run([sys.executable, "-c", PROBE, role], capture_output=True, text=True, timeout=600, check=True)
    return json.loads(run.stdout.strip().splitlines()[-1])


def test_an_experiment_worker_compiles_nothing() -> None:
    compiled_in_a_fresh_process("worker")  # a cold cache is filled here, as bootstrap fills it
    assert compiled_in_a_fresh_process("worker") == []


def test_an_agent_node_compiles_nothing_before_its_first_cost_query() -> None:
    compiled_in_a_fresh_process("agent")
    # the one exception: the object-mode block that calls the cost service back is compiled at its first
    # call (numba cannot cache lifted code; ~40 ms once per agent process)
    assert [name for name in compiled_in_a_fresh_process("agent") if not name.startswith("ObjModeLiftedWith")] == []
