"""Exceptions of ipmc_driver. ConfigError is the toolkit's one (ipmc_common.errors)."""
from ipmc_common.errors import ConfigError, IpmcError

__all__ = ['ConfigError', 'DriverError', 'TransportError']


class DriverError(IpmcError):
    """Base class of this package's own errors."""


class TransportError(DriverError):
    """The device did not answer, or answered something that is not the protocol."""
