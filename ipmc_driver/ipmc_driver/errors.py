"""Exceptions of ipmc_driver."""


class DriverError(Exception):
    """Base class of this package's errors."""


class ConfigError(DriverError, ValueError):
    """A driver setting is out of its accepted range."""


class TransportError(DriverError):
    """The device did not answer, or answered something that is not the protocol."""
