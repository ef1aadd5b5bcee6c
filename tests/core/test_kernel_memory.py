"""The compiled learners' tables are resident only where a run writes them (adrl/kernels/memory.py): numpy's
huge-page advice made each row written cost 2 MB, and a large map's memory grow with its area."""

from __future__ import annotations

import subprocess
import sys

FIRST_EPISODE = """
import numpy as np
from adrl.experiments.config import paper_navigation
from adrl.kernels.navigation_run import NavigationKernel
from adrl.learners.compiled import member
from adrl.maps import parse_map
{switch}
size = 600
tile_map = parse_map(f"name: open\\nstart: 0 0\\ngoal: {{size}} {{size}}\\ngrid:\\n" + ("." * size + "\\n") * size)
config = paper_navigation(runs=1)
kernel = NavigationKernel(tile_map, member(0, "sarsa", config.learner), 3000, np.random.SeedSequence(0))
def resident():
    return int(open("/proc/self/statm").read().split()[1]) * 4096
before = resident()
kernel.advance(1)
print((resident() - before) / 2**20, int(kernel.seen.sum()))
"""
HUGE_PAGES_BACK = "from numpy._core.multiarray import _set_madvise_hugepage\n_set_madvise_hugepage(True)"


def first_episode_growth(switch: str) -> tuple[float, int]:
    """MB made resident by one 3000-decision episode on a 600 x 600 open map, and the corners it visited."""
    result = subprocess.run([sys.executable, "-c", FIRST_EPISODE.format(switch=switch)], capture_output=True,
                            text=True, check=True)
    grown, states = result.stdout.split()
    return float(grown), int(states)


def test_an_episode_on_a_large_map_makes_resident_about_its_visited_rows_only():
    grown, states = first_episode_growth("")
    assert 100 < states < 3000
    assert grown < 60, f"{grown:.0f} MB for {states} corners: each row written took a huge page"
    with_huge_pages, _ = first_episode_growth(HUGE_PAGES_BACK)
    assert with_huge_pages > 2 * grown, "the measure tells huge pages apart (else the check above means nothing)"
