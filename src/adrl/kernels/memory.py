"""The kernels' tables resident only where a run writes them (issue #36; docs/design.md, "Tables resident where written").

numpy asks Linux for transparent huge pages (``madvise(MADV_HUGEPAGE)``, 2 MB each) for every array over
4 MB. The compiled learners keep a row per map corner (Q and the actions' displacements, room for CAPACITY
actions each), written only at the corners a run visits: with huge pages each row written makes its 2 MB
resident and zeroed, so a run on a 1000² map held 3.5 GB after 21 episodes and made 34,000 decisions a
second; with the usual 4 KB pages, 0.77 GB and 564,000 (docs/performance.md, "Load and scale"). The switch is made once,
for the process, when the kernels are imported: its other large arrays (a summary's metric matrices) are written
whole, where huge pages save little.
"""

from __future__ import annotations


def resident_only_where_written() -> None:
    """numpy's large arrays get no huge-page advice from here on (a no-op where numpy lacks the switch)."""
    try:
        from numpy._core.multiarray import _set_madvise_hugepage  # type: ignore[attr-defined]
    except ImportError:  # numpy 1.x keeps it in numpy.core
        try:
            from numpy.core.multiarray import _set_madvise_hugepage  # type: ignore[attr-defined,no-redef]
        except ImportError:
            return
    _set_madvise_hugepage(False)
