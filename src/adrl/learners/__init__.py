"""The learners: JAL (Sarsa-AD is its one-agent case), the discovery rule, variants, independent
Sarsa, the observer, the plugin registry, the learner contract's checker, and their compiled (numba) twins.

Each module is public API; ``__all__`` names them (import what you use, e.g.
``from adrl.learners.jal import ...``: importing the package alone loads nothing heavy)."""

__all__ = ["compiled", "config", "contract", "independent", "jal", "joint_table", "observer", "registry", "variants"]
