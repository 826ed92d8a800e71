"""One place for the range checks shared by the pure modules; messages name field, range, unit."""
import math

from .errors import ConfigError


def check_range(name: str, value, low: float, high: float, unit: str,
                low_open: bool = False) -> float:
    """Return value as float if low <= value <= high (low < value if low_open), else raise."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    ok = ok and (value > low if low_open else value >= low) and value <= high
    if not ok:
        bracket = '(' if low_open else '['
        raise ConfigError(f"'{name}' must be in {bracket}{low:g}, {high:g}] {unit}, got {value!r}")
    return float(value)
