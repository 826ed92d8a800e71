"""Exceptions of ipmc_control. ConfigError is the toolkit's one (ipmc_common.errors)."""
from ipmc_common.errors import ConfigError, IpmcError

__all__ = ['ConfigError', 'ControlError']


class ControlError(IpmcError):
    """Base class of this package's own errors."""
