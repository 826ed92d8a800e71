"""Exceptions of ipmc_control."""


class ControlError(Exception):
    """Base class of this package's errors."""


class ConfigError(ControlError, ValueError):
    """A configuration value is missing, of the wrong type or out of its accepted range."""
