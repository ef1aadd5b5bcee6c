"""Package data."""

__all__: list[str] = []
