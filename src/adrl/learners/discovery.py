"""The discovery test of Algorithm 1 (lines 16-18), as pure functions."""

from __future__ import annotations

import math


def passes_potential_test(
    gamma: float, delta: float, cost_13: float, phi_3: float, cost_12: float, phi_2: float
) -> bool:
    """gamma^c(s1,s3) Phi(s3) > (1 + delta) gamma^c(s1,s2) Phi(s2).

    Phi is +inf at the goal; a goal s3 always passes, a goal s2 never lets s3 pass.
    """
    lhs = math.inf if math.isinf(phi_3) else gamma**cost_13 * phi_3
    rhs = math.inf if math.isinf(phi_2) else (1.0 + delta) * gamma**cost_12 * phi_2
    return lhs > rhs


def discovered_value(r1: float, r2: float, gamma: float, cost_13: float, q_3: float) -> float:
    """Q(s1, a_s1s3) = r_hat(r1, r2) + gamma^c(s1,s3) Q(s3, a3), with r_hat = r1 + r2."""
    return r1 + r2 + gamma**cost_13 * q_3
