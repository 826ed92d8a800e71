"""Exceptions of the IPMC model. Messages name the field, the accepted range and the value.

ConfigError is the toolkit's one (ipmc_common.errors), re-exported here for the model's
modules; the others are the model's own.
"""
from ipmc_common.errors import ConfigError, IpmcError

__all__ = ['ConfigError', 'ModelError', 'ExtrapolationError', 'ConvergenceError']


class ModelError(IpmcError):
    """The model cannot produce a meaningful answer for these inputs."""


class ExtrapolationError(ModelError):
    """An input lies outside the range in which the model parameters were identified."""


class ConvergenceError(ModelError):
    """An iterative solve (large-deflection beam under loads) did not converge."""
