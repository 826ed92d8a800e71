"""Range and choice checks whose messages name the field, the range and the unit (pure)."""
import math

from .errors import ConfigError


def is_number(value) -> bool:
    """A finite int or float, not a bool (YAML's `true` is not 1)."""
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value))


def check_range(name: str, value, low: float, high: float, unit: str,
                low_open: bool = False) -> float:
    """Return value as float if low <= value <= high (low < value if low_open), else raise
    ConfigError: "'name' must be in [low, high] unit, got value"."""
    ok = is_number(value) and (value > low if low_open else value >= low) and value <= high
    if not ok:
        bracket = '(' if low_open else '['
        unit = f' {unit}' if unit else ''
        raise ConfigError(f"'{name}' must be in {bracket}{low:g}, {high:g}]{unit}, "
                          f"got {value!r}")
    return float(value)


def check_integer(name: str, value, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ConfigError(f"'{name}' must be an integer in [{low}, {high}], got {value!r}")
    return value


def check_choice(name: str, value, choices) -> str:
    if value not in choices:
        raise ConfigError(f"'{name}' must be one of {', '.join(choices)}, got {value!r}")
    return value
