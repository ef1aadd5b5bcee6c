"""The discovery rule's arithmetic in compiled code, compiled from its one definition (adrl/worlds/discovery.py):
both kernels and the agents' compiled learners test and value a window with these."""

from __future__ import annotations

from ..worlds.discovery import discovered_value, passes_potential_test, success_rate
from .base import inline

potential_test = inline(passes_potential_test)
"""Algorithm 1's line 16: rho_13 gamma^c(s1,s3) Phi(s3) > (1 + delta) rho_12 gamma^c(s1,s2) Phi(s2)."""
rate_of = inline(success_rate)
"""(successes + 1) / (tries + 1): a displacement's observed success rate."""
window_value = inline(discovered_value)
"""Q(s1, a_s1s3) = r1 + r2 + gamma^c(s1,s3) Q(s3, a3) of a discovery."""
