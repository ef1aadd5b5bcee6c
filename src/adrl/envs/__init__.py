"""adrl's worlds for other RL libraries: ``import adrl.envs`` registers ``adrl/Navigation-v0`` and
``adrl/ContinuousNavigation-v0`` with Gymnasium; ``adrl.envs.box_pushing_v0.parallel_env(...)`` is box pushing as a PettingZoo
ParallelEnv, ``adrl.envs.continuous_box_pushing.parallel_env(...)`` the continuous pushing team."""

from __future__ import annotations

import gymnasium

NAVIGATION_ID = "adrl/Navigation-v0"
CONTINUOUS_NAVIGATION_ID = "adrl/ContinuousNavigation-v0"

__all__ = ["CONTINUOUS_NAVIGATION_ID", "NAVIGATION_ID", "box_pushing_v0", "continuous_box_pushing", "continuous_navigation",
           "navigation", "world"]

if NAVIGATION_ID not in gymnasium.registry:
    gymnasium.register(id=NAVIGATION_ID, entry_point="adrl.envs.navigation:NavigationEnv")
if CONTINUOUS_NAVIGATION_ID not in gymnasium.registry:
    gymnasium.register(id=CONTINUOUS_NAVIGATION_ID,
                       entry_point="adrl.envs.continuous_navigation:ContinuousNavigationEnv")
