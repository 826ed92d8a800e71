"""The errors every ipmc package shares (pure).

There is one ConfigError: a CLI or node catches it once, whatever package raised it, and a
package's errors module re-exports it rather than defining its own.
"""


class IpmcError(Exception):
    """Base class of the toolkit's errors."""


class ConfigError(IpmcError, ValueError):
    """A setting, parameter file or input value is missing, misspelt, mistyped or out of range.
    The message names the field, the accepted range with its unit, and the value received."""
