"""Errors of the log package."""

from ..errors import AdrlError


class LogError(AdrlError):
    """A log file is missing, not MCAP, truncated, or not an adrl run."""
