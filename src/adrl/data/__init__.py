"""Shipped data: maps and launch files (package data).

Each module is public API; ``__all__`` names them (import what you use, e.g.
``from adrl.data.maps import ...``: importing the package alone loads nothing heavy)."""

__all__ = [
    "launch", "maps"
]
