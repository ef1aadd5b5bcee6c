"""In-process experiments: maps x variants x runs on a process pool or a Ray cluster, sweeps over their
settings, their run folders, statistics, the paper's claims judged, and figures.

Each module is public API; ``__all__`` names them (import what you use, e.g.
``from adrl.experiments.runner import ...``: importing the package alone loads nothing heavy)."""

__all__ = [
    "aggregates", "checkpoints", "claims", "config", "continuous_study", "engines", "figures", "jobs", "noise",
    "paper_claims", "runner", "scaling", "studies", "summary", "sweep", "sweep_report", "sweep_spec", "tables",
    "tensorboard",
]
