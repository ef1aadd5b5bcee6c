"""Exceptions of the adrl core; each message names the bad value and what is accepted."""


class AdrlError(Exception):
    """Base class of every error adrl raises on purpose."""


class MapError(AdrlError):
    """A map file or map definition is malformed."""


class ConfigError(AdrlError):
    """A configuration value is missing, of the wrong type, or out of range."""


class ProtocolError(AdrlError):
    """A message does not fit the step protocol (wrong step, unknown agent, bad action)."""


class RunStopped(AdrlError):
    """The run was stopped (a signal to the launcher or to the environment) before its last episode."""


class LogError(AdrlError):
    """A log file is missing, not MCAP, truncated, or not an adrl run."""
