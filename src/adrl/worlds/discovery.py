"""The discovery test of Algorithm 1 (lines 16-18), as pure functions.

``discover_joint`` is the whole rule for one window of three states: every party
that discovers (the learners, and the Gymnasium/PettingZoo environments that
discover on their agents' behalf) calls it, so the rule is written once.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from ..geometry import State
from ..maps import potential
from .action_sets import ActionSets
from .tasks import Displacement, JointAction, Task


def discover_joint(
    task: Task, sets: ActionSets, cost: Callable[[State, State], float], mode: str, gamma: float, delta: float,
    states: tuple[State, State, State], joints: tuple[JointAction, JointAction],
    success: Callable[[Displacement], float] | None = None,
) -> tuple[JointAction, float] | None:
    """(the joint action s1 -> s3, c(s1, s3)) when the window s1 -> s2 -> s3 discovers one, else None.

    Discovered: s3 != s1, the straight move s1 -> s3 is feasible, the task can express it as a
    joint action (``Task.combine``) not yet in A(s1), and, in 'potential' mode, it passes the
    potential test (line 16) with slack ``delta``; with ``success`` (a displacement's observed success
    rate, LearnerConfig.success_weighted) each side weighted by its action's rate.
    """
    s1, s2, s3 = states
    if mode == "none" or s3 == s1:
        return None
    cost_13 = cost(s1, s3)
    if not math.isfinite(cost_13):
        return None
    joint = task.combine(joints[0], joints[1], (s3[0] - s1[0], s3[1] - s1[1]))
    if joint is None or sets.has_joint(s1, joint):
        return None
    rho_13 = rho_12 = 1.0
    if success is not None:
        rho_13, rho_12 = success(task.displacement(joint)), success(task.displacement(joints[0]))
    if mode == "potential" and not passes_potential_test(
            gamma, delta, cost_13, potential(s3, task.goal), cost(s1, s2), potential(s2, task.goal), rho_13, rho_12):
        return None
    return joint, cost_13


def passes_potential_test(
    gamma: float, delta: float, cost_13: float, phi_3: float, cost_12: float, phi_2: float,
    rho_13: float = 1.0, rho_12: float = 1.0,
) -> bool:
    """rho_13 gamma^c(s1,s3) Phi(s3) > (1 + delta) rho_12 gamma^c(s1,s2) Phi(s2); the rates rho are 1 but
    under LearnerConfig.success_weighted (multiplying by 1.0 is exact: the unweighted test to the bit).

    Phi is +inf at the goal; a goal s3 always passes, a goal s2 never lets s3 pass.
    """
    lhs = math.inf if math.isinf(phi_3) else gamma**cost_13 * phi_3 * rho_13
    rhs = math.inf if math.isinf(phi_2) else (1.0 + delta) * gamma**cost_12 * phi_2 * rho_12
    return lhs > rhs


def success_rate(tries: int, successes: int) -> float:
    """A displacement's observed success rate, (successes + 1) / (tries + 1): 1 until it fails (so an
    untried action, and every action without noise, is taken at its word)."""
    return (successes + 1) / (tries + 1)


def discovered_value(r1: float, r2: float, gamma: float, cost_13: float, q_3: float) -> float:
    """Q(s1, a_s1s3) = r_hat(r1, r2) + gamma^c(s1,s3) Q(s3, a3), with r_hat = r1 + r2."""
    return r1 + r2 + gamma**cost_13 * q_3
