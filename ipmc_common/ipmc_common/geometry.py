"""Geometry of a cantilevered IPMC strip (chapter Table 2.1), in metres (pure): the model's,
the rig's and a recording's, one type."""
from dataclasses import dataclass
import math

from .errors import ConfigError

# Plausible bounds for a strip cut from an IPMC sheet; they catch unit slips (mm given as m).
_MAX_LENGTH_M = 1.0
_MAX_THICKNESS_M = 0.01


def _check_positive_finite(name: str, value: float, upper: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"'{name}' must be a number in metres, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or not 0.0 < value <= upper:
        raise ConfigError(f"'{name}' must be in (0, {upper:g}] m, got {value!r}")
    return value


@dataclass(frozen=True)
class Geometry:
    """Strip dimensions: total length L_T, clamped length L_C, width w, thickness t [m]."""

    length_total_m: float
    length_clamped_m: float
    width_m: float
    thickness_m: float

    def __post_init__(self):
        for name, upper in (('length_total_m', _MAX_LENGTH_M),
                            ('length_clamped_m', _MAX_LENGTH_M),
                            ('width_m', _MAX_LENGTH_M),
                            ('thickness_m', _MAX_THICKNESS_M)):
            object.__setattr__(self, name, _check_positive_finite(name, getattr(self, name), upper))
        if self.length_clamped_m >= self.length_total_m:
            raise ConfigError(
                f"'length_clamped_m' must be in (0, length_total_m = {self.length_total_m:g}) m, "
                f"got {self.length_clamped_m:g}")

    @property
    def length_beam_m(self) -> float:
        """Free length L_B = L_T - L_C [m]."""
        return self.length_total_m - self.length_clamped_m

    @property
    def second_moment_m4(self) -> float:
        """Second moment of area of the cross-section, w t^3 / 12 [m^4]."""
        return self.width_m * self.thickness_m ** 3 / 12.0
