"""Exceptions of the IPMC model. Messages name the field, the accepted range and the value."""


class ModelError(Exception):
    """The model cannot produce a meaningful answer for these inputs."""


class ConfigError(ModelError, ValueError):
    """A geometry, parameter or experiment value is missing, misspelt, mistyped or out of range."""


class ExtrapolationError(ModelError):
    """An input lies outside the range in which the model parameters were identified."""


class ConvergenceError(ModelError):
    """An iterative solve (large-deflection beam under loads) did not converge."""
