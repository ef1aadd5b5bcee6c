"""In-process experiments: maps x variants x runs on a process pool, their run folders,
statistics, the paper's claims judged, and figures.

Each module is public API; ``__all__`` names them (import what you use, e.g.
``from adrl.experiments.runner import ...``: importing the package alone loads nothing heavy)."""

__all__ = [
    "checkpoints", "claims", "config", "figures", "jobs", "paper_claims", "runner", "scaling", "summary", "tensorboard"
]
